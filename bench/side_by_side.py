#!/usr/bin/env python3
"""Side-by-side medians of two builds' benchmark JSON files (env, replay, learner, e2e).

  bench/side_by_side.py DIR BASE NEW
reads DIR/<bench>_<BASE>_<k>.json and DIR/<bench>_<NEW>_<k>.json (k = the alternating run),
and prints, per figure, the median over runs of each build and NEW / BASE (> 1: NEW is
higher). Figures where lower is better (ms, us) are marked so.
"""
import glob
import json
import os
import statistics
import sys


def figures(bench, d):
    out = {}
    if bench == "env":
        for r in d["results"]:
            out[f"{r['scenario']} {r['mode']} steps/s"] = r["steps_per_s_median"]
    elif bench == "replay":
        for r in d["results"]:
            out[f"{r['name']} {r['unit']}"] = r["replay"]
            out[f"{r['name']} ratio to raw gRPC"] = r["ratio"]
        out["table alone batches/s"] = d["table_sample_batches_per_s"]
        out["checkpoint max lock us (lower)"] = d["checkpoint"]["max_lock_hold_us"]
    elif bench == "learner":
        for r in d["results"]:
            key = f"{r['scenario']} t{r['threads']}"
            if "algorithm" in r:
                out[f"{key} {r['algorithm']} update ms (lower)"] = r["update_ms"]
                out[f"{key} {r['algorithm']} full round ms (lower)"] = r["full_round_ms"]
            else:
                out[f"{key} inference K={r['inference_envs']} us (lower)"] = r[
                    "inference_us_per_step"]
    elif bench == "e2e":
        for r in d["results"]:
            name = (f"cluster {r['actors']} actor(s)" if r["mode"] == "cluster"
                    else f"trainer {r['envs']} env(s)")
            for k in ("env_steps_per_s", "updates_per_s", "weight_swap_p50_ms"):
                if k in r:
                    out[f"{name} {k}"] = r[k]
    return out


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    d, base, new = sys.argv[1:]
    for bench in ("env", "replay", "learner", "e2e"):
        runs = {}
        for tag in (base, new):
            for path in sorted(glob.glob(os.path.join(d, f"{bench}_{tag}_*.json"))):
                with open(path) as f:
                    for k, v in figures(bench, json.load(f)).items():
                        runs.setdefault(k, {}).setdefault(tag, []).append(v)
        if not runs:
            continue
        print(f"## {bench}")
        print(f"| figure | {base} (median) | {new} (median) | {new}/{base} | runs |")
        print("|---|---|---|---|---|")
        for k, v in runs.items():
            if base not in v or new not in v:
                continue
            b, n = statistics.median(v[base]), statistics.median(v[new])
            ratio = n / b if b else float("nan")
            print(f"| {k} | {b:,.4g} | {n:,.4g} | {ratio:.3f} | {len(v[base])}/{len(v[new])} |")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
