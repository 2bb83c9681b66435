"""Paired statistics: an entry against a reference on the same seeds.

Every combination of a tier runs the same seeds, so an entry and the reference meet the same
worlds; the per-seed difference removes the worlds' own spread (a hard start is hard for
both). For each cell the report gives the mean difference with a **paired bootstrap** interval
— the seeds resampled with replacement, the mean of the differences taken on each resample
(``baselines.evaluate.bootstrap_mean_interval`` on the differences, with its fixed RNG seed:
the same input gives the same interval) — and the **shares of seeds won, tied and lost**
(a tie is an exactly equal value: the same episode, or both never enclosed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from hunting_env.baselines.evaluate import BOOTSTRAP_RESAMPLES, CONFIDENCE, bootstrap_mean_interval

BETTER = ("higher", "lower")


@dataclass(frozen=True)
class Paired:
    """Entry − reference over ``n`` paired seeds."""

    n: int
    mean: float
    """Mean of the per-seed differences (entry − reference)."""
    ci_low: float
    ci_high: float
    """Paired-bootstrap interval of ``mean`` (NaN for fewer than 2 seeds)."""
    won: float
    """Share of seeds where the entry is better (``better`` says which way)."""
    tied: float
    lost: float

    def as_dict(self, prefix: str = "") -> dict[str, Any]:
        return {prefix + k: v for k, v in asdict(self).items()}

    @property
    def separated(self) -> int:
        """+1 / −1 when the interval lies wholly above / below 0, else 0."""
        if not (math.isfinite(self.ci_low) and math.isfinite(self.ci_high)):
            return 0
        return 1 if self.ci_low > 0 else -1 if self.ci_high < 0 else 0


def paired_difference(entry: Sequence[float] | np.ndarray,
                      reference: Sequence[float] | np.ndarray, better: str = "higher",
                      confidence: float = CONFIDENCE, resamples: int = BOOTSTRAP_RESAMPLES,
                      seed: int = 0) -> Paired:
    """Mean of ``entry − reference`` (aligned per seed) with its paired-bootstrap interval and
    the shares of seeds won / tied / lost; ``better``: 'higher' (a larger value wins: a prey's
    survival) or 'lower' (a predator's survival time, the prey's time to capture)."""
    if better not in BETTER:
        raise ValueError(f"better={better!r} is invalid: allowed one of {list(BETTER)}")
    a, b = np.asarray(entry, dtype=float), np.asarray(reference, dtype=float)
    if a.ndim != 1 or a.shape != b.shape or a.size == 0:
        raise ValueError(f"entry and reference must be 1-D of one non-zero length (one value per "
                         f"seed), got shapes {a.shape} and {b.shape}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("entry and reference must be finite (survival counts an episode "
                         "never enclosed as the episode length, not NaN)")
    d = a - b
    lo, hi = bootstrap_mean_interval(d, confidence, resamples, seed)
    sign = 1.0 if better == "higher" else -1.0
    n = d.size
    return Paired(n, float(d.mean()), lo, hi, float((sign * d > 0).sum() / n),
                  float((d == 0).sum() / n), float((sign * d < 0).sum() / n))


def align(entry: Mapping[int, float], reference: Mapping[int, float]
          ) -> tuple[np.ndarray, np.ndarray]:
    """Per-seed values ``{seed: value}`` of two combinations as aligned arrays. A combination
    that ran one exact episode (deterministic, on the paper scenario: every seed gives that
    episode) stands for every seed of the other; otherwise the seeds must agree."""
    if len(entry) == 1 and len(reference) > 1:
        (v,) = entry.values()
        entry = dict.fromkeys(reference, v)
    elif len(reference) == 1 and len(entry) > 1:
        (v,) = reference.values()
        reference = dict.fromkeys(entry, v)
    if set(entry) != set(reference):
        raise ValueError(f"the two combinations ran different seeds ({sorted(entry)[:3]}... vs "
                         f"{sorted(reference)[:3]}...): a paired comparison needs the same")
    seeds = sorted(entry)
    return (np.array([entry[s] for s in seeds], dtype=float),
            np.array([reference[s] for s in seeds], dtype=float))
