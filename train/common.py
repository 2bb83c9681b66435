"""The helpers ``train.rllib`` imports from here, re-exported from their own modules (none needs
Stable-Baselines3): arguments (``train.args``), run folders (``train.runs``) and match-up scoring
(``train.evaluation``). New code imports from those modules; SB3 set-up is in ``train.models``
and ``train.callbacks``."""

from __future__ import annotations

from .args import TrainArgs, _check, check, help_text, parse_args, parse_overrides
from .evaluation import censored_time, evaluate_matchup, predators_score, prey_score
from .runs import _jsonable, prepare_run_dir, versions, write_json


class _Help:
    def __init__(self, text: str) -> None:
        self.text = text

    def format_help(self) -> str:
        return self.text


def build_parser(cls: type, prog: str, description: str | None = None) -> _Help:
    """An object whose ``format_help()`` is the ``--help`` text of ``cls`` (the argparse
    parser this module used to build; tyro builds the command line now: prefer
    :func:`train.args.help_text`)."""
    return _Help(help_text(cls, prog, description))

__all__ = ["TrainArgs", "_check", "_jsonable", "build_parser", "censored_time", "check",
           "evaluate_matchup", "help_text", "parse_args", "parse_overrides", "predators_score",
           "prepare_run_dir", "prey_score", "versions", "write_json"]
