"""Configuration: one frozen dataclass for the world and one for the paper's controller.

``rules`` holds how a field is checked (``Real``, ``Integer``, ``Choice``, ``Registered``,
``Params``, ``Param``, …, and the limits ``MAX_*``); ``controller`` holds ``GuidanceParams``
and its rules; ``fields`` holds ``HuntingConfig``, its rules and ``make_config``. Every name
is re-exported here, so ``hunting_env.core.config.HuntingConfig`` (the path every view and
user imports) stays valid.
"""

from __future__ import annotations

from .controller import (
    AVOIDANCE_RULES,
    DEG,
    GUIDANCE_RULES,
    PAPER_ALPHAS,
    TRACKING_LAWS,
    GuidanceParams,
)
from .fields import (
    _CONFIG_FIELDS,
    _GUIDANCE_FIELDS,
    CAPTURE_MODES,
    CONFIG_RULES,
    HOLD_MARGIN,
    PREY_MODELS,
    ROBOT_ACTIONS,
    SCENARIOS,
    SCRIPTED_PREY,
    HuntingConfig,
    make_config,
)
from .rules import (
    MAX_COORD,
    MAX_CYCLES,
    MAX_FIXED_OBSTACLES,
    MAX_LENGTH,
    MAX_OBSTACLES,
    MAX_RATE,
    MAX_ROBOTS,
    MAX_SPEED,
    MAX_WEIGHT,
    Choice,
    Flag,
    Instance,
    Integer,
    NoneOr,
    Param,
    Params,
    ParamValues,
    Real,
    Record,
    Registered,
    Rule,
    SequenceOf,
    _apply_rules,
    _check,
    _finite_pos,
    _fmt,
    _items,
    _number,
    _short,
    _wrong_type,
    check_params,
)

__all__ = [
    "AVOIDANCE_RULES", "CAPTURE_MODES", "CONFIG_RULES", "DEG", "Flag", "GUIDANCE_RULES",
    "HOLD_MARGIN",
    "MAX_COORD", "MAX_CYCLES", "MAX_FIXED_OBSTACLES", "MAX_LENGTH", "MAX_OBSTACLES", "MAX_RATE",
    "MAX_ROBOTS", "MAX_SPEED", "MAX_WEIGHT", "PAPER_ALPHAS", "PREY_MODELS", "ROBOT_ACTIONS",
    "SCENARIOS", "SCRIPTED_PREY", "TRACKING_LAWS", "Choice", "Flag", "GuidanceParams",
    "HuntingConfig", "Instance", "Integer", "NoneOr", "Param", "ParamValues", "Params", "Real",
    "Record", "Registered", "Rule", "SequenceOf", "check_params", "make_config",
]
# Private helpers other modules import from here (kept on the old path).
_PRIVATE = (_CONFIG_FIELDS, _GUIDANCE_FIELDS, _apply_rules, _check, _finite_pos, _fmt, _items,
            _number, _short, _wrong_type)
