"""Stable-Baselines3 training for hunting_env (needs the ``[train]`` extra).

- ``train.prey``: the prey learns to escape (PPO, or SAC) from the paper's controller or a
  given robot policy.
- ``train.predators``: one parameter-shared PPO policy drives every robot from its own
  observation, against a scripted or a learned prey.
- ``train.selfplay``: alternating rounds, each side against the other's latest frozen policy.
- ``train.common``: argument dataclasses → argparse, run folders, the evaluation callback.

Command line: ``hunting-env train prey|predators|selfplay [options]``; every run writes
``runs/<name>/`` (args.json, TensorBoard logs, last.zip, best.zip, evaluations.json).
"""
