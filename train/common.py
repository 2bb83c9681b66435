"""The helpers ``train.rllib`` imports from here, re-exported from their own modules (none needs
Stable-Baselines3): arguments (``train.args``), run folders (``train.runs``) and match-up scoring
(``train.evaluation``). New code imports from those modules; SB3 set-up is in ``train.models``
and ``train.callbacks``."""

from __future__ import annotations

from .args import TrainArgs, _check, check, parse_args, parse_overrides
from .evaluation import censored_time, evaluate_matchup, predators_score, prey_score
from .runs import _jsonable, prepare_run_dir, versions, write_json

__all__ = ["TrainArgs", "_check", "_jsonable", "censored_time", "check", "evaluate_matchup",
           "parse_args", "parse_overrides", "predators_score", "prepare_run_dir", "prey_score",
           "versions", "write_json"]
