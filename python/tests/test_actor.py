"""rmarl.Actor: games written in Python, trained through the real replay and learner processes.

Environment as test_rmarl.py: RMARL_BUILD (the build tree), PYTHONPATH holds BUILD/python.
"""
import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest

import rmarl

BUILD = os.environ.get("RMARL_BUILD", "build")
EPISODE = 10


class Discrete:
    def __init__(self, n):
        self.n = n
        self.shape = ()


class TwoKinds:
    """Two agents, cooperative (both get the team reward), episodes of EPISODE steps:
    "mover" (obs 3, Box(0, 1, (2,))) earns -|a - (0.8, 0.2)|^2; "picker" (obs 2: a one-hot
    target of 2 drawn each step, Discrete(3)) earns 1 when it picks the target. A uniform team
    makes 1/3 - 2 (1/12 + 0.09) = -0.0133 per step; the best one 1."""

    def __init__(self, bad=None):
        self.possible_agents = ["mover", "picker"]
        self.agents = []
        self._bad = bad
        self._rng = np.random.default_rng(0)
        self._t = 0

    def observation_space(self, agent):
        return rmarl.Box(-1.0, 1.0, (3,) if agent == "mover" else (2,))

    def action_space(self, agent):
        return rmarl.Box(0.0, 1.0, (2,)) if agent == "mover" else Discrete(3)

    def _obs(self):
        self._target = int(self._rng.integers(2))
        picker = np.zeros(2, np.float32)
        picker[self._target] = 1.0
        return {"mover": np.array([0.5, 0.5, 1.0], np.float32), "picker": picker}

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self._t = 0
        return self._obs(), {a: {} for a in self.agents}

    def step(self, actions):
        a = np.asarray(actions["mover"], np.float64)
        assert a.shape == (2,) and ((a >= 0) & (a <= 1)).all()
        pick = actions["picker"]
        assert isinstance(pick, int) and 0 <= pick < 3
        r = -float(((a - np.array([0.8, 0.2])) ** 2).sum()) + (1.0 if pick == self._target else 0.0)
        self._t += 1
        obs = self._obs()
        rewards = {"mover": r, "picker": r}
        if self._bad == "nan" and self._t == 3:
            rewards["picker"] = float("nan")
        if self._bad == "shape" and self._t == 3:
            obs["mover"] = np.zeros(4, np.float32)
        if self._bad == "missing" and self._t == 3:
            del obs["picker"]
        done = self._t >= EPISODE
        trunc = {x: done for x in self.possible_agents}
        if done:
            self.agents = []
        return obs, rewards, {x: False for x in self.possible_agents}, trunc, {}


def config_text(run_dir):
    block = rmarl.external_config(TwoKinds, "two_kinds", shared_reward=True)
    return block + f"""
env {{ episode_limit: {EPISODE} reward_uncertainty {{ lambda: 0 }} }}
algorithm {{ agents: MADDPG adversaries: MADDPG batch_size: 256 learning_starts: 1024
            update_every_env_steps: 20 }}
replay {{ capacity: 100000 checkpoint_interval_s: 0 }}
actors {{ chunk_transitions: 160 }}
learner {{ publish_every_updates: 10 checkpoint_every_updates: 100 }}
checkpoint {{ dir: "{run_dir}" }}
"""


def start(cmd, port_file, deadline_s=60):
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for _ in range(int(deadline_s * 20)):
        if os.path.exists(port_file) and open(port_file).read().strip():
            return proc, int(open(port_file).read())
        if proc.poll() is not None:
            raise RuntimeError(f"{cmd[0]} exited: {proc.stderr.read()}")
        time.sleep(0.05)
    proc.kill()
    raise RuntimeError(f"{cmd[0]} did not bind a port in {deadline_s} s")


@pytest.fixture()
def cluster(tmp_path):
    cfg = tmp_path / "config.textproto"
    cfg.write_text(config_text(tmp_path))
    procs = []
    replay, rport = start([os.path.join(BUILD, "replay", "rmarl-replay"), f"--config={cfg}",
                           "--listen=127.0.0.1:0", f"--port_file={tmp_path / 'rport'}",
                           "--log_level=warn"], str(tmp_path / "rport"))
    procs.append(replay)
    learner, lport = start([os.path.join(BUILD, "learner", "rmarl-learner"), f"--config={cfg}",
                            "--listen=127.0.0.1:0", f"--port_file={tmp_path / 'lport'}",
                            f"--replay=127.0.0.1:{rport}", "--log_level=warn"],
                           str(tmp_path / "lport"))
    procs.append(learner)
    yield {"config": cfg.read_text(), "replay": f"127.0.0.1:{rport}",
           "learner": f"127.0.0.1:{lport}", "run_dir": str(tmp_path / "learner"),
           "learner_proc": learner, "replay_proc": replay}
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()


def rmarlctl_status(cluster):
    out = subprocess.run([os.path.join(BUILD, "tools", "rmarlctl"), "status",
                          f"--replay={cluster['replay']}", f"--learner={cluster['learner']}",
                          "--json"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def team_return(policy, episodes, rng, random_team):
    env = TwoKinds()
    total = 0.0
    for e in range(episodes):
        obs, _ = env.reset(seed=1000 + e)
        while env.agents:
            if random_team:
                acts = {"mover": rng.random(2), "picker": int(rng.integers(3))}
            else:
                out = policy.act(obs)
                acts = {"mover": out["mover"], "picker": int(np.argmax(out["picker"]))}
            obs, rewards, _, _, _ = env.step(acts)
            total += rewards["mover"]
    return total / episodes


def test_python_game_trains_through_replay_and_learner(cluster):
    actor = rmarl.Actor(TwoKinds, config=cluster["config"], replay=cluster["replay"],
                        learner=cluster["learner"], actor_id=1, num_envs=16, seed=5)
    assert [a["discrete"] for a in actor.agents] == [False, True]
    result = actor.run(max_env_steps=16 * 2000)  # 32,000 steps: ~1,550 update rounds.
    assert result["env_steps"] == 32000 and result["flushed"]
    assert result["episodes"] == 3200
    assert result["transitions_acked"] == 32000
    assert result["weight_swaps"] >= 1
    # The episodes reached the learner's training status, from actor 1.
    def actor_one():
        return {int(a["actor_id"]): a for a in rmarlctl_status(cluster)["status"]["actors"]}[1]
    # Every episode, sent before run() returned (in reports of at most 1,000).
    assert int(actor_one()["episodes"]) == 3200 and int(actor_one()["env_steps"]) == 32000
    learner = cluster["learner_proc"]
    learner.send_signal(signal.SIGTERM)  # Checkpoints on the way out.
    learner.wait(timeout=120)
    policy = rmarl.Policy.load(cluster["run_dir"])
    assert policy.action_space == "MIXED"
    trained = team_return(policy, 100, None, False)
    random_team = team_return(None, 100, np.random.default_rng(3), True)
    # From the design: random ~ -0.13 per episode, the best team 10; the trained team must
    # close at least half of that gap.
    assert random_team < 0.5
    assert trained >= random_team + 0.5 * (EPISODE - random_team), (trained, random_team)


@pytest.mark.parametrize("bad,field", [("nan", r"agent 'picker': reward is nan"),
                                       ("shape", r"agent 'mover': observation of 4 values, want 3"),
                                       ("missing", r"agent 'picker': step returned no observation")])
def test_bad_game_data_names_agent_and_field_and_keeps_the_table(cluster, bad, field):
    actor = rmarl.Actor(lambda: TwoKinds(bad), config=cluster["config"],
                        replay=cluster["replay"], learner=cluster["learner"], num_envs=4, seed=5,
                        first_weights_wait_s=0.1)
    with pytest.raises(ValueError, match=field):
        actor.run(max_env_steps=1000)
    # The two good steps of every game were stored whole (8 transitions); nothing else.
    status = rmarlctl_status(cluster)
    assert int(status["replay"]["size"]) == 8, status["replay"]


def test_spaces_that_cannot_be_mapped_name_the_agent():
    class Odd(TwoKinds):
        def action_space(self, agent):
            return {"kind": "MultiBinary"} if agent == "picker" else super().action_space(agent)
    with pytest.raises(ValueError, match=r"agent 'picker': action space .* cannot be mapped"):
        rmarl.Actor(Odd, config="")


# simple_spread as an external game: its env.external block from parallel_env's own spaces.
SPREAD_PY = rmarl.external_config(
    lambda: rmarl.parallel_env("simple_spread", continuous_actions=True), "spread_py",
    shared_reward=True)
COMMON = """env { reward_uncertainty { lambda: 1 } }
algorithm { agents: MADDPG adversaries: MADDPG exploration { noise_scale: 0 } learning_starts: 1024 }
replay { capacity: 10000 checkpoint_interval_s: 0 rate_limiter { min_size_to_sample: 1024 } }
actors { chunk_transitions: 100 }
seed: 17
"""


def replay_rows(tmp_path, name, config):
    """A replay server on `config`, stopped with SIGTERM (which checkpoints) once `fill` has
    run: the rows it stored, oldest first."""
    d = tmp_path / name
    d.mkdir()
    (d / "config.textproto").write_text(config + f'checkpoint {{ dir: "{d}" }}\n')
    proc, port = start([os.path.join(BUILD, "replay", "rmarl-replay"),
                        f"--config={d / 'config.textproto'}", "--listen=127.0.0.1:0",
                        f"--port_file={d / 'port'}", f"--checkpoint_dir={d / 'replay'}",
                        "--log_level=warn"], str(d / "port"))
    return d, proc, f"127.0.0.1:{port}"


def stop_and_read(proc, d):
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    return rmarl.read_replay_checkpoint(str(d / "replay" / "replay.ckpt"))


def test_python_actor_on_parallel_env_matches_the_cpp_actor_bit_for_bit(tmp_path):
    """simple_spread two ways, CONTINUOUS, exploration off, one seed and one set of weights
    (the actors' own initial ones: no learner): rmarl.Actor driving
    rmarl.parallel_env("simple_spread", continuous_actions=True) as an external game, and the
    C++ actor on the built-in scenario. Every stored observation, action, reward (with the
    lambda 1 model error), next observation and flag is the same bit for bit."""
    steps = 8 * 60  # 8 games, 60 steps: episodes end and auto-reset at 25 and 50.
    cd, cproc, caddr = replay_rows(tmp_path, "cpp",
                                   'env { scenario: "simple_spread" action_space: CONTINUOUS }\n'
                                   + COMMON)
    subprocess.run([os.path.join(BUILD, "actor", "rmarl-actor"),
                    f"--config={cd / 'config.textproto'}", f"--replay={caddr}",
                    "--learner=127.0.0.1:1", "--actor_id=3", "--envs=8",
                    f"--max_env_steps={steps}", "--log_level=warn"],
                   check=True, capture_output=True, timeout=300)
    cpp = stop_and_read(cproc, cd)
    pd, pproc, paddr = replay_rows(tmp_path, "py", SPREAD_PY + COMMON)
    actor = rmarl.Actor(lambda: rmarl.parallel_env("simple_spread", continuous_actions=True),
                        config_path=str(pd / "config.textproto"), replay=paddr,
                        learner="127.0.0.1:1", actor_id=3, num_envs=8, first_weights_wait_s=0.1)
    assert actor.run(max_env_steps=steps)["env_steps"] == steps
    py = stop_and_read(pproc, pd)
    assert cpp["scenario"] == "simple_spread" and py["scenario"] == "spread_py"
    assert "action_dim: 5 action_space: CONTINUOUS" in SPREAD_PY
    assert cpp["rows"] == py["rows"] == steps
    columns = [k for k in cpp if k not in ("scenario", "rows")]
    assert len(columns) == 4 * 3 + 2
    for k in columns:
        assert cpp[k].dtype == py[k].dtype == np.float32
        assert np.array_equal(cpp[k], py[k]), k
    assert cpp["time_limit"].sum() == 2 * 8
    # The model error is in the stored rewards: they are not the true team reward every step.
    assert np.unique(cpp["agent0.reward"] - cpp["agent1.reward"]).size > 1
