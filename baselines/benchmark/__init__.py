"""The tiered benchmark behind ``hunting-env benchmark`` (``docs/benchmark.md``).

- ``suites``: the tiers easy → expert as data (cells, opponent suites, seeds), the entries by
  name (``PREDATOR_ENTRIES``, ``PREY_ENTRIES``, ``register_entry``) and the suite digest.
- ``paired``: paired differences against a reference on the same seeds (bootstrap interval,
  shares won / tied / lost).
- ``run``: ``run_benchmark(tier, predators=[...], prey=[...])``, the Python API.
- ``report``: the tables, leaderboard, headroom and the output files.
- ``cli``: the command's ``main(argv)``.
"""

from __future__ import annotations

from .paired import Paired, paired_difference
from .run import prepare_benchmark, run_benchmark, survival_time
from .suites import PREDATOR_ENTRIES, PREY_ENTRIES, TIERS, register_entry, suite_digest

__all__ = ["PREDATOR_ENTRIES", "PREY_ENTRIES", "TIERS", "Paired", "paired_difference",
           "prepare_benchmark", "register_entry", "run_benchmark", "suite_digest",
           "survival_time"]
