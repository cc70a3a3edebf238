#!/usr/bin/env python3
"""Report of bench/learn_equivalence.sh: final returns with 95% CIs over the seeds, parallel
rounds off against on, per algorithm and lambda; the time each run took to reach a team return
of -469; and learning curves (gnuplot, when installed).

usage: bench/learn_equivalence.py --out DIR [--seeds "1 2 3"] [--quality -469]
Writes DIR/summary.json, DIR/summary.md and DIR/learning_curves.png.
"""
import argparse
import csv
import json
import math
import os
import shutil
import statistics
import subprocess
import sys

# Two-sided 95% Student t quantiles by degrees of freedom.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228}


def read_run(path):
    """Rows of a run's metrics.csv as dicts of floats (None if the run is missing)."""
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]


def ci(values):
    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, float("nan")
    sd = statistics.stdev(values)
    return mean, T975.get(len(values) - 1, 1.96) * sd / math.sqrt(len(values))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", default="1 2 3")
    p.add_argument("--quality", type=float, default=-469.0)
    a = p.parse_args()
    seeds = a.seeds.split()
    cells, missing = [], []
    for algo in ("maddpg", "rmaddpg"):
        for lam in ("0", "2"):
            cell = {"algorithm": algo, "lambda": float(lam)}
            for mode in ("off", "on"):
                finals, times, reached = [], [], []
                for s in seeds:
                    name = f"{algo}_lambda{lam}_seed{s}_{mode}"
                    rows = read_run(os.path.join(a.out, name, "metrics.csv"))
                    if not rows or not os.path.exists(os.path.join(a.out, name, "DONE")):
                        missing.append(name)
                        continue
                    finals.append(rows[-1]["agents_true_return"])
                    times.append(rows[-1]["wall_s"])
                    hit = next((r for r in rows if r["agents_true_return"] >= a.quality), None)
                    reached.append(None if hit is None else {"episodes": int(hit["episodes"]),
                                                             "wall_s": hit["wall_s"]})
                if finals:
                    mean, half = ci(finals)
                    cell[mode] = {"final_returns": finals, "mean": mean, "ci95": half,
                                  "wall_s": times, "reached_quality": reached}
            if "off" in cell and "on" in cell and len(cell["off"]["final_returns"]) > 1 \
                    and len(cell["on"]["final_returns"]) > 1:
                off, on = cell["off"], cell["on"]
                cell["on_mean_inside_off_ci"] = abs(on["mean"] - off["mean"]) <= off["ci95"]
                cell["off_mean_inside_on_ci"] = abs(off["mean"] - on["mean"]) <= on["ci95"]
                cell["equivalent"] = cell["on_mean_inside_off_ci"] and cell["off_mean_inside_on_ci"]
            cells.append(cell)
    summary = {"seeds": seeds, "quality": a.quality, "cells": cells, "missing_runs": missing}
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    lines = ["| algorithm | λ | off: mean ± 95% CI | on: mean ± 95% CI | within each other's CI |",
             "|---|---|---|---|---|"]
    for c in cells:
        fmt = lambda m: (f"{c[m]['mean']:.1f} ± {c[m]['ci95']:.1f} (n={len(c[m]['final_returns'])})"
                         if m in c else "—")
        eq = {True: "yes", False: "**no**"}.get(c.get("equivalent"), "—")
        lines.append(f"| {c['algorithm']} | {c['lambda']:g} | {fmt('off')} | {fmt('on')} | {eq} |")
    if missing:
        lines.append(f"\nMissing or unfinished runs ({len(missing)}): " + ", ".join(missing))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "summary.md"), "w") as f:
        f.write(text)
    sys.stdout.write(text)
    if shutil.which("gnuplot"):
        plot(a.out, seeds)
    return 0


def plot(out, seeds):
    panels = []
    for algo in ("maddpg", "rmaddpg"):
        for lam in ("0", "2"):
            series = []
            for mode, color in (("off", "blue"), ("on", "red")):
                for s in seeds:
                    run = os.path.join(out, f"{algo}_lambda{lam}_seed{s}_{mode}")
                    path = os.path.join(run, "metrics.csv")
                    if os.path.exists(os.path.join(run, "DONE")):  # Finished runs only.
                        series.append(f"'{path}' using 1:7 with lines lc rgb '{color}' "
                                      f"title '{mode} seed {s}'")
            if series:
                panels.append(f"set title '{algo}, lambda {lam}: true team return (off blue, on red)'\n"
                              "plot " + ", ".join(series))
    script = ("set terminal pngcairo size 1400,1000 noenhanced font ',10'\n"
              f"set output '{os.path.join(out, 'learning_curves.png')}'\n"
              "set datafile separator ','\nset key bottom right\nset grid\n"
              "set xlabel 'episodes'\nset ylabel 'team return (1000-episode window)'\n"
              "set multiplot layout 2,2\n" + "\n".join(panels) + "\nunset multiplot\n")
    subprocess.run(["gnuplot"], input=script, text=True, check=False)


if __name__ == "__main__":
    sys.exit(main())
