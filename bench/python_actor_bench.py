"""rmarl.Actor's own cost: env steps per second of the Python actor on K
rmarl.parallel_env("simple_spread", continuous_actions=True) games, against a plain Python loop
that only steps the same K games with random actions (the floor any Python actor pays).

The actor streams to a real rmarl-replay on loopback (its limiter opened wide, no learner:
the policy keeps its initial weights), so its figure includes the policy call, exploration,
reward uncertainty, chunking, the acked writer and the checks of every value a game returns.
Runs alternate plain / actor; each side reports the median of its runs.

usage: PYTHONPATH=build/python /usr/bin/python3 bench/python_actor_bench.py
           [--build build] [--envs 16] [--steps 2000] [--runs 5] [--json_out FILE]
Prints a line per run, then the JSON.
"""
import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import rmarl

def make():
    return rmarl.parallel_env("simple_spread", continuous_actions=True)


# The game as an external one (its env.external block from its spaces), the replay limiter
# opened wide: no learner samples.
SPREAD = rmarl.external_config(make, "spread_py", shared_reward=True) + """
env { reward_uncertainty { lambda: 1 } }
algorithm { agents: MADDPG adversaries: MADDPG }
replay { capacity: 1000000 checkpoint_interval_s: 0
         rate_limiter { samples_per_insert: 1e-9 error_buffer: 1e15 } }
"""


def plain(k, steps, seed):
    envs = [make() for _ in range(k)]
    rng = np.random.default_rng(seed)
    for e, env in enumerate(envs):
        env.reset(seed=seed + e)
    agents = envs[0].possible_agents
    start = time.perf_counter()
    for _ in range(steps):
        acts = rng.random((k, len(agents), 5), dtype=np.float32)
        for e, env in enumerate(envs):
            env.step({a: acts[e, i] for i, a in enumerate(agents)})
            if not env.agents:
                env.reset()
    return k * steps / (time.perf_counter() - start)


def actor(k, steps, replay, seed):
    a = rmarl.Actor(make, config=SPREAD, replay=replay, learner="127.0.0.1:1", num_envs=k,
                    seed=seed, first_weights_wait_s=0.0)
    start = time.perf_counter()
    r = a.run(max_env_steps=k * steps)
    total = time.perf_counter() - start
    assert r["env_steps"] == k * steps and r["flushed"], r
    # The loop's own time (first step to the end of the flush): the start-up (the games'
    # first resets, the replay server's schema, connecting) is paid once per actor.
    return k * steps / r["loop_seconds"], total - r["loop_seconds"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--build", default="build")
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--json_out", default="")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as d:
        cfg = os.path.join(d, "config.textproto")
        with open(cfg, "w") as f:
            f.write(SPREAD + f'checkpoint {{ dir: "{d}" }}\n')
        port_file = os.path.join(d, "port")
        replay = subprocess.Popen([os.path.join(args.build, "replay", "rmarl-replay"),
                                   f"--config={cfg}", "--listen=127.0.0.1:0",
                                   f"--port_file={port_file}", "--log_level=warn"])
        try:
            for _ in range(600):
                if os.path.exists(port_file) and open(port_file).read().strip():
                    break
                time.sleep(0.05)
            address = "127.0.0.1:" + open(port_file).read().strip()
            plains, actors, startups = [], [], []
            for r in range(args.runs):
                plains.append(plain(args.envs, args.steps, 100 + r))
                rate, startup = actor(args.envs, args.steps, address, 100 + r)
                actors.append(rate)
                startups.append(startup)
                print(f"run {r}: plain {plains[-1]:,.0f} steps/s, actor {actors[-1]:,.0f} steps/s "
                      f"(start-up {startup:.2f} s)", file=sys.stderr)
        finally:
            replay.send_signal(signal.SIGTERM)
            replay.wait(timeout=60)
    mp, ma = statistics.median(plains), statistics.median(actors)
    out = {"benchmark": "python_actor_bench", "envs": args.envs, "steps": args.steps,
           "plain_steps_per_s": plains, "actor_steps_per_s": actors,
           "actor_startup_s": startups, "plain_median": mp, "actor_median": ma,
           "actor_overhead": mp / ma - 1.0}
    print(json.dumps(out))
    if args.json_out:
        with open(args.json_out, "w") as f:
            f.write(json.dumps(out) + "\n")


if __name__ == "__main__":
    main()
