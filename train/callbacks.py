"""What runs alongside ``model.learn``: the periodic evaluation, Ctrl-C handling, the progress bar
and the env-time meter (Stable-Baselines3 callbacks and a VecEnv wrapper).

Ctrl-C (SIGINT): :class:`Interrupt` turns the first one into a request to stop; its callback
ends ``learn`` at the next env step (after any update or evaluation in progress), and the
trainer then saves ``last.zip`` — with the step count of the samples learned from, so that
``--resume`` goes on with the same rollouts and evaluation steps as an uninterrupted run —
and ``timing.json`` (``interrupted: true``). A second Ctrl-C
raises ``KeyboardInterrupt`` at once; the files already written stay whole (they are renamed
into place).
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper

from .runs import BEST, EVALUATIONS, LAST, save_model, write_json


class Interrupt(BaseCallback):
    """Stops training at the next env step once :attr:`requested` (set by the first SIGINT
    while :meth:`installed`, or by :meth:`request`). :attr:`learned_timesteps` is the step
    count at the start of the last rollout: the samples the model has learned from (those of
    the rollout cut short are dropped with it)."""

    def __init__(self) -> None:
        super().__init__()
        self.requested = False
        self.learned_timesteps = 0

    def _on_training_start(self) -> None:
        self.learned_timesteps = self.model.num_timesteps

    def _on_rollout_start(self) -> None:
        self.learned_timesteps = self.model.num_timesteps

    def request(self, *_: Any) -> None:
        """Ask training to stop; the second request (a second Ctrl-C) aborts at once."""
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print("\nCtrl-C: stopping after this step and saving last.zip (Ctrl-C again to abort "
              "without saving)", file=sys.stderr, flush=True)

    @contextmanager
    def installed(self) -> Iterator[Interrupt]:
        """SIGINT calls :meth:`request` inside the block (the previous handler is restored)."""
        previous = signal.signal(signal.SIGINT, self.request)
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, previous)

    def _on_step(self) -> bool:
        return not self.requested


class HuntingEvalCallback(BaseCallback):
    """Evaluates the model with ``evaluate(model) -> metrics`` each time the step count crosses
    a multiple of ``eval_freq`` (one schedule for the whole run, resumed or not) and once at the
    end (not after a Ctrl-C); logs ``eval/<metric>`` to TensorBoard, saves ``last.zip`` and,
    whenever ``score(metrics)`` beats the best so far, ``best.zip``, then appends to
    ``evaluations.json``. A resumed run continues the file: entries after the checkpoint's step
    (a run resumed from best.zip) are dropped, so the timesteps only ever increase."""

    def __init__(self, evaluate: Callable[[Any], dict[str, float]],
                 score: Callable[[dict[str, float]], tuple[float, ...]], eval_freq: int,
                 run_dir: Path, interrupt: Interrupt | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.evaluate_fn, self.score_fn = evaluate, score
        self.eval_freq, self.run_dir = eval_freq, Path(run_dir)
        self.interrupt = interrupt
        self.eval_seconds = 0.0
        self.history: list[dict[str, Any]] = []
        self.best: tuple[float, ...] | None = None

    def _on_training_start(self) -> None:
        path = self.run_dir / EVALUATIONS
        if path.exists():  # resuming: the best so far stays the one to beat
            self.history = [h for h in json.loads(path.read_text())
                            if h["timesteps"] <= self.num_timesteps]
            scores = [tuple(h["score"]) for h in self.history]
            self.best = max(scores) if scores else None

    @property
    def last_evaluated(self) -> int:
        return self.history[-1]["timesteps"] if self.history else 0

    def _on_step(self) -> bool:
        if (self.eval_freq > 0
                and self.num_timesteps // self.eval_freq > self.last_evaluated // self.eval_freq):
            self.run_evaluation()
        return True

    def _on_training_end(self) -> None:
        if self.interrupt is not None and self.interrupt.requested:
            return  # stop quickly; the next segment evaluates on schedule
        if self.last_evaluated != self.num_timesteps:
            self.run_evaluation()

    def run_evaluation(self) -> dict[str, float]:
        t0 = time.perf_counter()
        metrics = self.evaluate_fn(self.model)
        score = tuple(float(s) for s in self.score_fn(metrics))
        for key, value in metrics.items():
            self.logger.record(f"eval/{key}", value)
        seconds = time.perf_counter() - t0
        self.eval_seconds += seconds
        self.logger.record("eval/seconds", seconds)
        improved = self.best is None or score > self.best
        # last.zip before evaluations.json: the file never lists a step beyond the checkpoint
        save_model(self.model, self.run_dir / LAST)
        if improved:
            self.best = score
            save_model(self.model, self.run_dir / BEST)
        self.history.append({"timesteps": int(self.num_timesteps), **metrics,
                             "score": list(score), "best": improved})
        write_json(self.run_dir / EVALUATIONS, self.history)
        if self.verbose:
            print(f"[eval] t={self.num_timesteps} {metrics} {'(best)' if improved else ''}")
        return metrics


class RichProgress(BaseCallback):
    """A rich progress bar from the run's first step to ``end``, the step count the run will
    reach (PPO collects whole rollouts, so it may pass the target), with steps/s and the time
    left."""

    def __init__(self, end: int, description: str = "training") -> None:
        super().__init__()
        self.end, self.description = int(end), description

    def _on_training_start(self) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                 MofNCompleteColumn(), TextColumn("steps"), TimeElapsedColumn(),
                                 TextColumn("<"), TimeRemainingColumn(), transient=False)
        self.progress.start()
        self.task = self.progress.add_task(self.description, total=self.end,
                                           completed=self.num_timesteps)

    def _on_step(self) -> bool:
        self.progress.update(self.task, completed=self.num_timesteps)
        return True

    def _on_training_end(self) -> None:
        self.progress.update(self.task, completed=self.num_timesteps)
        self.progress.stop()


class TimedVecEnv(VecEnvWrapper):
    """Pass-through VecEnv wrapper that adds up the wall time spent in the env's
    ``step_wait`` (s), to tell env time from network time."""

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        t0 = time.perf_counter()
        out = self.venv.step_wait()
        self.seconds += time.perf_counter() - t0
        return out


__all__ = ["HuntingEvalCallback", "Interrupt", "RichProgress", "TimedVecEnv"]
