"""The views a user imports, each a thin adapter over the batched core (``hunting_env.core``):

- :mod:`~hunting_env.envs.pettingzoo`: ``HuntingEnv``, the PettingZoo ``ParallelEnv`` (its
  versioned module is ``hunting_env.hunting_v2``);
- :mod:`~hunting_env.envs.batch`: ``HuntingBatchEnv``, B worlds stepped as arrays, and
  :mod:`~hunting_env.envs.views`, how one learner sees it;
- :mod:`~hunting_env.envs.gym` and :mod:`~hunting_env.envs.gym_vector`: the Gymnasium envs
  ``hunting_env/PreyEscape-v2`` and ``hunting_env/Predators-v2`` and their vector entry points;
- :mod:`~hunting_env.envs.sb3`: native Stable-Baselines3 ``VecEnv``s (imports SB3 and torch);
- their support: :mod:`~hunting_env.envs.infos` (the flat infos), :mod:`~hunting_env.envs.bounds`
  (finite observation bounds), :mod:`~hunting_env.envs.checks` (argument checks),
  :mod:`~hunting_env.envs.predictors` (the ``prey`` argument); :mod:`~hunting_env.envs.vector`
  is the 1.0 compatibility module.

Nothing is imported here, so ``import hunting_env.envs.gym`` never loads SB3 or PettingZoo. The
old paths (``hunting_env.batch``, ``hunting_env.env``, ``hunting_env.sb3``, …) are these very
modules (``hunting_env._aliases``).
"""
