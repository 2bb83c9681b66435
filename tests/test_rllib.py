"""``hunting-env train rllib``: arguments (everywhere), and where Ray RLlib is installed (the
``[rllib]`` venv, see .ci/run) a short multi-agent PPO run with one env runner that
checkpoints, resumes, exports and is evaluated by the harness; a learned prey trained
against frozen robots loaded from that run; the robots' centralised critic (``--critic
central``) on both runners."""

from __future__ import annotations

import importlib.util
import json
import logging
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hunting_env.train import cli
from hunting_env.train import rllib as tr
from hunting_env.train.common import build_parser

from hunting_env.policies.mlp import MLPPolicy

HAS_RAY = importlib.util.find_spec("ray") is not None
# Small but real: 50-step episodes end several times per 500-step batch, so resets, episode
# ends, evaluations and checkpoints all happen within a few thousand env steps. Two worlds
# per env runner (a vector env) split the batch evenly: RLlib samples exactly 500 per batch.
TINY = ["--train-batch-size", "500", "--minibatch-size", "250", "--num-epochs", "1",
        "--num-envs-per-env-runner", "2",
        "--net-arch", "16", "--eval-freq", "1000", "--checkpoint-freq", "1000",
        "--eval-episodes", "2", "--no-progress-bar", "--config", "max_cycles=50"]


# -- without Ray -------------------------------------------------------------------------------
def test_the_train_command_lists_rllib_and_its_options_document_themselves() -> None:
    assert "rllib" in cli.MODES and "rllib" in cli._usage()
    text = build_parser(tr.RLlibArgs, "hunting-env train rllib", "").format_help()
    for flag in ("--name", "--runs-dir", "--seed", "--total-timesteps", "--num-env-runners",
                 "--resume", "--config", "--address", "--prey", "--train", "--init-robot",
                 "--benchmark-steps", "--critic"):
        assert flag in text, flag


@pytest.mark.parametrize(("kwargs", "flag"), [
    ({"prey": "cat"}, "--prey"),
    ({"train": ("prey",)}, "--train"),  # no prey module without --prey agent
    ({"prey": "agent", "train": ("robot", "robot")}, "--train"),
    ({"prey": "agent", "init_robot": "no/such/run"}, "--init-robot"),
    ({"resume": "no/such/run"}, "--resume"),
    ({"config": ("prey=turn",)}, "--config"),
    ({"config": ("no_such_field=1",)}, "--config"),
    ({"address": "auto", "num_cpus": 4}, "--num-cpus"),
    ({"total_timesteps": 0}, "--total-timesteps"),
    ({"activation": "gelu"}, "--activation"),
    ({"gamma": 1.5}, "--gamma"),
    ({"vector_env": "sync"}, "--vector-env"),
    ({"runner_resources": ("node2",)}, "--runner-resources"),
    ({"runner_resources": ("node2=0",)}, "--runner-resources"),
    ({"runner_resources": ("CPU=1",)}, "--runner-resources"),
    ({"runner_timeout_s": 0.0}, "--runner-timeout-s"),
    ({"critic": "mappo"}, "--critic"),
])
def test_bad_arguments_name_the_option(kwargs: dict[str, Any], flag: str) -> None:
    with pytest.raises(ValueError, match=flag):
        tr.RLlibArgs(**kwargs)


def test_a_module_from_another_run_must_fit(tmp_path: Path) -> None:
    run = tmp_path / "earlier"
    tr.module_checkpoint(run, "robot").mkdir(parents=True)
    record = {"args": {"net_arch": [64, 64], "activation": "tanh"},
              "config": {"n_robots": 4, "obs_obstacles": 2}}
    (run / "args.json").write_text(json.dumps(record))
    assert tr.RLlibArgs(init_robot=str(run)).init_robot == str(run)  # it fits
    for kwargs, what in (({"net_arch": (16,)}, "net_arch"),
                         ({"config": ("n_robots=3",)}, "n_robots"),
                         ({"activation": "relu"}, "activation"),
                         ({"critic": "central"}, "critic")):  # a central critic's inputs
        with pytest.raises(ValueError, match=f"--init-robot.*{what}"):
            tr.RLlibArgs(init_robot=str(run), **kwargs)
    with pytest.raises(ValueError, match="--init-prey.*no 'prey' module"):
        tr.RLlibArgs(init_prey=str(run))
    with pytest.raises(ValueError, match="--init-prey.*checkpoint has a 'prey' module"):
        tr.RLlibArgs(prey="agent", init_prey=str(run))


def test_modules_and_mapping() -> None:
    assert tr.RLlibArgs().modules() == ("robot",)
    both = tr.RLlibArgs(prey="agent")
    assert both.modules() == both.trained() == ("robot", "prey")
    assert tr.RLlibArgs(prey="agent", train=("prey",)).trained() == ("prey",)
    assert [tr.module_for(a) for a in ("robot_0", "robot_3", "prey")] == ["robot", "robot",
                                                                          "prey"]
    assert tr.RLlibArgs(prey="agent", seed=3).run_dir() == Path("runs/rllib_agent_seed3")


@pytest.mark.skipif(HAS_RAY, reason="Ray is installed here")
def test_without_ray_the_error_says_what_to_install(tmp_path: Path) -> None:
    with pytest.raises(ImportError, match=r"hunting-env\[rllib\]"):
        tr.main(["--runs-dir", str(tmp_path), *TINY])


# -- with Ray ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ray_session() -> Any:
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.rllib")
    # one local Ray for the module (train() then leaves it running): its start costs ~10 s
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.ERROR)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def robots_run(ray_session: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2000 env steps with one env runner and a learning rate of 1e-3, then 1000 more resumed
    from the checkpoint by ``--resume RUN --total-timesteps 1000`` alone (every other argument
    comes from the run's record); the first segment's args.json is kept as
    ``first_segment_args.json``."""
    runs = tmp_path_factory.mktemp("runs")
    base = ["--runs-dir", str(runs), *TINY]
    assert tr.main([*base, "--name", "robots", "--total-timesteps", "2000",
                    "--num-env-runners", "1", "--learning-rate", "1e-3"]) == 0
    run = runs / "robots"
    first = json.loads((run / "timing.json").read_text())
    assert first["timesteps"] == 2000
    (run / "first_segment_timing.json").write_text(json.dumps(first))
    (run / "first_segment_args.json").write_text((run / "args.json").read_text())
    assert tr.main(["--resume", str(run), "--total-timesteps", "1000"]) == 0
    return run


def test_run_folder_checkpoint_and_resume(robots_run: Path) -> None:
    run = robots_run
    for name in ("args.json", "evaluations.json", "timing.json", "last_robot.npz",
                 "best_robot.npz", "checkpoint/rllib_checkpoint.json"):
        assert (run / name).is_file(), name
    assert not (run / "checkpoint.tmp").exists() and not (run / "checkpoint.old").exists()
    assert any((run / "tb").rglob("events.out.tfevents.*"))
    rec = json.loads((run / "args.json").read_text())
    assert {"ray", "gymnasium", "torch", "pettingzoo"} <= set(rec["versions"])
    assert rec["script"] == "rllib" and len(rec["previous_segments"]) == 1
    timing = json.loads((run / "timing.json").read_text())
    # the resumed segment continued the restored step count
    assert timing["timesteps"] == 3000 and timing["segment_timesteps"] == 1000
    evals = json.loads((run / "evaluations.json").read_text())
    assert [e["timesteps"] for e in evals] == [1000, 2000, 3000]
    assert all(0 <= e["enclosure_rate"] <= 1 and e["score_side"] == "robot" for e in evals)
    assert sum(e["best"] for e in evals) >= 1


def test_resume_keeps_the_runs_arguments_and_every_segments_record(robots_run: Path) -> None:
    """Issue 26: ``--resume RUN --total-timesteps N`` alone resumed the run with its own
    hyperparameters (not the defaults: learning rate 3e-4, batch 4000), and args.json keeps the
    first segment's record as it was."""
    first = json.loads((robots_run / "first_segment_args.json").read_text())
    rec = json.loads((robots_run / "args.json").read_text())
    assert first["args"]["learning_rate"] == 1e-3 and first["args"]["train_batch_size"] == 500
    changed = {k for k in rec["args"] if rec["args"][k] != first["args"][k]}
    assert changed == {"resume", "total_timesteps"}, changed
    assert rec["args"]["resume"] == str(robots_run) and rec["args"]["total_timesteps"] == 1000
    assert rec["config"] == first["config"]
    assert rec["previous_segments"] == [first]  # recorded, not overwritten
    # the resumed algorithm was built from the recorded arguments
    args = tr.RLlibArgs(**{k: tuple(v) if isinstance(v, list) else v
                           for k, v in rec["args"].items()})
    config = tr.build_config(args)
    assert config.lr == 1e-3 and config.train_batch_size_per_learner == 500


def test_resume_refuses_a_change_it_cannot_honour(robots_run: Path) -> None:
    before = (robots_run / "args.json").read_text()
    for flag, value in (("--learning-rate", "3e-4"), ("--train-batch-size", "4000"),
                        ("--seed", "1"), ("--net-arch", "64"), ("--critic", "central")):
        with pytest.raises(ValueError, match=f"{flag}=.*as in the resumed run"):
            tr.parse_resumed(["--resume", str(robots_run), flag, value])
    # options of where and how long it samples may change
    args = tr.parse_resumed(["--resume", str(robots_run), "--num-env-runners", "3",
                             "--total-timesteps", "7", "--eval-freq", "0"])
    assert (args.num_env_runners, args.total_timesteps, args.eval_freq) == (3, 7, 0)
    assert args.learning_rate == 1e-3 and args.run_dir() == robots_run
    # code that builds the arguments itself is checked against the record as well
    with pytest.raises(ValueError, match="--train-batch-size=4000 .*as in the resumed run"):
        tr.train(tr.RLlibArgs(resume=str(robots_run)))
    assert (robots_run / "args.json").read_text() == before  # refused before writing


def test_existing_run_is_refused_and_resume_must_match(robots_run: Path) -> None:
    base = ["--runs-dir", str(robots_run.parent), *TINY]
    before = (robots_run / "args.json").read_text()
    with pytest.raises(FileExistsError, match="--resume"):
        tr.main([*base, "--name", "robots"])
    with pytest.raises(ValueError, match="--prey"):
        tr.main([*base, "--resume", str(robots_run), "--prey", "agent"])
    with pytest.raises(ValueError, match="n_robots"):
        tr.main([*base[:-2], "--config", "max_cycles=50", "n_robots=3",
                 "--resume", str(robots_run)])
    assert (robots_run / "args.json").read_text() == before  # refused before writing


def test_export_acts_like_the_rllib_module(robots_run: Path) -> None:
    """The NumPy export gives the actions RLlib's module gives (deterministic: the clipped
    Gaussian mean) on observations of the real env."""
    import torch
    from ray.rllib.core.rl_module.rl_module import RLModule

    from hunting_env import hunting_v2

    module = RLModule.from_checkpoint(tr.module_checkpoint(robots_run, "robot"))
    policy = MLPPolicy.load(robots_run / "last_robot.npz")
    assert policy.source["timesteps"] == 3000 and policy.side == "robot"
    env = hunting_v2.parallel_env(scenario="random", max_cycles=50)
    obs, _ = env.reset(seed=5)
    rows = []
    for _ in range(30):
        batch = np.stack([obs[a] for a in env.agents])
        rows.append(batch)
        actions, _ = policy.predict(batch)
        obs, *_ = env.step(dict(zip(env.agents, actions, strict=True)))
    x = np.concatenate(rows)
    with torch.no_grad():
        out = module.forward_inference({"obs": torch.as_tensor(x)})["action_dist_inputs"]
    want = np.clip(out.numpy()[:, :2], -1, 1)
    np.testing.assert_allclose(policy.predict(x)[0], want, rtol=1e-5, atol=1e-6)


def test_hunting_env_evaluate_runs_the_export(robots_run: Path, tmp_path: Path) -> None:
    from hunting_env.baselines import evaluate

    out = tmp_path / "eval"
    assert evaluate.main(["--predators", str(robots_run / "best_robot.npz"), "deviated",
                          "--prey", "apollonius", "--scenarios", "random", "--episodes", "3",
                          "--max-cycles", "50", "--out", str(out), "--no-gif", "--no-plots",
                          "--no-progress"]) == 0
    rows = json.loads((out / "results.json").read_text())["results"]
    assert [r["predator"] for r in rows] == ["best_robot", "deviated"]
    assert all(r["episodes"] == 3 for r in rows)


def test_learned_prey_against_frozen_robots_from_a_run(robots_run: Path, tmp_path: Path
                                                      ) -> None:
    """--prey agent --train prey --init-robot RUN: the robot module starts from RUN's and
    stays frozen while the prey module learns (0 env runners: sampling in this process)."""
    assert tr.main(["--runs-dir", str(tmp_path), *TINY, "--name", "prey", "--prey", "agent",
                    "--train", "prey", "--init-robot", str(robots_run),
                    "--total-timesteps", "1000", "--eval-freq", "0"]) == 0
    run = tmp_path / "prey"
    frozen, source = (MLPPolicy.load(run / "last_robot.npz"),
                      MLPPolicy.load(robots_run / "last_robot.npz"))
    for a, b in zip(frozen.weights + frozen.biases, source.weights + source.biases, strict=True):
        np.testing.assert_array_equal(a, b)
    prey = MLPPolicy.load(run / "last_prey.npz")
    assert prey.side == "prey" and prey.source["timesteps"] == 1000
    (last,) = json.loads((run / "evaluations.json").read_text())
    assert last["score_side"] == "prey" and "prey_vs_controller_enclosure_rate" in last


# -- the batched env runners (train.rllib_vector) ----------------------------------------------
@pytest.mark.parametrize(("prey", "critic"), [(None, "local"), ("agent", "local"),
                                             ("agent", "central")])
def test_batched_vector_env_steps_like_the_pettingzoo_path(prey: str | None, critic: str
                                                          ) -> None:
    """HuntingVectorMultiAgentEnv (one HuntingBatchEnv of B worlds) in lockstep with RLlib's
    stock vector env over B PettingZoo envs (what --vector-env pettingzoo runs), the same
    seed and actions: the same observations, rewards, terminateds and truncateds every step,
    through several episode ends and the next-step autoresets that follow them; with the
    central critic the robots' rows (own observation, then the global state) built from the
    batch env's arrays equal the PettingZoo env's observation followed by its state()."""
    pytest.importorskip("ray.rllib")
    from hunting_env.train.rllib_vector import HuntingVectorMultiAgentEnv
    from ray.rllib.env.vector.sync_vector_multi_agent_env import SyncVectorMultiAgentEnv

    args = tr.RLlibArgs(prey="agent" if prey else "apollonius",
                        config=("max_cycles=15", "capture='contact'"))
    cfg, b = args.hunting_config(), 3
    ref = SyncVectorMultiAgentEnv(
        [lambda: tr.make_env({"config": cfg, "prey": prey, "critic": critic})] * b)
    vec = HuntingVectorMultiAgentEnv(cfg, b, prey=prey, critic=critic)
    assert vec.single_observation_spaces == ref.single_observation_spaces
    assert vec.single_action_spaces == ref.single_action_spaces
    obs_ref, _ = ref.reset(seed=7)
    obs, _ = vec.reset(seed=7)
    rng = np.random.default_rng(0)
    ended = [False] * b
    episodes_ended = 0
    for _ in range(50):
        assert len(obs) == len(obs_ref) == b
        for mine, theirs in zip(obs, obs_ref, strict=True):
            assert mine.keys() == theirs.keys()
            for agent in theirs:
                np.testing.assert_array_equal(mine[agent], theirs[agent])
        # a world that ended last step gets no actions: the vector env resets it now
        actions = [{} if done else {a: rng.uniform(-1.2, 1.2, 2).astype(np.float32) for a in o}
                   for o, done in zip(obs_ref, ended, strict=True)]
        out_ref, out = ref.step(actions), vec.step(actions)
        obs_ref, obs = out_ref[0], out[0]
        for k in (1, 2, 3):  # rewards, terminateds, truncateds
            assert list(out[k]) == list(out_ref[k])
        ended = [t["__all__"] or u["__all__"] for t, u in zip(out[2], out[3], strict=True)]
        episodes_ended += sum(ended)
    assert episodes_ended >= 6  # 50 steps of 15-step episodes in 3 worlds: boundaries covered
    with pytest.raises(ValueError, match="one dict per world"):
        vec.step([{}])


def test_batched_runner_falls_back_to_rllibs_loop_for_whole_episodes(ray_session: Any
                                                                      ) -> None:
    """``sample(num_episodes=…)`` (and random actions) run RLlib's own loop over the same
    batched vector env (next-step autoreset): whole MultiAgentEpisodes, every robot mapped to
    the ``robot`` module; a fast ``sample`` afterwards starts fresh episodes."""
    args = tr.RLlibArgs(num_envs_per_env_runner=4, train_batch_size=200, minibatch_size=100,
                        config=("max_cycles=20",))
    algo = tr.build_config(args).build_algo()
    try:
        runner = algo.env_runner
        assert type(runner.env).__name__ == "HuntingVectorMultiAgentEnv"
        episodes = runner.sample(num_episodes=4)
        assert len(episodes) >= 4 and all(e.is_done and e.env_steps() == 20 for e in episodes)
        assert {e.module_for(a) for e in episodes for a in e.agent_ids} == {"robot"}
        pieces = runner.sample(num_timesteps=40)
        assert sum(p.env_steps() for p in pieces) == 40
        assert all(p.t_started == 0 for p in pieces)  # fresh episodes after RLlib's loop
    finally:
        algo.stop()


@pytest.mark.parametrize("critic", ["local", "central"])
def test_batched_runner_episodes_replay_on_the_pettingzoo_env(ray_session: Any, critic: str
                                                              ) -> None:
    """The fast runner's episode pieces (every agent, two sample calls, several episodes per
    world) replayed through hunting_v2.parallel_env worlds with the runner's seeds and the
    actions it took (clipped, as the env got them): the same observations, rewards and episode
    ends; a piece cut by the end of a call continues in the next call's piece. With the
    central critic a robot's observation is the env's followed by its state() (the final
    state at an episode's end)."""
    from hunting_env.train.rllib_vector import AgentPiece

    from hunting_env import hunting_v2

    args = tr.RLlibArgs(prey="agent", num_envs_per_env_runner=3, train_batch_size=60,
                        minibatch_size=60, critic=critic,
                        config=("max_cycles=15", "capture='contact'"))
    algo = tr.build_config(args).build_algo()
    try:
        runner = algo.env_runner
        pieces = runner.sample(num_timesteps=3 * 40) + runner.sample(num_timesteps=3 * 20)
        seed = runner._seed
    finally:
        algo.stop()
    assert all(isinstance(p, AgentPiece) for p in pieces)
    assert sum(p.env_steps() for p in pieces) == 3 * 60  # one world's pieces count its steps
    assert {p.module_id for p in pieces if p.agent_id == "prey"} == {"prey"}

    def seen(env: Any, obs: dict[str, np.ndarray], agent: str) -> np.ndarray:
        """What the runner should have recorded of ``agent``."""
        if critic == "local" or agent == "prey":
            return obs[agent]
        return np.concatenate([obs[agent], env.state()])

    ends = 0
    for w in range(3):
        env = hunting_v2.parallel_env(args.hunting_config(), prey="agent")
        obs, _ = env.reset(seed=seed + w)
        mine = [p for p in pieces if p.world == w]
        # the pieces of world w in time order, one per agent each
        steps: list[dict[str, AgentPiece]] = []
        for p in mine:
            if not steps or p.agent_id in steps[-1]:
                steps.append({})
            steps[-1][p.agent_id] = p
        t_in_episode = 0
        for group in steps:
            first = group["robot_0"]
            assert first.t_started == t_in_episode
            for agent, p in group.items():
                np.testing.assert_array_equal(p.get_observations(0), seen(env, obs, agent))
            for t in range(len(first)):
                actions = {a: np.clip(p.get_actions(t), -1, 1) for a, p in group.items()}
                obs, rewards, term, trunc, _ = env.step(actions)
                for agent, p in group.items():
                    np.testing.assert_array_equal(p.get_observations(t + 1),
                                                  seen(env, obs, agent))
                    assert p.get_rewards(t) == rewards[agent]
                done = term["robot_0"] or trunc["robot_0"]
                assert done == (t == len(first) - 1 and first.is_done)
            t_in_episode += len(first)
            if first.is_done:
                assert first.is_terminated == term["robot_0"]
                ends += 1
                obs, _ = env.reset()
                t_in_episode = 0
    assert ends >= 9  # 60 steps of at most 15-step episodes in each of 3 worlds


# -- the robots' centralised critic (--critic central) -----------------------------------------
def test_the_central_input_is_the_robots_observation_then_the_global_state() -> None:
    """``central_observations`` on the batch env's arrays gives, per robot, the PettingZoo env's
    observation of that robot followed by its ``state()`` (same seeds, mid-episode), in
    ``robot_observation_space(cfg, "central")``: (N + 1)·D + Dp features; ``"local"`` is the
    env's own space."""
    from hunting_env.train.rllib_modules import central_observations, robot_observation_space

    from hunting_env import hunting_v2
    from hunting_env.envs.batch import HuntingBatchEnv

    cfg = tr.RLlibArgs(config=("n_robots=3",)).hunting_config()
    batch = HuntingBatchEnv(cfg, 2)
    batch.reset(seed=5)
    envs = [hunting_v2.parallel_env(cfg) for _ in range(2)]
    pz = [env.reset(seed=5 + b)[0] for b, env in enumerate(envs)]
    actions = np.random.default_rng(1).uniform(-1, 1, (6, 2, 3, 2)).astype(np.float32)
    for step in actions:
        obs, *_ = batch.step(step)
        pz = [env.step({f"robot_{i}": step[b, i] for i in range(3)})[0]
              for b, env in enumerate(envs)]
    rows = central_observations(obs.robot, obs.prey)
    space = robot_observation_space(cfg, "central")
    d, state_dim = envs[0].observation_space("robot_0").shape[0], envs[0].state_space.shape[0]
    assert rows.shape == (2, 3, d + state_dim) == (2, 3, 4 * d + obs.prey.shape[-1])
    assert space.shape == (d + state_dim,) and rows.dtype == np.float32
    for b, env in enumerate(envs):
        for i in range(3):
            want = np.concatenate([pz[b][f"robot_{i}"], env.state()])
            np.testing.assert_array_equal(rows[b, i], want)
            assert space.contains(rows[b, i])
    assert robot_observation_space(cfg, "local") == envs[0].observation_space("robot_0")
    with pytest.raises(ValueError, match="critic"):
        robot_observation_space(cfg, "global")


def _robot_module(args: Any) -> Any:
    """The robot module of a run with ``args`` built on its own (fresh weights)."""
    from gymnasium.spaces import Box
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )

    spec = tr.module_spec(args, "robot")
    spec.module_class = spec.module_class or DefaultPPOTorchRLModule  # RLlib's default
    spec.observation_space = tr.robot_observation_space(args.hunting_config(), args.critic)
    spec.action_space = Box(-1.0, 1.0, (2,), np.float32)
    spec.model_config = {**tr.model_config(args), **(spec.model_config or {})}
    return spec.build()


def _in_features(encoder: Any) -> int:
    from torch import nn

    return next(m for m in encoder.modules() if isinstance(m, nn.Linear)).in_features


def test_the_central_value_reads_another_robots_observation_and_the_actor_does_not() -> None:
    """Robot 0's input with robot 1's observation in the global state swapped for robot 1's
    observation in another world (robot 0's own observation unchanged): the central module's
    value changes, its action distribution does not (decentralized execution); the local
    module (RLlib's default, as before) reads robot 0's own observation alone."""
    pytest.importorskip("ray.rllib")
    import torch

    central = tr.RLlibArgs(critic="central", net_arch=(16,))
    local = tr.RLlibArgs(net_arch=(16,))
    assert tr.module_spec(local, "robot").module_class is None  # RLlib's default module
    cfg = central.hunting_config()
    d = tr.robot_observation_space(cfg, "local").shape[0]
    envs = [tr.make_env({"config": cfg, "prey": None, "critic": "central"}) for _ in range(2)]
    x, other = (env.reset(seed=s)[0] for env, s in zip(envs, (3, 4), strict=True))
    y = x["robot_0"].copy()
    y[2 * d:3 * d] = other["robot_1"][:d]  # the state's robot-1 block: robot 1 elsewhere
    assert not np.array_equal(y, x["robot_0"]) and np.array_equal(y[:d], x["robot_0"][:d])
    rows = torch.as_tensor(np.stack([x["robot_0"], y]))

    module = _robot_module(central)
    width = d + envs[0].par_env.state_space.shape[0]
    assert module.observation_space.shape == (width,)
    assert _in_features(module.encoder.critic_encoder) == width
    assert _in_features(module.encoder.actor_encoder) == d
    with torch.no_grad():
        values = module.compute_values({"obs": rows}).numpy()
        dist = module.forward_inference({"obs": rows})["action_dist_inputs"].numpy()
    assert values.shape == (2,) and abs(values[0] - values[1]) > 1e-6
    np.testing.assert_array_equal(dist[0], dist[1])

    module = _robot_module(local)
    assert module.observation_space.shape == (d,)
    assert _in_features(module.encoder.critic_encoder) == d
    with torch.no_grad():
        values = module.compute_values({"obs": rows[:, :d]}).numpy()
    assert values[0] == values[1]


def test_central_actor_weights_reach_a_remote_runner(ray_session: Any) -> None:
    """With the central critic a remote env runner acts with the learner's actor: after two
    iterations and a weight sync its actor encoder and policy head equal the learner's (the
    runners' copy of the critic is RLlib's business: not synced, as with a local critic)."""

    def robot_weights(runner: Any) -> dict[str, np.ndarray]:  # run inside the runner (a
        # nested function: Ray ships it by value, the test module is not importable there)
        return {k: v.detach().cpu().numpy()
                for k, v in runner.module["robot"].state_dict().items()}

    args = tr.RLlibArgs(critic="central", num_env_runners=1, num_envs_per_env_runner=2,
                        train_batch_size=200, minibatch_size=100, num_epochs=1, net_arch=(16,),
                        config=("max_cycles=50",))
    algo = tr.build_config(args).build_algo()
    try:
        (before,) = algo.env_runner_group.foreach_env_runner(robot_weights,
                                                             local_env_runner=False)
        algo.train()
        algo.train()
        algo.env_runner_group.sync_weights(from_worker_or_learner_group=algo.learner_group,
                                           inference_only=True)
        learner = {k: v.detach().cpu().numpy() for k, v in
                   algo.learner_group._learner.module["robot"].state_dict().items()}
        (remote,) = algo.env_runner_group.foreach_env_runner(robot_weights,
                                                             local_env_runner=False)
    finally:
        algo.stop()
    actor = [k for k in remote if k.startswith(("encoder.actor_encoder.", "pi."))]
    assert len(actor) >= 4 and any(k.endswith("weight") for k in actor)
    for k in actor:
        np.testing.assert_array_equal(remote[k], learner[k], err_msg=k)
    assert not np.array_equal(remote["pi.net.mlp.0.weight"], before["pi.net.mlp.0.weight"])


@pytest.fixture(scope="module")
def central_run(ray_session: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """--critic central: 1000 env steps on the batched runner (sampling in this process),
    then 500 more resumed on the PettingZoo runner (--vector-env may change on resume)."""
    runs = tmp_path_factory.mktemp("central")
    assert tr.main(["--runs-dir", str(runs), *TINY, "--name", "central", "--critic", "central",
                    "--total-timesteps", "1000", "--eval-freq", "0"]) == 0
    run = runs / "central"
    assert tr.main(["--resume", str(run), "--vector-env", "pettingzoo",
                    "--total-timesteps", "500"]) == 0
    return run


def test_central_critic_trains_on_both_runners_and_exports_a_local_actor(central_run: Path,
                                                                        tmp_path: Path) -> None:
    from hunting_env.baselines import evaluate
    from ray.rllib.core.rl_module.rl_module import RLModule

    run = central_run
    rec = json.loads((run / "args.json").read_text())
    assert rec["args"]["critic"] == "central" and rec["args"]["vector_env"] == "pettingzoo"
    assert [s["args"]["vector_env"] for s in rec["previous_segments"]] == ["batched"]
    timing = json.loads((run / "timing.json").read_text())
    assert timing["timesteps"] == 1500 and timing["critic"] == "central"
    # the trained critic reads the central input, the actor the robot's own observation
    module = RLModule.from_checkpoint(tr.module_checkpoint(run, "robot"))
    assert type(module).__name__ == "CentralCriticPPOTorchRLModule"
    cfg = tr.RLlibArgs(config=("max_cycles=50",)).hunting_config()
    d = tr.robot_observation_space(cfg, "local").shape[0]
    width = tr.robot_observation_space(cfg, "central").shape[0]
    assert _in_features(module.encoder.critic_encoder) == width
    assert _in_features(module.encoder.actor_encoder) == d
    policy = MLPPolicy.load(run / "best_robot.npz")
    assert policy.obs_dim == d and policy.side == "robot"
    out = tmp_path / "eval"
    assert evaluate.main(["--predators", str(run / "best_robot.npz"), "--prey", "straight",
                          "--scenarios", "random", "--episodes", "2", "--max-cycles", "50",
                          "--out", str(out), "--no-gif", "--no-plots", "--no-progress"]) == 0
    rows = json.loads((out / "results.json").read_text())["results"]
    assert [(r["predator"], r["episodes"]) for r in rows] == [("best_robot", 2)]
    # the critic is part of the run: a resume may not change it
    with pytest.raises(ValueError, match="--critic=.*as in the resumed run"):
        tr.parse_resumed(["--resume", str(run), "--critic", "local"])


# -- a two-node Ray cluster on this machine ---------------------------------------------------
def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_two_node_cluster_run_survives_losing_the_runners_node(tmp_path: Path) -> None:
    """A real multi-node run: a Ray head (1 CPU: the driver and learner) and a second node
    (``--resources '{"node2": 2}'``, 2 CPUs) started with ``ray start``; ``--runner-resources
    node2=1`` puts both env runners on the second node. Once the first checkpoint is written
    the second node is killed (SIGKILL to its raylet and workers); the run stops by itself
    (exit status 3: no runner sampled for --runner-timeout-s) with its checkpoint intact, and
    ``--resume`` continues it on the surviving head node (runners without the node2 resource)
    from the checkpoint's step count."""
    import os
    import shutil
    import signal
    import subprocess
    import sys
    import tempfile
    import time

    pytest.importorskip("ray.rllib")
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_DEDUP_LOGS": "0"}
    port = _free_port()
    address = f"127.0.0.1:{port}"
    logs = tmp_path / "logs"
    logs.mkdir()

    def start(name: str, *flags: str) -> subprocess.Popen:
        # --block: the node lives as long as this process group, which the test kills
        return subprocess.Popen([str(bin_dir / "ray"), "start", "--block",
                                 "--node-ip-address=127.0.0.1", *flags],
                                start_new_session=True, env=env,
                                stdout=(logs / f"{name}.log").open("w"),
                                stderr=subprocess.STDOUT)

    def wait_nodes(n: int) -> None:
        probe = ("import ray, sys; ray.init(address=sys.argv[1], logging_level='ERROR'); "
                 "print(sum(x['Alive'] for x in ray.nodes()))")
        for _ in range(60):
            out = subprocess.run([sys.executable, "-c", probe, address], env=env,
                                 capture_output=True, text=True)
            if out.returncode == 0 and out.stdout.strip().splitlines()[-1:] == [str(n)]:
                return
            time.sleep(1)
        raise AssertionError(f"the cluster did not reach {n} nodes: {out.stdout} {out.stderr}")

    # a temp dir of its own: `ray start --head` leaves its address there, where a later local
    # ray.init() (which reads /tmp/ray's) must not find a dead cluster; short for Ray's sockets
    temp_dir = tempfile.mkdtemp(prefix="ray", dir="/tmp")
    head = start("head", "--head", f"--port={port}", "--num-cpus=1", f"--temp-dir={temp_dir}",
                 "--include-dashboard=false", "--disable-usage-stats")
    node2 = None
    try:
        wait_nodes(1)
        node2 = start("node2", f"--address={address}", "--num-cpus=2",
                      '--resources={"node2": 2}')
        wait_nodes(2)
        runs = tmp_path / "runs"
        base = [sys.executable, "-m", "hunting_env.train.rllib", *TINY, "--runs-dir", str(runs),
                "--eval-freq", "0", "--checkpoint-freq", "500"]
        first = subprocess.Popen([*base, "--name", "two", "--address", address,
                                  "--num-env-runners", "2", "--runner-resources", "node2=1",
                                  "--total-timesteps", "20000", "--runner-timeout-s", "5"],
                                 env=env, stdout=(logs / "train.log").open("w"),
                                 stderr=subprocess.STDOUT)
        run = runs / "two"
        checkpoint = run / "checkpoint" / "rllib_checkpoint.json"
        deadline = time.monotonic() + 150
        while not checkpoint.exists() and first.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert checkpoint.exists(), (logs / "train.log").read_text()[-3000:]
        os.killpg(node2.pid, signal.SIGKILL)  # the runners' node dies mid-run
        node2.wait()
        assert first.wait(timeout=120) == 3, (logs / "train.log").read_text()[-3000:]
        timing = json.loads((run / "timing.json").read_text())
        assert timing["stopped"] and 500 <= timing["timesteps"] < 20000
        # both runners sampled on the second node, the learner on the head
        assert [n["resources"].get("node2") for n in timing["env_runner_nodes"]] == [2.0, 2.0]
        assert "node2" not in timing["learner_node"]["resources"]
        assert not (run / "checkpoint.tmp").exists()
        # the checkpoint is intact: resume on the node that is left (runners anywhere)
        stopped_at = timing["timesteps"]
        out = subprocess.run([*base[:3], "--resume", str(run), "--runner-resources",
                              "--num-env-runners", "1", "--total-timesteps", "500"],
                             env=env, capture_output=True, text=True, timeout=150)
        assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
        timing = json.loads((run / "timing.json").read_text())
        assert timing["timesteps"] == stopped_at + 500 and not timing["stopped"]
        assert timing["env_runner_nodes"][0]["node_id"] == timing["learner_node"]["node_id"]
        rec = json.loads((run / "args.json").read_text())
        assert len(rec["previous_segments"]) == 1 and rec["args"]["runner_resources"] == []
    finally:
        for proc in (node2, head):
            if proc is not None and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
        shutil.rmtree(temp_dir, ignore_errors=True)
