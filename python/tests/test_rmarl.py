"""The Python module against the reference and its own contract (run by ctest: python.pytest).

Environment: RMARL_GOLDEN (the golden episodes' folder), RMARL_BUILD (the build tree, for
rmarl-train and rmarlctl). PYTHONPATH holds BUILD/python.
"""
import gc
import glob
import json
import math
import os
import subprocess

import numpy as np
import pytest

import rmarl

GOLDEN = os.environ.get("RMARL_GOLDEN", os.path.join(os.path.dirname(__file__), "..", "..",
                                                     "tests", "data", "mpe_golden"))
BUILD = os.environ.get("RMARL_BUILD", "build")
SCENARIOS = ["simple_spread", "simple_push", "simple_adversary", "simple_tag"]
# Every game: the reference's nine and rmarl's own (docs/writing-a-game.md).
ALL_GAMES = SCENARIOS + ["simple", "simple_speaker_listener", "simple_reference", "simple_crypto",
                         "simple_world_comm", "simple_formation"]
# Each agent's action width (the movement part, then any communication part), from the
# reference's dimension table.
ACTION_DIMS = {"simple_spread": [5, 5, 5], "simple_push": [5, 5], "simple_adversary": [5, 5, 5],
               "simple_tag": [5, 5, 5, 5], "simple": [5], "simple_speaker_listener": [3, 5],
               "simple_reference": [15, 15], "simple_crypto": [4, 4, 4],
               "simple_world_comm": [9, 5, 5, 5, 5, 5], "simple_formation": [5, 5, 5, 5]}
PAPER = {"cooperative_navigation": "simple_spread", "keep_away": "simple_push",
         "physical_deception": "simple_adversary", "predator_prey": "simple_tag"}


def golden_files():
    files = sorted(glob.glob(os.path.join(GOLDEN, "*.json")))
    assert len(files) == 36, f"expected the 36 golden episodes in {GOLDEN}, found {len(files)}"
    return files


@pytest.mark.parametrize("path", golden_files(), ids=os.path.basename)
def test_golden_episode_bit_identical(path):
    g = json.load(open(path))
    env = rmarl.parallel_env(g["scenario"], obs_dtype=np.float64)
    s = g["initial_state"]
    state = {"goal": s["goal_landmark"], "agents": s["agents"], "landmarks": s["landmarks"]}
    obs, _ = env.reset(seed=0, options={"state": state})
    names = env.possible_agents
    for i, a in enumerate(names):
        np.testing.assert_array_equal(obs[a], np.array(g["initial_observations"][i]))
    overrides = {(o["t"], o["agent"]): o["reward"] for o in g["libm_exp_reward_overrides"]}
    for step in g["steps"]:
        actions = {a: np.array(step["actions"][i], dtype=np.float64) for i, a in enumerate(names)}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for i, a in enumerate(names):
            want = np.array(step["observations"][i])
            assert obs[a].dtype == np.float64
            assert np.array_equal(obs[a], want), f"t={step['t']} {a} observation"
            r = overrides.get((step["t"], i), step["rewards"][i])
            # lam = 0: the noisy reward is the true one; both bit for bit.
            assert infos[a]["true_reward"] == r, f"t={step['t']} {a} reward"
            assert rewards[a] == r
            assert terms[a] is False
        assert all(truncs.values()) == (step["t"] == len(g["steps"]))
    assert env.agents == []


def test_api_contract_shapes_dtypes_agents_spaces():
    for name in ALL_GAMES:
        env = rmarl.parallel_env(name, seed=3)
        obs, infos = env.reset()
        assert env.agents == env.possible_agents and len(env.agents) >= 1
        assert set(obs) == set(env.agents) and set(infos) == set(env.agents)
        for a in env.agents:
            space = env.observation_space(a)
            assert obs[a].dtype == np.float32 and obs[a].shape == space.shape
            assert env.action_space(a).shape == (ACTION_DIMS[name][env.agents.index(a)],)
            assert space.contains(obs[a])
        advs = [a for a in env.agents if a.startswith("adversary_")]
        goods = [a for a in env.agents if a.startswith("agent_")]
        assert len(advs) + len(goods) == len(env.agents)
        for t in range(25):
            acts = {a: env.action_space(a).sample() for a in env.agents}
            obs, rew, term, trunc, info = env.step(acts)
            assert set(rew) == set(term) == set(trunc) == set(info) == set(env.possible_agents)
            for a in env.possible_agents:
                assert isinstance(rew[a], float) and isinstance(info[a]["true_reward"], float)
                assert set(info[a]["metrics"]) == set(env.episode()["metrics"])
        assert all(trunc.values()) and env.agents == []
        with pytest.raises(RuntimeError, match="reset"):
            env.step(acts)


def test_names_and_aliases():
    assert sorted(n for n, _ in rmarl.scenarios()) == sorted(ALL_GAMES)
    for paper, mpe in PAPER.items():
        assert rmarl.parallel_env(paper).metadata["name"] == mpe
    assert rmarl.parallel_env("simple_tag").possible_agents == [
        "adversary_0", "adversary_1", "adversary_2", "agent_0"]
    assert rmarl.parallel_env("simple_spread").possible_agents == ["agent_0", "agent_1", "agent_2"]


def rollout(env, seed, steps=25):
    rng = np.random.default_rng(99)
    obs, _ = env.reset(seed=seed)
    trace = [np.concatenate([obs[a] for a in env.possible_agents])]
    for _ in range(steps):
        acts = {a: rng.random(5).astype(np.float32) for a in env.possible_agents}
        obs, rew, *_ = env.step(acts)
        trace.append(np.concatenate([obs[a] for a in env.possible_agents] +
                                    [np.array(list(rew.values()), np.float32)]))
    return trace


def test_seeds_reproducible_and_lambda_noises_rewards():
    a = rollout(rmarl.parallel_env("simple_tag", lam=2.0), seed=5)
    b = rollout(rmarl.parallel_env("simple_tag", lam=2.0), seed=5)
    c = rollout(rmarl.parallel_env("simple_tag", lam=2.0), seed=6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))
    env = rmarl.parallel_env("simple_spread", lam=2.0, kappa=2.0, seed=1)
    env.reset()
    diffs = []
    for _ in range(25):
        _, rew, _, _, info = env.step({a: np.full(5, 0.2, np.float32) for a in env.agents})
        diffs += [rew[a] - info[a]["true_reward"] for a in rew]
    assert any(d != 0 for d in diffs)
    assert all(abs(d) < 2.0 * 2.0 for d in diffs)  # lam * kappa: the truncation.


def test_bad_input_errors_name_agent_and_index():
    env = rmarl.parallel_env("simple_push", seed=1)
    env.reset()
    good = {a: np.zeros(5, np.float32) for a in env.agents}
    with pytest.raises(ValueError, match=r"actions\['agent_0'\]: shape \(4,\), want \(5,\)"):
        env.step({**good, "agent_0": np.zeros(4, np.float32)})
    bad = np.zeros(5, np.float32)
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"actions\['adversary_0'\]\[3\] = nan: not finite"):
        env.step({**good, "adversary_0": bad})
    with pytest.raises(TypeError, match=r"actions\['agent_0'\]: dtype int64, want float32"):
        env.step({**good, "agent_0": np.zeros(5, np.int64)})
    with pytest.raises(ValueError, match="no action for agent 'agent_0'"):
        env.step({"adversary_0": good["adversary_0"]})
    with pytest.raises(ValueError, match="unknown agent 'agent_7'"):
        env.step({**good, "agent_7": good["agent_0"]})
    with pytest.raises(ValueError, match="unknown name 'simple_nothing'.*simple_spread"):
        rmarl.parallel_env("simple_nothing")
    with pytest.raises(ValueError, match="lam"):
        rmarl.parallel_env("simple_push", lam=-1.0)
    with pytest.raises(ValueError, match="max_cycles"):
        rmarl.parallel_env("simple_push", max_cycles=0)
    vec = rmarl.VectorEnv("simple_push", 4, seed=1)
    with pytest.raises(ValueError, match=r"actions: shape \(4, 2, 4\), want \(4, 2, 5\)"):
        vec.step(np.zeros((4, 2, 4), np.float32))
    with pytest.raises(TypeError, match="actions: dtype float64, want float32"):
        vec.step(np.zeros((4, 2, 5), np.float64))
    a = np.zeros((4, 2, 5), np.float32)
    a[2, 1, 4] = np.inf
    with pytest.raises(ValueError, match="agent 1.*env 2.*4|agent 1.*4.*env 2|env 2.*agent 1"):
        vec.step(a)
    with pytest.raises(ValueError, match="num_envs"):
        rmarl.VectorEnv("simple_push", 0)


def test_vector_env_views_alias_engine_memory():
    vec = rmarl.VectorEnv("simple_adversary", 8, lam=1.0, seed=2)
    obs = vec.reset(seed=2)
    n, k = vec.num_agents, vec.num_envs
    assert len(obs) == n and [o.shape for o in obs] == [(k, d) for d in vec.obs_dims]
    rng = np.random.default_rng(0)
    acts = rng.random((k, n, 5)).astype(np.float32)
    obs1, rew, true, dones, limits = vec.step(acts)
    # No copy: the arrays are views of buffers the engine owns and overwrites in place.
    for o in obs1 + (rew, true, dones, limits):
        assert not o.flags.owndata and not o.flags.writeable
    assert rew.shape == (k, n) and true.shape == (k, n) and dones.shape == (k,)
    assert rew.dtype == np.float32 and dones.dtype == np.uint8
    before = [o.copy() for o in obs1] + [rew.copy()]
    ptrs = [o.__array_interface__["data"][0] for o in obs1] + [rew.__array_interface__["data"][0]]
    obs2, rew2, *_ = vec.step(rng.random((k, n, 5)).astype(np.float32))
    assert [o.__array_interface__["data"][0] for o in obs2] + [rew2.__array_interface__["data"][0]] == ptrs
    # The old views now show the new step's values (the same memory).
    assert any(not np.array_equal(b, o) for b, o in zip(before, list(obs1) + [rew]))
    np.testing.assert_array_equal(obs1[0], obs2[0])
    np.testing.assert_array_equal(rew, rew2)


def test_vector_env_views_survive_close_and_garbage_collection():
    vec = rmarl.VectorEnv("simple_spread", 16, seed=4)
    vec.reset(seed=4)
    obs, rew, *_ = vec.step(np.full((16, 3, 5), 0.1, np.float32))
    keep = (obs[1], rew)
    snapshot = [x.copy() for x in keep]
    vec.close()
    assert vec.closed
    with pytest.raises(RuntimeError, match="closed"):
        vec.step(np.zeros((16, 3, 5), np.float32))
    with pytest.raises(RuntimeError, match="closed"):
        vec.reset(seed=1)
    del vec, obs
    gc.collect()
    # The views still own a reference to the engine: same memory, same values, no crash.
    for x, s in zip(keep, snapshot):
        np.testing.assert_array_equal(x, s)
        assert x.tolist() == s.tolist()


def test_vector_env_auto_resets_and_reports_episodes():
    vec = rmarl.VectorEnv("simple_tag", 4, seed=7, max_cycles=5)
    vec.reset(seed=7)
    zeros = np.zeros((4, 4, 5), np.float32)
    for t in range(1, 11):
        *_, limits = vec.step(zeros)
        assert bool(limits.all()) == (t % 5 == 0)
    eps = vec.take_episodes()
    assert len(eps) == 8 and all(e["steps"] == 5 for e in eps)
    assert set(eps[0]["metrics"]) == set(vec.metric_names)


def train_run(tmp_path, name, seed):
    run = tmp_path / name
    subprocess.run([os.path.join(BUILD, "learner", "rmarl-train"), f"--run_dir={run}",
                    "--episodes=40", "--log_every=40",
                    f"--set=env.scenario=simple_push,seed={seed},algorithm.batch_size=32,"
                    "algorithm.learning_starts=64,env.reward_uncertainty.lambda=1"],
                   check=True, capture_output=True, timeout=300)
    return str(run)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    return train_run(d, "a", 11), train_run(d, "b", 12)


def test_evaluate_equals_rmarlctl_eval(runs):
    a, b = runs
    for adversaries, lam in ((None, None), (b, 2.0)):
        got = rmarl.evaluate(a, adversaries, lam=lam, episodes=60, seed=3)
        cmd = [os.path.join(BUILD, "tools", "rmarlctl"), "eval", f"--agents={a}", "--episodes=60",
               "--seed=3", "--json", "--progress=false"]
        if adversaries:
            cmd.append(f"--adversaries={adversaries}")
        if lam is not None:
            cmd.append(f"--lambda={lam}")
        want = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True,
                                          timeout=300).stdout)
        assert got["scenario"] == want["scenario"] == "simple_push"
        assert got["episodes"] == want["episodes"] == 60
        assert got["lambda"] == want["lambda"] == (1.0 if lam is None else lam)
        assert set(got["metrics"]) == set(want["metrics"])
        for name, m in want["metrics"].items():
            # rmarlctl prints 6 significant digits.
            assert float(f"{got['metrics'][name]['mean']:.6g}") == m["mean"], name
            assert float(f"{got['metrics'][name]['ci95']:.6g}") == m["ci95"], name


def test_policy_load_and_act(runs, tmp_path):
    a, _ = runs
    pol = rmarl.Policy.load(a)
    assert pol.scenario == "simple_push" and pol.agents == ["adversary_0", "agent_0"]
    assert pol.lam == 1.0
    vec = rmarl.VectorEnv("simple_push", 32, seed=1)
    obs = vec.reset(seed=1)
    acts = pol.act(obs)
    assert [x.shape for x in acts] == [(32, 5), (32, 5)]
    for x in acts:
        assert x.dtype == np.float32 and np.allclose(x.sum(axis=1), 1.0, atol=1e-5)
    again = pol.act(obs)
    assert all(np.array_equal(x, y) for x, y in zip(acts, again))  # Deterministic.
    sampled = pol.act(obs, deterministic=False)
    assert any(not np.array_equal(x, y) for x, y in zip(acts, sampled))
    one = pol.act({n: o[0] for n, o in zip(pol.agents, obs)})
    # A batch of one takes another GEMM path than a batch of 32: equal up to rounding.
    np.testing.assert_allclose(one["agent_0"], acts[1][0], rtol=1e-5, atol=1e-9)
    vec.step(np.stack(acts, axis=1))
    with pytest.raises(FileNotFoundError, match="not a training run"):
        rmarl.Policy.load(str(tmp_path / "nothing"))
    with pytest.raises(ValueError, match=r"observations\[1\] \(agent_0\): shape"):
        pol.act([obs[0], obs[0]])


def test_readme_example_runs(runs):
    """The README's "From Python" example, run as written (its run dir replaced)."""
    readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md")).read()
    section = readme.split("## From Python", 1)[1]
    code = section.split("```python", 1)[1].split("```", 1)[0]
    assert "runs/train" in code
    exec(compile(code.replace("runs/train", runs[0]), "README.md", "exec"), {})


def test_vector_env_takes_each_agents_own_action_width():
    vec = rmarl.VectorEnv("simple_speaker_listener", 4, seed=2)
    assert vec.action_dims == [3, 5]
    obs = vec.reset(seed=2)
    assert [o.shape for o in obs] == [(4, 3), (4, 11)]
    speaker = np.zeros((4, 3), np.float32)
    speaker[:, 1] = 0.5
    listener = np.full((4, 5), 0.2, np.float32)
    obs, *_ = vec.step([speaker, listener])
    # The speaker's message is the listener's last 3 observation values, as sent.
    np.testing.assert_array_equal(obs[1][:, 8:11], speaker)
    # The same step as one [num_envs, 3 + 5] array per env.
    vec2 = rmarl.VectorEnv("simple_speaker_listener", 4, seed=2)
    vec2.reset(seed=2)
    obs2, *_ = vec2.step(np.concatenate([speaker, listener], axis=1))
    for a, b in zip(obs, obs2):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match=r"actions\[0\] \(agent_0\): shape \(4, 5\), want \(4, 3\)"):
        vec.step([listener, listener])
    env = rmarl.parallel_env("simple_speaker_listener")
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"actions\['agent_0'\]: shape \(5,\), want \(3,\)"):
        env.step({"agent_0": np.zeros(5, np.float32), "agent_1": np.zeros(5, np.float32)})


def test_continuous_actions_env_and_policy(tmp_path):
    """PettingZoo MPE's continuous_actions: the same episode as the soft vectors' path for the
    same box points, values outside Box(0, 1) refused naming agent and index; a CONTINUOUS run's
    Policy returns box actions (deterministic: the squash; sampled: noisy, still in the box)."""
    soft = rmarl.parallel_env("simple_speaker_listener", seed=4)
    box = rmarl.parallel_env("simple_speaker_listener", seed=4, continuous_actions=True)
    o1, _ = soft.reset()
    o2, _ = box.reset()
    rng = np.random.default_rng(0)
    for _ in range(10):
        acts = {a: rng.random(box.action_space(a).shape, dtype=np.float32) for a in box.agents}
        o1, r1, *_ = soft.step(acts)
        o2, r2, *_ = box.step(acts)
        assert r1 == r2 and all(np.array_equal(o1[a], o2[a]) for a in o1)
    bad = {a: np.full(box.action_space(a).shape, 0.5, np.float32) for a in box.agents}
    bad["agent_1"][2] = 1.25
    with pytest.raises(ValueError, match=r"agent 1 index 2 is 1.25, outside the action box"):
        box.step(bad)
    soft.step(bad)  # The soft-vector path takes any finite value.

    run = tmp_path / "cont"
    subprocess.run([os.path.join(BUILD, "learner", "rmarl-train"), f"--run_dir={run}",
                    "--episodes=40", "--log_every=40",
                    "--set=env.scenario=simple_push,env.action_space=CONTINUOUS,seed=3,"
                    "algorithm.batch_size=32,algorithm.learning_starts=64"],
                   check=True, capture_output=True, timeout=300)
    pol = rmarl.Policy.load(str(run))
    assert pol.action_space == "CONTINUOUS"
    vec = rmarl.VectorEnv("simple_push", 16, seed=1, continuous_actions=True)
    obs = vec.reset(seed=1)
    det = pol.act(obs)
    assert all(np.array_equal(x, y) for x, y in zip(det, pol.act(obs)))
    for x in det:
        assert x.shape == (16, 5) and ((x > 0) & (x < 1)).all()
        assert not np.allclose(x.sum(axis=1), 1.0)  # Not a softmax.
    sampled = pol.act(obs, deterministic=False)
    for x, d in zip(sampled, det):
        assert ((x >= 0) & (x <= 1)).all() and not np.array_equal(x, d)
    vec.step(sampled)
