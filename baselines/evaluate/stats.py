"""Confidence intervals of the evaluation: Wilson for rates, percentile bootstrap for means.

Only NumPy and the standard library: the rows of ``results.json`` get their ``*_ci_low`` /
``*_ci_high`` from here (``run.summarize``), and any caller may use them on its own records.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from statistics import NormalDist

import numpy as np

__all__ = ["BOOTSTRAP_RESAMPLES", "CONFIDENCE", "bootstrap_mean_interval", "wilson_interval"]

CONFIDENCE = 0.95
"""The intervals' default confidence level."""
BOOTSTRAP_RESAMPLES = 2000
"""Seeded resamples of a percentile-bootstrap interval."""


def _z(confidence: float) -> float:
    """The two-sided normal quantile of ``confidence`` (1.96 for 0.95); ``ValueError`` outside
    (0, 1), so a caller may check a confidence with it before any episode runs."""
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence!r} is invalid: allowed a number in (0, 1)")
    return NormalDist().inv_cdf(0.5 + confidence / 2)


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE
                    ) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion ``successes / n`` (NaNs when n = 0)."""
    if not (0 <= successes <= n):
        raise ValueError(f"successes={successes!r} is invalid: allowed an integer in [0, n={n}]")
    if n == 0:
        return math.nan, math.nan
    z = _z(confidence)
    p, z2 = successes / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_mean_interval(values: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE,
                            resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0
                            ) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean of ``values`` (NaNs for fewer than 2)."""
    x = np.asarray(values, dtype=float)
    _z(confidence)
    if x.size < 2:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    lo, hi = np.quantile(means, [0.5 - confidence / 2, 0.5 + confidence / 2])
    return float(lo), float(hi)
