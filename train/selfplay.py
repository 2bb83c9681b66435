"""Self-play with opponent pools (fictitious self-play): the robots and the prey take turns, each
training against every frozen policy the other side has had so far plus fixed scripted
references.

::

    hunting-env train selfplay --rounds 3 --total-timesteps 100000
    hunting-env train selfplay --rounds 4 --total-timesteps 300000 \\
        --robots-start runs/predators_ppo_seed0/best.zip --prey-start ppo
    hunting-env train selfplay --no-pool ...   # the old alternation: the other side's latest

Round k trains the robots for ``total_timesteps`` against the **prey pool** — the scripted
references (``--prey`` and ``--prey-refs``: Apollonius and straight by default), the
``--prey-start`` policy and every earlier round's frozen prey —, then the prey for
``total_timesteps`` against the **robot pool** — the paper's controller (the config's, deviated
pursuit with the robust rule by default), ``--robots-start`` and every round's frozen robots up
to this round's. The training worlds are split among the pool's members, world b facing member
``b mod len(pool)`` (:class:`OpponentPool`); the periodic evaluation that picks ``best.zip``
faces the same mixture, so a policy that forgets an opponent scores worse. A side's frozen
policy of a round is its ``best.zip`` (``--freeze last``: ``last.zip``); each side's run of
round k starts from its round k−1 frozen model (``--init``: the weights, the step count from
0). Every side's segment is a normal run folder inside ``runs/<name>/`` (``round0_predators/``,
``round0_prey/``, …) with its own args.json, TensorBoard logs and evaluations.

After each round the **cross-play matrix** is brought up to date (only new cells are played):
every robot side — the paper's controller, ``start``, round 0, 1, … — against every prey side
— the scripted references, ``start``, round 0, 1, … —, each cell ``eval_episodes`` episodes on
the same seeds (``evaluate_matchup``), written to ``crossplay.json`` with, per side, whether its
last round is no worse against the fixed references than where it started (``start`` when
given, else round 0). ``selfplay.json`` keeps one row per round (its policies, pools and three
match-ups read from the matrix: this round's robots vs this round's prey, vs the ``--prey``
reference, and the paper's controller vs this round's prey); ``selfplay.png`` shows the matrix
and each side against the references round by round.

Ctrl-C stops the side that is training (its ``last.zip`` saved) and the rounds;
``--resume runs/<name>`` goes on where they stopped: finished sides are kept, the interrupted
one resumes, the rest run as they would have.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np

from hunting_env.core.config import PREY_MODELS, SCENARIOS, HuntingConfig

from . import predators as predators_mod
from . import prey as prey_mod
from .args import (
    RESUME_MAY_CHANGE,
    TrainArgs,
    check,
    ignored_by_prey_model,
    is_policy_file,
    parse_train_args,
    saved_robot_action,
    shipped,
)
from .crossplay import (  # noqa: F401  (re-exported)
    CROSSPLAY,
    PAPER,
    START,
    cell_key,
    load_matrix,
    matchup_labels,
    matrix_sides,
    not_worse,
    play_cell,
    plot_selfplay,
    update_matrix,
)
from .models import load_policy
from .runs import ARGS, BEST, LAST, TIMING, prepare_run_dir, write_json

MATCHUPS = ("learned_vs_learned", "robots_vs_scripted", "paper_vs_prey")
SIDES = ("predators", "prey")


class OpponentPool:
    """Several opponents as one predictor: world b's rows go to member ``b mod len(members)``.

    ``rows_per_world``: 1 for prey observations, n_robots for robot observation rows (robot-major
    per world, ``row = world · N + i``, so each member sees whole worlds in order and the paper's
    controller gives robot i its own deviation angle). Each member keeps its own state (the
    controller's memory, a scripted prey's clock) in the tuple returned as ``state``.
    """

    robot_action = "direct"  # members are checked to be direct (not residual/shielded) policies

    def __init__(self, members: Sequence[Any], rows_per_world: int,
                 labels: Sequence[str] = ()) -> None:
        if not members:
            raise ValueError("an opponent pool needs at least one member")
        self.members, self.rows_per_world = list(members), int(rows_per_world)
        self.labels = list(labels) or [type(m).__name__ for m in members]

    def member_of_rows(self, rows: int) -> np.ndarray:
        """(rows,) index of the member that drives each observation row."""
        if rows % self.rows_per_world:
            raise ValueError(f"{rows} observation rows are not whole worlds of "
                             f"{self.rows_per_world} rows")
        return (np.arange(rows) // self.rows_per_world) % len(self.members)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, tuple[Any, ...]]:
        obs = np.asarray(observation)
        member = self.member_of_rows(obs.shape[0])
        states = list(state) if state is not None else [None] * len(self.members)
        out = np.zeros((obs.shape[0], 2), dtype=np.float32)
        for k, policy in enumerate(self.members):
            idx = np.flatnonzero(member == k)
            if idx.size == 0:
                continue
            start = None if episode_start is None else np.asarray(episode_start)[idx]
            action, states[k] = policy.predict(obs[idx], state=states[k], episode_start=start,
                                               deterministic=deterministic)
            out[idx] = np.asarray(action, dtype=np.float32).reshape(idx.size, 2)
        return out, tuple(states)


def _is_zip(spec: str) -> bool:
    """An existing SB3 model file (``.zip`` or code-free ``.npz``: ``args.is_policy_file``)."""
    return is_policy_file(spec)


def prey_member(spec: str, cfg: HuntingConfig, device: str = "cpu", trust: bool = False) -> Any:
    """A prey pool member: a scripted model (run from the prey's observation) or a policy .zip."""
    from hunting_env.baselines.controllers import ScriptedPrey

    return ScriptedPrey(spec, cfg) if spec in PREY_MODELS else load_policy(spec, device, trust)


def robot_member(spec: str, cfg: HuntingConfig, device: str = "cpu", trust: bool = False) -> Any:
    """A robot pool member: the config's controller ('paper') or a direct robot policy .zip."""
    from hunting_env.baselines.controllers import GuidancePolicy

    if spec == PAPER:
        return GuidancePolicy(cfg, tracking=cfg.controller.tracking)
    policy = load_policy(spec, device, trust)
    mode = getattr(policy, "robot_action", "direct")
    check(mode == "direct", "robot_pool", "a direct robot policy (a residual or shielded one "
          "needs its own robot_action and cannot share a pool)", spec)
    return policy


def _checked_pool(name: str, specs: Sequence[str], is_allowed: Callable[[str], bool],
                  allowed: str) -> tuple[str, ...]:
    """``specs`` as a tuple, each one checked (``check``: field ``name``, ``allowed``)."""
    specs = tuple(specs)
    for spec in specs:
        check(is_allowed(spec), name, allowed, spec)
    return specs


def _opponent_pool(specs: tuple[str, ...], member: Callable[..., Any], cfg: HuntingConfig,
                   device: str, rows_per_world: int, trust: bool = False) -> OpponentPool:
    """The pool of ``member(spec, cfg, device, trust)`` for each spec, the worlds split among
    them (``trust``: load .zip members with their pickles)."""
    return OpponentPool([member(s, cfg, device, trust) for s in specs], rows_per_world, specs)


@dataclasses.dataclass
class PoolPredatorArgs(predators_mod.PredatorArgs):
    """A predators run of self-play whose prey is a pool (world b faces prey_pool[b mod n])."""

    prey_pool: tuple[str, ...] = ()
    """The prey the worlds are split among: scripted model names or prey policy .zip files."""

    def validate(self) -> None:
        super().validate()
        self.prey_pool = _checked_pool(
            "prey_pool", self.prey_pool, lambda s: s in PREY_MODELS or _is_zip(s),
            f"scripted models {PREY_MODELS} or existing prey policy .zip files")

    def prey_policy(self) -> Any:
        if not self.prey_pool:
            return super().prey_policy()
        return _opponent_pool(self.prey_pool, prey_member, self.hunting_config(), self.device, 1,
                              self.trust_pickle)


@dataclasses.dataclass
class PoolPreyArgs(prey_mod.PreyArgs):
    """A prey run of self-play whose robots are a pool (world b faces robot_pool[b mod n])."""

    robot_pool: tuple[str, ...] = ()
    """The robots the worlds are split among: 'paper' (the config's controller) or robot .zip."""

    def validate(self) -> None:
        super().validate()
        self.robot_pool = _checked_pool(
            "robot_pool", self.robot_pool, lambda s: s == PAPER or _is_zip(s),
            f"{PAPER!r} or existing robot policy .zip files")

    def robot_policy(self) -> Any:
        if not self.robot_pool:
            return super().robot_policy()
        cfg = self.hunting_config()
        return _opponent_pool(self.robot_pool, robot_member, cfg, self.device, cfg.n_robots,
                              self.trust_pickle)


@dataclasses.dataclass
class SelfPlayArgs(TrainArgs):
    """Alternate training of robots and prey, each against a pool of the other's past policies
    and fixed references (or, --no-pool, the other's latest policy)."""

    resume_may_change: ClassVar[frozenset[str]] = RESUME_MAY_CHANGE | {"rounds", "plot"}

    total_timesteps: int = 100_000
    """Target total of each side's run in each round (timesteps per side per round)."""
    rounds: int = 3
    """Rounds; each trains the robots, then the prey."""
    prey: str = "apollonius"
    """Scripted prey: the first fixed reference (in the robots' pool and the matrix)."""
    prey_refs: tuple[str, ...] = ("straight",)
    """More scripted prey references for the robots' pool and the cross-play matrix."""
    pool: bool = True
    """Train against the pool (references + all earlier frozen policies); off = the latest."""
    freeze: Literal["best", "last"] = "best"
    """Which model of a side's round is frozen into the pool and carried on: best.zip or last."""
    scenario: str = "random"
    """Scenario: 'random' (seeded placements, 2 obstacles), 'chase' or 'paper'."""
    robots_start: str = ""
    """Direct robot policy (.zip / .npz) to start from (e.g. a runs/…/best.zip); empty = new."""
    prey_start: str = ""
    """Prey policy (.zip/.npz, or ppo) to start from (in the robots' pool from round 0)."""
    plot: bool = True
    """Save selfplay.png (needs matplotlib)."""

    def validate(self) -> None:
        # before the base class builds the HuntingConfig, so the error names --scenario
        check(self.scenario in SCENARIOS, "scenario", f"one of {SCENARIOS}", self.scenario)
        check(self.prey in PREY_MODELS, "prey", f"one of {PREY_MODELS}", self.prey)
        self.prey_refs = tuple(self.prey_refs)
        for ref in self.prey_refs:
            check(ref in PREY_MODELS, "prey_refs", f"scripted models from {PREY_MODELS}", ref)
        check(self.freeze in ("best", "last"), "freeze", "'best' or 'last'", self.freeze)
        super().validate()
        check(isinstance(self.rounds, int) and self.rounds >= 1, "rounds", "an integer >= 1",
              self.rounds)
        self.robots_start = shipped(self.robots_start, "robot")
        self.prey_start = shipped(self.prey_start, "prey")
        for name in ("robots_start", "prey_start"):
            v = getattr(self, name)
            check(not v or _is_zip(v), name, "empty or an existing SB3 model (.zip or "
                  "code-free .npz)", v)
        if self.robots_start:  # the rounds train direct robots (and pools mix direct ones)
            check(saved_robot_action(self.robots_start) == "direct",
                  "robots_start", "a direct robot policy, not a residual or shielded one",
                  self.robots_start)
        check(not self.export, "export", "empty for selfplay (each round has its own folder)",
              self.export)
        check(not self.init, "init", "empty for selfplay (--robots-start, --prey-start)",
              self.init)

    @classmethod
    def resumed_run(cls, spec: str) -> Path:
        path = Path(spec)
        check((path / ARGS).is_file() and path.is_dir(), "resume",
              "a selfplay run folder (holding args.json)", spec)
        return path

    def validate_resume(self) -> None:
        self.resumed_run(self.resume)  # each side's segment checks its own target

    def start_timesteps(self) -> int:
        return 0

    def base_config(self) -> HuntingConfig:
        return HuntingConfig(scenario=self.scenario, n_robots=4, prey=self.prey)

    def ignored_config(self) -> dict[str, str]:
        out = super().ignored_config()
        out["prey"] = "set it with --prey"
        # the prey-model fields that no scripted reference reads
        ignored = [ignored_by_prey_model(ref) for ref in self.references()]
        out.update({k: why for k, why in ignored[0].items() if all(k in i for i in ignored)})
        return out

    def default_name(self) -> str:
        return f"selfplay_{self.algo}_seed{self.seed}"

    def references(self) -> list[str]:
        """The scripted prey references, --prey first, without repeats."""
        return list(dict.fromkeys((self.prey, *self.prey_refs)))


def _side_args(cls: type, args: SelfPlayArgs, name: str, init: str, **extra: Any) -> Any:
    """The arguments of one side's run of a round: the shared ones, its folder inside the
    self-play folder, resumed if an earlier segment was interrupted there, else started from
    ``init`` (that side's previous model; '' = new)."""
    common = {f.name: getattr(args, f.name) for f in dataclasses.fields(TrainArgs)}
    folder = args.run_dir() / name
    resume = str(folder) if (folder / LAST).is_file() and args.resume else ""
    common.update(name=name, runs_dir=str(args.run_dir()), resume=resume, init="" if resume
                  else init, overwrite=True, export="", scenario=args.scenario)
    common.update(extra)
    return cls(**common)


def _finished(run_dir: Path) -> bool:
    """The side's run in ``run_dir`` reached its target (timing.json says so)."""
    path = run_dir / TIMING
    return path.is_file() and not json.loads(path.read_text()).get("interrupted", True)


def _frozen(folder: Path, freeze: str) -> str:
    """The model of a finished side's run that goes into the pool: best.zip (when evaluated)
    or last.zip."""
    best = folder / BEST
    return str(best if freeze == "best" and best.is_file() else folder / LAST)


def _side(module: Any, cls: type, args: SelfPlayArgs, name: str, init: str,
          **extra: Any) -> tuple[str, dict[str, Any] | None]:
    """Train (or resume, or reuse when finished) one side's run of a round; returns its frozen
    model and its output (None when reused)."""
    folder = args.run_dir() / name
    if args.resume and _finished(folder):
        return _frozen(folder, args.freeze), None
    out = module.train(_side_args(cls, args, name, init, **extra))
    return _frozen(folder, args.freeze), out


def _predators_run(args: SelfPlayArgs, k: int, init: str, pool: list[str]) -> Any:
    if len(pool) == 1:
        return _side(predators_mod, predators_mod.PredatorArgs, args, f"round{k}_predators",
                     init, prey=pool[0])
    return _side(predators_mod, PoolPredatorArgs, args, f"round{k}_predators", init,
                 prey=args.prey, prey_pool=tuple(pool))


def _prey_run(args: SelfPlayArgs, k: int, init: str, pool: list[str]) -> Any:
    if len(pool) == 1:
        return _side(prey_mod, prey_mod.PreyArgs, args, f"round{k}_prey", init,
                     predators="" if pool[0] == PAPER else pool[0])
    return _side(prey_mod, PoolPreyArgs, args, f"round{k}_prey", init, robot_pool=tuple(pool))


def _interrupted(out: dict[str, Any] | None) -> bool:
    return out is not None and bool(out["timing"]["interrupted"])


def train(args: SelfPlayArgs, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run (or resume) all rounds; returns the per-round rows (also in selfplay.json), the
    cross-play matrix (crossplay.json) and ``interrupted`` (Ctrl-C stopped a side)."""
    run_dir = prepare_run_dir(args, "selfplay", extra)
    path = run_dir / "selfplay.json"
    history: list[dict[str, Any]] = json.loads(path.read_text()) if (
        args.resume and path.is_file()) else []
    prey_zip, robots_zip = args.prey_start, args.robots_start
    if history:
        prey_zip, robots_zip = history[-1]["prey"], history[-1]["robots"]
    start_prey = [args.prey_start] if args.prey_start else []
    start_robots = [args.robots_start] if args.robots_start else []
    interrupted = False
    matrix = load_matrix(run_dir) if args.resume else None
    for k in range(len(history), args.rounds):
        if args.pool:
            prey_pool = [*args.references(), *start_prey, *(h["prey"] for h in history)]
        else:  # round 0 hunts --prey-start, else the scripted --prey
            prey_pool = [prey_zip or args.prey]
        robots_zip, out = _predators_run(args, k, robots_zip, prey_pool)
        if _interrupted(out):
            interrupted = True
            break
        if args.pool:
            robot_pool = [PAPER, *start_robots, *(h["robots"] for h in history), robots_zip]
        else:
            robot_pool = [robots_zip]
        prey_zip, out = _prey_run(args, k, prey_zip, robot_pool)
        if _interrupted(out):
            interrupted = True
            break
        row: dict[str, Any] = {"round": k, "robots": robots_zip, "prey": prey_zip,
                               "prey_pool": prey_pool, "robot_pool": robot_pool}
        history.append(row)
        matrix = update_matrix(args, history, matrix)
        write_json(run_dir / CROSSPLAY, matrix)
        label = f"round{k}"
        row["learned_vs_learned"] = matrix["cells"][cell_key(label, label)]
        row["robots_vs_scripted"] = matrix["cells"][cell_key(label, args.prey)]
        row["paper_vs_prey"] = matrix["cells"][cell_key(PAPER, label)]
        write_json(path, history)
        if args.verbose:
            print(json.dumps(row, indent=1, default=str))
    if args.plot and history and matrix is not None:
        plot_selfplay(matrix, run_dir / "selfplay.png")
    return {"run_dir": str(run_dir), "rounds": history, "crossplay": matrix,
            "interrupted": interrupted}


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_train_args(SelfPlayArgs, argv, "hunting-env train selfplay")
    out = train(args, {"command": ["hunting-env", "train", "selfplay", *(argv or [])]})
    from .report import print_rounds

    print_rounds(out["rounds"], matchup_labels(args.prey), out["run_dir"])
    verdict = (out["crossplay"] or {}).get("not_worse", {})
    if verdict:
        print(f"no worse against the fixed references than at the start: {verdict['ok']}")
    if out["interrupted"]:
        print(f"interrupted: resume with hunting-env train selfplay --resume {out['run_dir']}")
    return 130 if out["interrupted"] else 0
