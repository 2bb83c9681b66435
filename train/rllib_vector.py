"""RLlib env runners on the batched core: one ``HuntingBatchEnv`` steps all of a runner's worlds.

RLlib's multi-agent ``EnvRunner`` (new API stack) steps a ``VectorMultiAgentEnv``; the stock one
(``SyncVectorMultiAgentEnv``, built by RLlib's multi-agent ``make_vec``) loops over B single
envs, here B PettingZoo envs behind ``ParallelPettingZooEnv``: B core calls per step.
:class:`HuntingVectorMultiAgentEnv` is the same interface over one
:class:`~hunting_env.envs.batch.HuntingBatchEnv` of B worlds, so a step of all B worlds is one
compiled call; :class:`HuntingEnvRunner` is RLlib's ``MultiAgentEnvRunner`` building it
instead of ``make_vec`` (``PPOConfig.env_runners(env_runner_cls=HuntingEnvRunner)``), everything
else (episodes, connectors, module calls, metrics) RLlib's own.

What the runner sees is what the PettingZoo path gives it, world for world (a lockstep test,
``tests/test_rllib.py``): world b of a reset with seed s is the PettingZoo env reset with seed
s + b (the batch env's and the stock vector env's convention alike); the observations (clipped
into their bounds), the per-agent rewards, ``terminateds`` / ``truncateds`` with ``"__all__"``;
and the stock vector env's ``next_step`` autoreset: after a world's last step, the next
``step`` ignores that world's (empty) actions and returns its first observation of a new
episode (continuing the world's generator), rewards 0 and flags False. Only the infos differ:
empty dicts (PPO reads none; the PettingZoo path's per-agent diagnostics cost a dict per agent
per step; evaluation reads episodes through the harness, not RLlib's infos).

With ``critic="central"`` (``--critic central``) each robot's observation is followed by its
world's global state (``train.rllib_modules.central_observations``, the layout of
``HuntingEnv.state()``): what the centralised critic reads; the PettingZoo path gets the same
rows from :class:`CentralStatePettingZooEnv`. The prey's observation is unchanged.
"""

from __future__ import annotations

import time
import uuid
from typing import Any

import numpy as np
from gymnasium.spaces import Box, Dict

from hunting_env.core.config import HuntingConfig
from hunting_env.envs.batch import HuntingBatchEnv
from hunting_env.envs.bounds import ObservationBounds
from hunting_env.envs.pettingzoo import PREY_AGENT, robot_agent

from .rllib_modules import central_observations, robot_observation_space

try:  # importable without Ray (the class bodies need Ray's bases: only built with it)
    from ray.rllib.env.multi_agent_env import MultiAgentEnv
    from ray.rllib.env.multi_agent_env_runner import MultiAgentEnvRunner
    from ray.rllib.env.single_agent_episode import SingleAgentEpisode
    from ray.rllib.env.vector.vector_multi_agent_env import VectorMultiAgentEnv
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
except ImportError:  # pragma: no cover - the [rllib] venv has Ray
    MultiAgentEnv = MultiAgentEnvRunner = VectorMultiAgentEnv = object  # type: ignore[misc,assignment]
    SingleAgentEpisode = ParallelPettingZooEnv = object  # type: ignore[misc,assignment]


class CentralStatePettingZooEnv(ParallelPettingZooEnv):  # type: ignore[misc,valid-type]
    """RLlib's ``ParallelPettingZooEnv`` over a ``hunting_v2.parallel_env`` whose robots'
    observations are followed by the env's ``state()`` (``--critic central`` with
    ``--vector-env pettingzoo``; the batched runner builds the same rows from its arrays).
    The prey's observation, rewards, flags and infos are the env's."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.robots = [a for a in env.possible_agents if a != PREY_AGENT]
        central = robot_observation_space(env.unwrapped.config, "central")
        self.observation_spaces = {a: central if a in self.robots else env.observation_space(a)
                                   for a in env.possible_agents}
        self.observation_space = Dict({a: self.observation_spaces[a] for a in self._agent_ids})

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, infos = super().reset(seed=seed, options=options)
        return self._central(obs), infos

    def step(self, action_dict: dict[str, Any]) -> tuple:
        obs, *rest = super().step(action_dict)
        return (self._central(obs), *rest)

    def _central(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        state = self.par_env.state()  # after an episode's last step: its final state
        for agent in self.robots:
            if agent in obs:
                obs[agent] = np.concatenate([obs[agent], state])
        return obs


class AgentPiece(SingleAgentEpisode):  # type: ignore[misc,valid-type]
    """One agent's piece of one world's episode (what :class:`HuntingBatchedEnvRunner`
    returns), a ``SingleAgentEpisode`` that counts its world's env steps once: RLlib sums
    ``env_steps()`` over the returned episodes to fill a batch of env steps, and the N + 1
    agents of a world step together, so only the piece of the world's first agent reports
    them (``agent_steps()`` is every piece's own length). ``world``: the world's index in its
    runner's batch."""

    def __init__(self, counts_env_steps: bool, world: int, **kwargs: Any) -> None:
        self.counts_env_steps, self.world = counts_env_steps, world
        super().__init__(**kwargs)

    def env_steps(self) -> int:
        return len(self) if self.counts_env_steps else 0

    def agent_steps(self) -> int:
        return len(self)


class WorldSpaces(MultiAgentEnv):  # type: ignore[misc,valid-type]
    """The agents and spaces of one world, as RLlib's runner reads them off each sub-env
    (``env.envs[i].unwrapped``: ``possible_agents``, ``get_observation_space``, …); it does
    not step (the batch env does). The same spaces as ``hunting_v2.parallel_env`` (the
    robots' widened by the global state with ``critic="central"``)."""

    def __init__(self, config: HuntingConfig, prey_agent: bool, critic: str = "local") -> None:
        super().__init__()
        bounds = ObservationBounds(config)
        robots = [robot_agent(i) for i in range(config.n_robots)]
        self.possible_agents = robots + ([PREY_AGENT] if prey_agent else [])
        self.agents = list(self.possible_agents)
        robot_space = robot_observation_space(config, critic)
        self.observation_spaces = {a: robot_space for a in robots}
        if prey_agent:
            self.observation_spaces[PREY_AGENT] = bounds.prey.box()
        self.action_spaces = {a: Box(-1.0, 1.0, (2,), dtype=np.float32)
                              for a in self.possible_agents}
        self.observation_space = Dict(self.observation_spaces)
        self.action_space = Dict(self.action_spaces)


class HuntingVectorMultiAgentEnv(VectorMultiAgentEnv):  # type: ignore[misc,valid-type]
    """B hunting worlds as RLlib's ``VectorMultiAgentEnv`` over one ``HuntingBatchEnv``.

    ``reset(seed=s)`` seeds world b with s + b; ``step(actions)`` takes one
    ``{agent: action (2,)}`` dict per world (empty for a world that ended last step: it is
    reset now) and returns per-world lists of dicts: observations, rewards, terminateds and
    truncateds (with ``"__all__"``), infos (empty). See the module docstring.

    Args:
        config: the world (a ``HuntingConfig``).
        num_envs: B, the worlds stepped together.
        prey: None (the config's scripted prey) or ``"agent"`` (the prey is an agent).
        critic: ``"local"`` (the robots' observations as the env gives them) or
            ``"central"`` (each followed by the world's global state: the module docstring).
    """

    metadata: dict[str, Any] = {"autoreset_mode": "next_step"}

    def __init__(self, config: HuntingConfig, num_envs: int, prey: str | None = None,
                 critic: str = "local") -> None:
        super().__init__()
        if prey not in (None, "agent"):
            raise ValueError(f"prey={prey!r} is invalid: allowed None (the config's scripted "
                             "model) or 'agent'")
        self.batch = HuntingBatchEnv(config, num_envs, prey=prey, autoreset="NextStep")
        self.num_envs = self.batch.num_envs
        self.prey_agent = prey == "agent"
        view = WorldSpaces(self.batch.cfg, self.prey_agent, critic)  # checks critic
        self.central = critic == "central"
        self.envs = [view] * self.num_envs  # what the runner reads spaces from, per world
        self.robots = [robot_agent(i) for i in range(self.batch.n_robots)]
        self.single_observation_spaces = view.observation_spaces
        self.single_action_spaces = view.action_spaces
        self.single_observation_space = view.observation_space
        self.single_action_space = view.action_space
        self.render_mode = None
        self._ended = np.zeros(self.num_envs, dtype=bool)  # ended last step: reset this one
        self._robot_actions = np.zeros((self.num_envs, self.batch.n_robots, 2), np.float32)
        self._prey_actions = np.zeros((self.num_envs, 2), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[list[dict[str, np.ndarray]], list[dict[str, Any]]]:
        """Reset every world (world b with seed + b; None continues each world's generator)."""
        super().reset(seed=seed, options=options)
        obs, _ = self.batch.reset(seed=seed)
        self._ended[:] = False
        return self._observations(obs), [{} for _ in range(self.num_envs)]

    def step(self, actions: list[dict[str, Any]]) -> tuple[list, list, list, list, list]:
        """Step every world one control step (see the class docstring)."""
        if len(actions) != self.num_envs:
            raise ValueError(f"actions has {len(actions)} entries: allowed one dict per world "
                             f"({self.num_envs})")
        robot, prey, robots = self._robot_actions, self._prey_actions, self.robots
        robot[:] = 0.0
        for i, act in enumerate(actions):
            if act:  # empty for a world reset in this step (its actions are ignored)
                robot[i] = [act[a] for a in robots]
                if self.prey_agent:
                    prey[i] = act[PREY_AGENT]
        obs, rewards, terminated, truncated, _ = self.batch.step(
            robot, prey if self.prey_agent else None)
        robot_r = rewards.robot.tolist()
        prey_r = rewards.prey.tolist() if self.prey_agent else None
        agents = self.robots + ([PREY_AGENT] if self.prey_agent else [])
        term_l, trunc_l = terminated.tolist(), truncated.tolist()
        rew, terms, truncs = [], [], []
        for i in range(self.num_envs):
            r = dict(zip(robots, robot_r[i], strict=True))
            if prey_r is not None:
                r[PREY_AGENT] = prey_r[i]
            rew.append(r)
            te, tr = term_l[i], trunc_l[i]
            t = dict.fromkeys(agents, te)
            t["__all__"] = te
            terms.append(t)
            t = dict.fromkeys(agents, tr)
            t["__all__"] = tr
            truncs.append(t)
        self._ended = terminated | truncated
        return (self._observations(obs), rew, terms, truncs,
                [{} for _ in range(self.num_envs)])

    def _observations(self, obs: Any) -> list[dict[str, np.ndarray]]:
        """Per-world observation dicts (rows of the batch env's fresh arrays)."""
        robots = self.robots
        robot = central_observations(obs.robot, obs.prey) if self.central else obs.robot
        out = [dict(zip(robots, world, strict=True)) for world in robot]
        if self.prey_agent:
            for d, p in zip(out, obs.prey, strict=True):
                d[PREY_AGENT] = p
        return out

    def render(self) -> None:
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self.batch.close()


class HuntingEnvRunner(MultiAgentEnvRunner):  # type: ignore[misc,valid-type]
    """RLlib's ``MultiAgentEnvRunner`` stepping a :class:`HuntingVectorMultiAgentEnv` of
    ``num_envs_per_env_runner`` worlds (``env_config``: ``config`` a ``HuntingConfig``,
    ``prey`` None or ``"agent"``, ``critic`` ``"local"`` or ``"central"``, as the PettingZoo
    env creator takes) instead of RLlib's ``make_vec`` over single envs; the rest is RLlib's
    runner."""

    def make_env(self) -> None:
        from ray.rllib.callbacks.utils import make_callback
        from ray.rllib.env.env_context import EnvContext

        if self.env is not None:
            self.env.close()
            del self.env
        env_ctx = self.config.env_config
        if not isinstance(env_ctx, EnvContext):
            env_ctx = EnvContext(env_ctx, worker_index=self.worker_index,
                                 num_workers=self.config.num_env_runners,
                                 remote=self.config.remote_worker_envs)
        self.env = HuntingVectorMultiAgentEnv(env_ctx["config"],
                                              self.config.num_envs_per_env_runner,
                                              prey=env_ctx.get("prey"),
                                              critic=env_ctx.get("critic", "local"))
        self.num_envs = self.env.num_envs
        self._needs_initial_reset = True
        make_callback("on_environment_created", callbacks_objects=self._callbacks,
                      callbacks_functions=self.config.callbacks_on_environment_created,
                      kwargs={"env_runner": self, "metrics_logger": self.metrics,
                              "env": self.env.unwrapped, "env_context": env_ctx})


class HuntingBatchedEnvRunner(HuntingEnvRunner):
    """An env runner that samples its worlds without RLlib's per-world, per-agent loop.

    RLlib's runner spends ≈ 1.5 ms of Python per world-step on bookkeeping (a
    ``MultiAgentEpisode`` per world, connectors splitting every batch into per-agent items,
    a metrics call per agent), 10–20× what the env itself costs, so batching the env alone
    does not speed it up. This runner keeps RLlib's module, its action distribution and its
    learner-facing output, and replaces the loop: per step one forward pass per module over
    every world's agents (rows ``b·N + i``), one ``HuntingBatchEnv.step`` (same-step autoreset,
    ``final_obs`` for ended worlds), the results written into arrays; at the end one
    ``SingleAgentEpisode`` per agent and episode piece, built from those arrays (each carrying
    its ``agent_id``, ``module_id`` and world episode id, which RLlib's learner connectors group
    by, as they do the pieces of ``MultiAgentEpisode``). What the learner gets is what
    RLlib's own runner would give it: observations (T + 1 per piece, the last one the episode's
    final observation or the one the next piece starts from), actions as sampled (the env gets
    them clipped to the action box, RLlib's ``clip``/``unsquash`` of a [−1, 1] box),
    ``action_logp`` and ``action_dist_inputs``, rewards, terminated / truncated.

    ``sample(num_timesteps=n)`` steps every world ceil(n / W) times (W worlds); the episodes'
    metrics (return, length, per agent and module) and step counts go to RLlib's metrics as
    its runner logs them. ``sample(num_episodes=…)`` and ``random_actions=True`` go to RLlib's
    own loop over the same vector env (which then starts fresh episodes). RLlib's episode
    callbacks (``on_episode_start`` / ``_step`` / ``_end``, ``on_sample_end``) are not called on
    the fast path: this project's trainer registers none.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._state: dict[str, Any] | None = None  # the worlds' ongoing episodes

    def make_env(self) -> None:
        super().make_env()
        self._state = None

    def sample(self, *, num_timesteps: int | None = None, num_episodes: int | None = None,
               explore: bool | None = None, random_actions: bool = False,
               force_reset: bool = False) -> list:
        if num_episodes is not None or random_actions or self.module is None:
            self._state = None  # RLlib's loop resets the worlds itself
            self.env.batch.autoreset = "NextStep"  # what RLlib's loop expects
            return super().sample(num_timesteps=num_timesteps, num_episodes=num_episodes,
                                  explore=explore, random_actions=random_actions,
                                  force_reset=True)
        from ray.rllib.utils.metrics import SAMPLE_TIMER

        if explore is None:
            explore = self.config.explore
        if num_timesteps is None:
            num_timesteps = self.config.get_rollout_fragment_length(self.worker_index) \
                * self.num_envs
        with self.metrics.log_time(SAMPLE_TIMER):
            if force_reset or self._state is None:
                self._reset_worlds()
            return self._sample_steps(max(1, -(-num_timesteps // self.num_envs)), explore)

    # -- the worlds' state between calls -----------------------------------------------------
    def _reset_worlds(self) -> None:
        env = self.env
        env.batch.autoreset = "SameStep"  # an ended world restarts within its last step
        obs, _ = env.batch.reset(seed=self._seed if self._state is None else None)
        b, agents = env.num_envs, self._agents()
        self._state = {
            "obs": obs, "episode": [self._new_id() for _ in range(b)],
            "agent_episode": [[self._new_id() for _ in agents] for _ in range(b)],
            "t": np.zeros(b, dtype=np.int64),  # steps into the current episode
            "returns": np.zeros((b, len(agents))), "started": [time.time()] * b,
        }

    @staticmethod
    def _new_id() -> str:
        return uuid.uuid4().hex

    def _agents(self) -> list[str]:
        return self.env.robots + ([PREY_AGENT] if self.env.prey_agent else [])

    def _act(self, module_id: str, obs: np.ndarray, explore: bool
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Actions, their log-probabilities and the distribution inputs of ``module_id``
        for observation rows ``obs`` (RLlib's own forward pass and distribution)."""
        import torch
        from ray.rllib.core.columns import Columns

        module = self.module[module_id]
        with torch.no_grad():
            x = {Columns.OBS: torch.from_numpy(obs)}
            if explore:
                out = module.forward_exploration(x)
                dist_cls = module.get_exploration_action_dist_cls()
            else:
                out = module.forward_inference(x)
                dist_cls = module.get_inference_action_dist_cls()
            inputs = out[Columns.ACTION_DIST_INPUTS]
            dist = dist_cls.from_logits(inputs)
            if not explore:
                dist = dist.to_deterministic()
            actions = dist.sample()
            logp = dist.logp(actions)
        return actions.numpy(), logp.numpy(), inputs.numpy()

    def _sample_steps(self, steps: int, explore: bool) -> list:
        """Step every world ``steps`` times; the pieces of episodes they make."""
        from ray.rllib.core.columns import Columns

        env, state = self.env, self._state
        assert state is not None
        b, n = env.num_envs, env.batch.n_robots
        agents = self._agents()
        prey = env.prey_agent
        mapping = self.config.policy_mapping_fn
        robot_module, prey_module = mapping(env.robots[0]), mapping(PREY_AGENT) if prey else None
        a = len(agents)
        obs0 = state["obs"]
        central = env.central

        def robot_rows(o: Any) -> np.ndarray:  # what RLlib sees of each robot (B, N, D')
            return central_observations(o.robot, o.prey) if central else o.robot

        d_r, d_p = robot_rows(obs0).shape[-1], obs0.prey.shape[-1]
        # [t] = acted on at step t; next_[t] = after step t (the final one if it ended)
        r_obs = np.empty((steps, b, n, d_r), np.float32)
        r_next = np.empty_like(r_obs)
        p_obs = np.empty((steps, b, d_p), np.float32) if prey else None
        p_next = np.empty_like(p_obs) if prey else None
        act = np.empty((steps, b, a, 2), np.float32)
        logp = np.empty((steps, b, a), np.float32)
        dist_in: np.ndarray | None = None
        rew = np.empty((steps, b, a))
        term = np.empty((steps, b), bool)
        trunc = np.empty((steps, b), bool)
        obs = obs0
        for t in range(steps):
            r_obs[t] = robot_rows(obs)
            ra, rl, ri = self._act(robot_module, r_obs[t].reshape(b * n, d_r), explore)
            if dist_in is None:
                dist_in = np.empty((steps, b, a, ri.shape[-1]), np.float32)
            act[t, :, :n], logp[t, :, :n], dist_in[t, :, :n] = (
                ra.reshape(b, n, 2), rl.reshape(b, n), ri.reshape(b, n, -1))
            prey_actions = None
            if prey:
                p_obs[t] = obs.prey
                pa, pl, pi = self._act(prey_module, obs.prey, explore)
                act[t, :, n], logp[t, :, n], dist_in[t, :, n] = pa, pl, pi
                prey_actions = np.clip(pa, -1.0, 1.0)
            obs, rewards, te, tr, info = env.batch.step(np.clip(act[t, :, :n], -1.0, 1.0),
                                                        prey_actions)
            rew[t, :, :n] = rewards.robot
            if prey:
                rew[t, :, n] = rewards.prey
            term[t], trunc[t] = te, tr
            final = info.get("final_obs")
            r_next[t] = robot_rows(obs if final is None else final)
            if prey:
                p_next[t] = obs.prey if final is None else final.prey
        state["obs"] = obs
        assert dist_in is not None
        episodes = self._pieces(steps, r_obs, r_next, p_obs, p_next, act, logp, dist_in, rew,
                                term, trunc, agents, mapping, Columns)
        self._log_steps(steps * b, agents, mapping)
        return episodes

    def _pieces(self, steps: int, r_obs: np.ndarray, r_next: np.ndarray, p_obs: Any,
                p_next: Any, act: np.ndarray, logp: np.ndarray, dist_in: np.ndarray,
                rew: np.ndarray, term: np.ndarray, trunc: np.ndarray, agents: list[str],
                mapping: Any, columns: Any) -> list:
        """One ``SingleAgentEpisode`` per agent and episode piece of the ``steps`` steps."""
        from ray.rllib.env.utils.infinite_lookback_buffer import InfiniteLookbackBuffer as Buf

        env, state = self.env, self._state
        assert state is not None
        n = env.batch.n_robots
        spaces, action_spaces = env.single_observation_spaces, env.single_action_spaces
        modules = [mapping(agent) for agent in agents]
        ended = term | trunc
        out = []
        for w in range(env.num_envs):
            cuts = np.flatnonzero(ended[:, w]).tolist()
            start = 0
            for stop in [*(c + 1 for c in cuts), steps]:
                if stop <= start:
                    continue
                done = stop - 1 in cuts
                te, tr = bool(term[stop - 1, w]), bool(trunc[stop - 1, w]) and not \
                    bool(term[stop - 1, w])
                t0 = int(state["t"][w])
                for j, agent in enumerate(agents):
                    if j < n:
                        o = np.concatenate([r_obs[start:start + 1, w, j],
                                            r_next[start:stop, w, j]])
                    else:
                        o = np.concatenate([p_obs[start:start + 1, w], p_next[start:stop, w]])
                    r = rew[start:stop, w, j]
                    out.append(AgentPiece(
                        j == 0, w, id_=state["agent_episode"][w][j],
                        observations=Buf(o), observation_space=spaces[agent],
                        infos=[{}] * len(o), actions=Buf(act[start:stop, w, j].copy()),
                        action_space=action_spaces[agent], rewards=Buf(r.copy()),
                        terminated=done and te, truncated=done and tr,
                        extra_model_outputs={
                            columns.ACTION_LOGP: Buf(logp[start:stop, w, j].copy()),
                            columns.ACTION_DIST_INPUTS: Buf(dist_in[start:stop, w, j].copy())},
                        t_started=t0, len_lookback_buffer=0, agent_id=agent,
                        module_id=modules[j], multi_agent_episode_id=state["episode"][w]))
                state["returns"][w] += rew[start:stop, w].sum(axis=0)
                state["t"][w] = t0 + (stop - start)
                if done:
                    self._episode_done(w, agents, modules)
                start = stop
        return out

    def _episode_done(self, w: int, agents: list[str], modules: list[str]) -> None:
        """Log world ``w``'s ended episode as RLlib's runner does; start its next one."""
        from ray.rllib.utils.metrics import NUM_EPISODES, NUM_EPISODES_LIFETIME

        state = self._state
        assert state is not None
        returns = state["returns"][w]
        per_module: dict[str, float] = {}
        for m, r in zip(modules, returns.tolist(), strict=True):
            per_module[m] = per_module.get(m, 0.0) + r
        length = int(state["t"][w])
        self._log_episode_metrics(length, float(returns.sum()),
                                  time.time() - state["started"][w],
                                  dict(zip(agents, returns.tolist(), strict=True)), per_module,
                                  dict.fromkeys(agents, length))
        self.metrics.log_value(NUM_EPISODES, 1, reduce="sum")
        self.metrics.log_value(NUM_EPISODES_LIFETIME, 1, reduce="lifetime_sum")
        state["episode"][w] = self._new_id()
        state["agent_episode"][w] = [self._new_id() for _ in agents]
        state["t"][w] = 0
        state["returns"][w] = 0.0
        state["started"][w] = time.time()

    def _log_steps(self, env_steps: int, agents: list[str], mapping: Any) -> None:
        """The step counts RLlib's runner logs per step, logged once per call."""
        from ray.rllib.utils.metrics import (
            NUM_AGENT_STEPS_SAMPLED,
            NUM_AGENT_STEPS_SAMPLED_LIFETIME,
            NUM_ENV_STEPS_SAMPLED,
            NUM_ENV_STEPS_SAMPLED_LIFETIME,
            NUM_MODULE_STEPS_SAMPLED,
            NUM_MODULE_STEPS_SAMPLED_LIFETIME,
        )

        m = self.metrics
        m.log_value(NUM_ENV_STEPS_SAMPLED, env_steps, reduce="sum")
        m.log_value(NUM_ENV_STEPS_SAMPLED_LIFETIME, env_steps, reduce="lifetime_sum",
                    with_throughput=True)
        per_module: dict[str, int] = {}
        for agent in agents:
            m.log_value((NUM_AGENT_STEPS_SAMPLED, agent), env_steps, reduce="sum")
            m.log_value((NUM_AGENT_STEPS_SAMPLED_LIFETIME, agent), env_steps,
                        reduce="lifetime_sum")
            module = mapping(agent)
            per_module[module] = per_module.get(module, 0) + env_steps
        for module, k in per_module.items():
            m.log_value((NUM_MODULE_STEPS_SAMPLED, module), k, reduce="sum")
            m.log_value((NUM_MODULE_STEPS_SAMPLED_LIFETIME, module), k, reduce="lifetime_sum")
