"""The Python module against the reference and its own contract (run by ctest: python.pytest).

Environment: RMARL_GOLDEN (the golden episodes' folder), RMARL_BUILD (the build tree, for
rmarl-train and rmarlctl). PYTHONPATH holds BUILD/python.
"""
import collections
import gc
import glob
import hashlib
import io
import json
import math
import os
import pickle
import re
import shutil
import struct
import subprocess
import threading
import zipfile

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


# --- An evaluation in plain numpy, the oracle of rmarl.evaluate (and so of rmarlctl eval). ---

# Storage classes of the TorchScript archive (torch::serialize) and their raw element types.
_STORAGE_DTYPES = {"FloatStorage": "<f4", "DoubleStorage": "<f8", "LongStorage": "<i8",
                   "IntStorage": "<i4", "BoolStorage": "?", "ByteStorage": "u1"}


class _Module:
    """A pickled TorchScript module: only its attributes (submodules, tensors) are read."""


def read_checkpoint(path):
    """RUN_DIR/algorithm.ckpt read with zipfile and pickle alone: the archive's data.pkl holds
    the module tree, each tensor a strided view of a raw little-endian storage file in data/.
    Returns the root _Module (attribute "agent0.actor" is agent 0's actor, and so on)."""
    with zipfile.ZipFile(path) as z:
        prefix = z.namelist()[0].split("/")[0]

        def rebuild(storage, offset, size, stride, requires_grad, hooks, metadata=None):
            view = np.lib.stride_tricks.as_strided(
                storage[offset:], shape=tuple(size),
                strides=tuple(st * storage.itemsize for st in stride))
            return np.array(view)

        class Unpickler(pickle.Unpickler):
            def find_class(self, module, name):
                if module.startswith("__torch__"):
                    return _Module
                if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
                    return rebuild
                if (module, name) == ("collections", "OrderedDict"):
                    return collections.OrderedDict
                if module == "torch" and name in _STORAGE_DTYPES:
                    return name
                raise pickle.UnpicklingError(f"{path}: unexpected {module}.{name}")

            def persistent_load(self, pid):
                kind, storage_type, key, _location, numel = pid
                assert kind == "storage", pid
                data = np.frombuffer(z.read(f"{prefix}/data/{key}"), _STORAGE_DTYPES[storage_type])
                assert data.size == numel, pid
                return data

        return Unpickler(io.BytesIO(z.read(f"{prefix}/data.pkl"))).load()


def _proto_fields(buf):
    """The fields of a protobuf message's wire encoding: (number, wire type, value) with a
    varint's value as an int and a length-delimited field's as bytes (all PolicyExport uses)."""
    def varint(at):
        v = shift = 0
        while True:
            b = buf[at]
            v |= (b & 0x7F) << shift
            at += 1
            shift += 7
            if b < 0x80:
                return v, at
    at, out = 0, []
    while at < len(buf):
        key, at = varint(at)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, at = varint(at)
        elif wire == 2:
            n, at = varint(at)
            value, at = bytes(buf[at:at + n]), at + n
        else:
            raise ValueError(f"unexpected wire type {wire}")
        out.append((number, wire, value))
    return out


def read_policy_export(path):
    """RUN_DIR/policy.rmpol read by docs/policy-export.md alone (struct, hashlib and the wire
    format): checks the magic, version, length and SHA-256, and returns (header, tensors) with
    header = {"scenario", "hidden_units", "agents": [(name, adversary, obs_dim, action_dim)]}
    and tensors = {name: float32 array}."""
    data = open(path, "rb").read()
    assert data[:8] == b"RMARLPOL", data[:8]
    version, length = struct.unpack("<IQ", data[8:20])
    assert version == 1 and length == len(data) - 52
    payload = data[52:]
    assert hashlib.sha256(payload).digest() == data[20:52]
    header = {"agents": []}
    tensors = {}
    for number, _, value in _proto_fields(payload):
        if number == 1:
            assert value == 1  # format_version
        elif number == 2:
            header["scenario"] = value.decode()
        elif number == 4:
            header["hidden_units"] = value
        elif number == 5:
            f = {n: v for n, _, v in _proto_fields(value)}
            header["agents"].append((f.get(1, b"").decode(), bool(f.get(2, 0)), f.get(3, 0),
                                     f.get(4, 0)))
        elif number == 6:
            name, shape, raw = "", [], b""
            for n, wire, v in _proto_fields(value):
                if n == 1:
                    name = v.decode()
                elif n == 2 and wire == 2:  # packed repeated int64
                    shape += _packed_varints(v)
                elif n == 2:
                    shape.append(v)
                elif n == 3:
                    raw = v
            tensors[name] = np.frombuffer(raw, "<f4").reshape(shape)
    return header, tensors


def _packed_varints(buf):
    out, v, shift = [], 0, 0
    for b in buf:
        v |= (b & 0x7F) << shift
        shift += 7
        if b < 0x80:
            out.append(v)
            v = shift = 0
    return out


def numpy_actor(module):
    """models/networks.h's actor: obs -> ReLU(fc1) -> ReLU(fc2) -> out, the logits; float32."""
    layers = [(getattr(module, n).weight, getattr(module, n).bias) for n in ("fc1", "fc2", "out")]

    def logits(x):
        for k, (w, b) in enumerate(layers):
            x = x @ w.T + b
            if k < 2:
                x = np.maximum(x, np.float32(0))
        return x
    return logits


def numpy_softmax(z):
    e = np.exp(z - z.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def numpy_evaluate(agents_run, adversaries_run, lam, episodes, seed):
    """Cross-play by its definition (tools/eval.h, README "rmarlctl eval"), for simple_push runs:
    episode k is game k of rmarl.parallel_env seeded derive_seed(seed, k) (VectorEnv's seeding,
    which the evaluation steps), each agent acting with the softmax of its team's actor's logits,
    computed here from the checkpoint's raw weights. The metrics come from the observations
    (steps on which an agent touches the goal landmark: their centres closer than 0.05 + 0.05)
    and the true rewards (each team's summed return). Returns {name: (mean, ci95)} and, per
    count metric, how many of its tests fell within 1e-5 of the threshold, where float32
    rounding of the policy (numpy against LibTorch) could flip the outcome."""
    config = open(os.path.join(agents_run, "config.textproto")).read()
    assert 'scenario: "simple_push"' in config and "CONTINUOUS" not in config
    max_cycles = int(re.search(r"episode_limit: (\d+)", config).group(1))
    kappa = float(re.search(r"kappa: ([0-9.e+-]+)", config).group(1))
    if lam is None:
        lam = float(re.search(r"lambda: ([0-9.e+-]+)", config).group(1))
    teams = {False: read_checkpoint(os.path.join(agents_run, "algorithm.ckpt")),
             True: read_checkpoint(os.path.join(adversaries_run or agents_run, "algorithm.ckpt"))}
    # simple_push: agent 0 the adversary, agent 1 the good agent (who sees the goal).
    adversary = [True, False]
    actors = [numpy_actor(getattr(teams[adversary[i]], f"agent{i}.actor")) for i in range(2)]
    envs = [rmarl.parallel_env("simple_push", lam=lam, kappa=kappa, max_cycles=max_cycles,
                               obs_dtype=np.float64) for _ in range(episodes)]
    obs = [env.reset(seed=rmarl.derive_seed(seed, k))[0] for k, env in enumerate(envs)]
    names = envs[0].possible_agents
    returns = np.zeros((episodes, 2))
    on_target = np.zeros((episodes, 2))
    near = [0, 0]
    for _ in range(max_cycles):
        # One batch per agent over the games, as float32 (the engine's observations in double,
        # rounded once: what a float32 observation is).
        acts = [numpy_softmax(actors[i](np.stack([o[names[i]] for o in obs]).astype(np.float32)))
                for i in range(2)]
        for k, env in enumerate(envs):
            obs[k], _, _, _, infos = env.step({a: acts[i][k] for i, a in enumerate(names)})
            good = obs[k][names[1]]  # vel 2, goal - self 2, ..., adversary - self (last 2).
            goal_rel = good[2:4]
            for i, rel in ((1, goal_rel), (0, good[-2:] - goal_rel)):
                d = np.sqrt(rel[0] ** 2 + rel[1] ** 2) - 0.1
                on_target[k, 0 if i == 1 else 1] += d < 0
                near[0 if i == 1 else 1] += abs(d) < 1e-5
            for i, a in enumerate(names):
                returns[k, i] += infos[a]["true_reward"]
    assert all(not env.agents for env in envs)  # Every game played its one whole episode.

    def stat(values):
        mean = sum(values) / len(values)
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
        return mean, 1.96 * sd / math.sqrt(len(values))
    out = {"agent_on_target_steps": stat(list(on_target[:, 0])),
           "adversary_on_target_steps": stat(list(on_target[:, 1])),
           "agents_true_return": stat(list(returns[:, 1])),
           "adversaries_true_return": stat(list(returns[:, 0]))}
    return out, {"agent_on_target_steps": near[0], "adversary_on_target_steps": near[1]}


def test_evaluate_matches_a_numpy_evaluation_and_rmarlctl_eval(runs):
    a, b = runs
    for adversaries, lam in ((None, None), (b, 2.0)):
        got = rmarl.evaluate(a, adversaries, lam=lam, episodes=60, seed=3)
        oracle, near = numpy_evaluate(a, adversaries, lam, episodes=60, seed=3)
        assert set(got["metrics"]) == set(oracle)
        for name, (mean, ci95) in oracle.items():
            m = got["metrics"][name]
            if name in near:
                # Counts of steps: equal, unless a distance lay within 1e-5 of the threshold,
                # where the policies' float32 rounding could tip it (LibTorch's kernels against
                # numpy's: actions ~1e-9 apart, carried through 25 steps of smooth damped
                # dynamics); then each such step moves the mean by at most 1 / episodes.
                assert abs(m["mean"] - mean) <= near[name] / 60 + 1e-12, (name, m, mean)
                if near[name] == 0:
                    assert m["ci95"] == pytest.approx(ci95, rel=1e-9, abs=1e-12), name
            else:
                # Sums of 25 distances per episode: the same rounding moves them by ~1e-8
                # (measured when this test was written), while a wrong seed, team or action
                # moves a mean by tenths or more.
                assert m["mean"] == pytest.approx(mean, rel=1e-6, abs=1e-5), (name, m, mean)
                assert m["ci95"] == pytest.approx(ci95, rel=1e-6, abs=1e-5), (name, m, ci95)
        # rmarlctl eval is the same evaluation from the command line: its JSON against the
        # module's result.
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


def test_policy_export_holds_the_checkpoints_actors_and_alone_is_enough(runs, tmp_path):
    """policy.rmpol, read by its documented layout alone, holds each agent's actor exactly as
    algorithm.ckpt does; a copy of the run without its checkpoint loads and acts the same; a
    damaged export is refused with the file named."""
    a, _ = runs
    header, tensors = read_policy_export(os.path.join(a, "policy.rmpol"))
    assert header["scenario"] == "simple_push"
    # MPE's names ("agent 0" is simple_push's adversary), in the game's order.
    assert [(n, adv) for n, adv, _, _ in header["agents"]] == [("agent 0", True),
                                                               ("agent 1", False)]
    ckpt = read_checkpoint(os.path.join(a, "algorithm.ckpt"))
    assert len(tensors) == 12
    for i, (_, _, obs_dim, action_dim) in enumerate(header["agents"]):
        actor = getattr(ckpt, f"agent{i}.actor")
        for layer in ("fc1", "fc2", "out"):
            for p in ("weight", "bias"):
                got = tensors[f"agent{i}.policy.{layer}.{p}"]
                want = getattr(getattr(actor, layer), p)
                assert got.shape == want.shape and np.array_equal(got, want), (i, layer, p)
        assert tensors[f"agent{i}.policy.fc1.weight"].shape == (header["hidden_units"], obs_dim)
        assert tensors[f"agent{i}.policy.out.bias"].shape == (action_dim,)
    record = tmp_path / "record"
    record.mkdir()
    for f in ("config.textproto", "policy.rmpol"):
        shutil.copy(os.path.join(a, f), record / f)
    vec = rmarl.VectorEnv("simple_push", 16, seed=5)
    obs = vec.reset(seed=5)
    full, alone = rmarl.Policy.load(a).act(obs), rmarl.Policy.load(str(record)).act(obs)
    assert all(np.array_equal(x, y) for x, y in zip(full, alone))
    raw = bytearray((record / "policy.rmpol").read_bytes())
    raw[len(raw) // 2] ^= 1
    (record / "policy.rmpol").write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="policy.rmpol: the payload's SHA-256"):
        rmarl.Policy.load(str(record))
    (record / "policy.rmpol").unlink()
    with pytest.raises(FileNotFoundError, match="a run without a policy"):
        rmarl.Policy.load(str(record))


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


def _episode_key(e):
    return json.dumps(e, sort_keys=True)


def _run_threads(target, n):
    """Runs target(t) on n threads released together by a barrier; re-raises the first error.
    Bounded: a thread still running after 120 s fails the test."""
    barrier = threading.Barrier(n)
    errors = []

    def body(t):
        try:
            barrier.wait(timeout=30)
            target(t)
        except BaseException as e:  # noqa: B902 (reported on the main thread)
            errors.append(e)
    threads = [threading.Thread(target=body, args=(t,)) for t in range(n)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
        assert not th.is_alive(), "a thread did not finish within 120 s"
    if errors:
        raise errors[0]


def test_vector_env_shared_by_threads_steps_as_one_thread_would():
    """The binding releases the GIL while the engine steps, so Python threads that step, reset
    or take episodes of one VectorEnv at once must be serialized by it. Every step takes the
    same actions, so steps commute: 4 threads x 50 steps must end where 200 steps of one
    thread end, with the same episodes. Then resets (one seed) among the steps: the state must
    be one that a single thread's history reaches (k steps after the reset), and every episode
    one of that history's."""
    k_envs, max_cycles, threads, per_thread = 256, 5, 4, 50
    action = np.random.default_rng(3).random((k_envs, 4, 5)).astype(np.float32)

    def snapshot(vec):  # The games' state as the views show it (rewards: in the episodes).
        return [o.copy() for o in vec.observations() + vec.next_observations()]

    seq = rmarl.VectorEnv("simple_tag", k_envs, seed=5, max_cycles=max_cycles)
    seq.reset(seed=5)
    history, seq_episodes = [snapshot(seq)], []
    for _ in range(threads * per_thread):
        seq.step(action)
        history.append(snapshot(seq))
        seq_episodes += [_episode_key(e) for e in seq.take_episodes()]
    seq_episodes.sort()
    assert len(seq_episodes) == threads * per_thread // max_cycles * k_envs

    shared = rmarl.VectorEnv("simple_tag", k_envs, seed=5, max_cycles=max_cycles)
    shared.reset(seed=5)
    taken = [[] for _ in range(threads)]

    def steps_only(t):
        for s in range(per_thread):
            shared.step(action)
            if s % 4 == t:
                taken[t].extend(shared.take_episodes())
    _run_threads(steps_only, threads)
    episodes = sum(taken, []) + shared.take_episodes()
    for got, want in zip(snapshot(shared), history[-1]):
        np.testing.assert_array_equal(got, want)
    assert sorted(_episode_key(e) for e in episodes) == seq_episodes

    def with_resets(t):
        for s in range(per_thread):
            if s % 17 == 16 - t:
                shared.reset(seed=5)
            shared.step(action)
            if s % 4 == t:
                taken[t].extend(shared.take_episodes())
    taken = [[] for _ in range(threads)]
    shared.reset(seed=5)
    _run_threads(with_resets, threads)
    final = snapshot(shared)
    assert any(all(np.array_equal(g, w) for g, w in zip(final, h)) for h in history), \
        "the state is none of a single thread's history"
    known = set(seq_episodes)
    episodes = sum(taken, []) + shared.take_episodes()
    assert episodes and all(_episode_key(e) in known for e in episodes)
