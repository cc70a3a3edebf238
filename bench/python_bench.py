#!/usr/bin/env python3
"""Steps per second of the rmarl engine from Python, against the reference Python MPE.

For each scenario: `parallel_env` (one game, a dict of actions per step, PettingZoo's
Parallel API) and `VectorEnv` of --num_envs games (one [K, agents, 5] array per step; a
"step" counts one game's step, so K per call). Random actions, uniform [0, 1) 5-vectors, are
drawn before the timing (a pool cycled through), as the reference measurement did. Episodes
of 25 steps; resets are inside the timing (parallel_env: reset() after each episode;
VectorEnv: its auto-reset). One process, one thread; `time.perf_counter()` around the loop.

The reference: OpenAI's MPE (openai/multiagent-particle-envs @ 83ba4d1), the unmodified
environment, one env, one thread, train mode, measured on this 2-vCPU AMD EPYC VM with
Debian's python3 3.11.2 and numpy 1.24.2: median steps/s of 7 runs of 40,000 steps.

  PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py [--runs 5] [--json FILE]
"""
import argparse
import json
import statistics
import sys
import time

import numpy as np

import rmarl

REFERENCE = {"simple_spread": 5932, "simple_push": 23120, "simple_adversary": 17431,
             "simple_tag": 4805}


def bench_single(name, steps, pool=4096):
    env = rmarl.parallel_env(name, seed=1)
    agents = env.possible_agents
    rng = np.random.default_rng(0)
    acts = [{a: rng.random(5, dtype=np.float32) for a in agents} for _ in range(pool)]
    env.reset(seed=1)
    t0 = time.perf_counter()
    for t in range(steps):
        env.step(acts[t % pool])
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - t0)


def bench_vector(name, k, steps, pool=256):
    vec = rmarl.VectorEnv(name, k, seed=1)
    n = vec.num_agents
    rng = np.random.default_rng(0)
    acts = [rng.random((k, n, 5), dtype=np.float32) for _ in range(pool)]
    vec.reset(seed=1)
    calls = max(1, steps // k)
    t0 = time.perf_counter()
    for t in range(calls):
        vec.step(acts[t % pool])
    return calls * k / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--single_steps", type=int, default=40000)
    ap.add_argument("--vector_steps", type=int, default=2_000_000)
    ap.add_argument("--num_envs", type=int, default=64)
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    rows = []
    for name, ref in REFERENCE.items():
        single = [bench_single(name, a.single_steps) for _ in range(a.runs)]
        vector = [bench_vector(name, a.num_envs, a.vector_steps) for _ in range(a.runs)]
        s, v = statistics.median(single), statistics.median(vector)
        rows.append({"scenario": name, "reference_steps_per_s": ref,
                     "parallel_env_steps_per_s": round(s), "parallel_env_runs": [round(x) for x in single],
                     "vector_env_steps_per_s": round(v), "vector_env_runs": [round(x) for x in vector],
                     "num_envs": a.num_envs, "parallel_env_x": round(s / ref, 2),
                     "vector_env_x": round(v / ref, 1)})
        print(f"{name:17s} reference {ref:7d}  parallel_env {s:9.0f} ({s / ref:5.2f}x)  "
              f"VectorEnv({a.num_envs}) {v:11.0f} ({v / ref:6.1f}x)", flush=True)
    out = {"runs": a.runs, "rows": rows}
    print(json.dumps(out))
    if a.json:
        open(a.json, "w").write(json.dumps(out, indent=2) + "\n")
    worst = min(r["vector_env_x"] for r in rows)
    print(f"python_bench: VectorEnv at least {worst}x the reference on every scenario "
          f"(target 100x)", file=sys.stderr)


if __name__ == "__main__":
    main()
