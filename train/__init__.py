"""Stable-Baselines3 training for hunting_env (needs the ``[train]`` extra).

- ``train.prey``: the prey learns to escape (PPO, or SAC) from the paper's controller or a
  given robot policy.
- ``train.predators``: one parameter-shared PPO policy drives every robot from its own
  observation, against a scripted or a learned prey.
- ``train.selfplay``: alternating rounds, each side against the other's latest frozen policy.
- ``train.args``: the argument dataclasses (tyro builds the command line from them);
  ``train.runs``: run folders; ``train.evaluation``: match-up scores; ``train.callbacks``:
  evaluation, Ctrl-C, progress; ``train.models``: model set-up and the training loop;
  ``train.report``: the result tables.

Command line: ``hunting-env train prey|predators|selfplay [options]``; every run writes
``runs/<name>/`` (args.json, TensorBoard logs, last.zip, best.zip, evaluations.json,
timing.json). ``--total-timesteps`` is a run's target total; ``--resume runs/<name>`` continues
a run (after Ctrl-C, say) in its folder up to it.
"""
