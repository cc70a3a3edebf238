#!/usr/bin/env python3
"""MADDPG with CONTINUOUS against DISCRETE actions on simple_spread, lambda 0
(scripts/continuous-actions.sh): final metrics from each seed's evaluation (1,000 episodes,
deterministic actions), mean and Student-t 95% over the 3 seeds, the training curves, and a
verdict per metric (one interval entirely on the better side of the other, else
overlapping).

  scripts/continuous_report.py OUT

Writes OUT/README.md, OUT/report.json, OUT/curve_<space>.dat and, with gnuplot,
OUT/fig_curves.png. Cells not in yet read "pending".
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from grid_report import mean_ci, verdict  # noqa: E402  (Student-t 95%; interval verdicts)

SEEDS = ["201", "202", "203"]
SPACES = ["DISCRETE", "CONTINUOUS"]
# Metric, the better direction (+1 larger, -1 smaller).
METRICS = [("agents_true_return", +1), ("min_dist_sum", -1), ("occupied_landmarks", +1),
           ("collisions", -1), ("success", +1)]


def written_verdict(report):
    """The verdict in words, from the table's numbers: which metrics separate the two spaces
    at 95% over seeds, each space's per-seed returns, and which spread is the larger."""
    d, c = (report["spaces"][s]["final"] for s in SPACES)
    if not all(name in d and name in c for name, _ in METRICS):
        return "**Verdict.** Pending: not every run is evaluated."
    apart = [f"{name} ({v})" for name, v in report["verdicts"].items() if v != "overlapping"]
    ret = "agents_true_return"
    seeds = lambda cell: ", ".join(f"{v:.1f}" for v in cell[ret]["seeds"])
    wider = "CONTINUOUS" if c[ret]["ci95"] > d[ret]["ci95"] else "DISCRETE"
    return ("**Verdict** (generated from the table). "
            + ("No metric separates the two spaces at 95% over seeds" if not apart else
               "CONTINUOUS against DISCRETE, intervals apart: " + "; ".join(apart))
            + f". True return per seed ({', '.join(SEEDS)}): DISCRETE {seeds(d)}, CONTINUOUS "
            f"{seeds(c)}; the larger seed spread is {wider}'s (±{max(c[ret]['ci95'], d[ret]['ci95']):.1f} "
            f"against ±{min(c[ret]['ci95'], d[ret]['ci95']):.1f} on the return, Student-t 95% over "
            "3 seeds).")


def read_csv(path):
    with open(path) as fh:
        head = fh.readline().strip().split(",")
        return [dict(zip(head, map(float, line.split(",")))) for line in fh if line.strip()]


def main(out):
    report = {"spaces": {}}
    for space in SPACES:
        evals, curves = [], {}
        for s in SEEDS:
            run = f"{out}/runs/simple_spread/MADDPG_{space}_seed{s}"
            if not os.path.exists(run + "/DONE"):
                continue
            curves[s] = read_csv(run + "/metrics.csv")
            f = f"{out}/eval/simple_spread/{space}/s{s}.json"
            if os.path.exists(f):
                with open(f) as fh:
                    evals.append({k: v["mean"] for k, v in json.load(fh)["metrics"].items()})
        cell = report["spaces"][space] = {"seeds_done": len(curves), "final": {}}
        if len(evals) == len(SEEDS):
            for name, _ in METRICS:
                vals = [e[name] for e in evals]
                m, h = mean_ci(vals)
                cell["final"][name] = {"mean": m, "ci95": h, "seeds": vals}
        if curves:
            seeds = sorted(curves)
            n = min(len(c) for c in curves.values())
            dat = f"{out}/curve_{space}.dat"
            with open(dat, "w") as fh:
                fh.write("# episodes, agents_true_return per seed (" + " ".join(seeds) +
                         "), training episodes, per 1,000\n")
                for k in range(n):
                    row = [curves[s][k] for s in seeds]
                    fh.write(f"{int(row[0]['episodes'])} " +
                             " ".join(f"{r['agents_true_return']:.5g}" for r in row) + "\n")
            cell["curve"] = os.path.basename(dat)
    lines = ["# MADDPG with continuous actions against discrete ones (issue 31)", "",
             "simple_spread (cooperative navigation), λ = 0, MADDPG for every agent, seeds "
             "201-203, 60,000 episodes each, the default configuration (openai-tf preset). "
             "DISCRETE: Gumbel-softmax actions (the reference's); CONTINUOUS: Box(0, 1) "
             "actions, a sigmoid-squashed deterministic actor, exploration N(0, 0.1) clipped "
             "to the box (TD3's). Final metrics: each seed's evaluation (1,000 episodes, "
             "deterministic actions, `rmarlctl eval`), mean ± Student-t 95% over the seeds. "
             "Trained by `scripts/continuous-actions.sh`, binaries of one commit "
             "(`PROVENANCE`).", "",
             "| metric | better | DISCRETE | CONTINUOUS | CONTINUOUS vs DISCRETE |",
             "|---|---|---|---|---|"]
    d, c = (report["spaces"][s]["final"] for s in SPACES)
    report["verdicts"] = {}
    for name, sign in METRICS:
        if name not in d or name not in c:
            lines.append(f"| {name} | {'larger' if sign > 0 else 'smaller'} | pending | pending "
                         "| pending |")
            continue
        a, b = d[name], c[name]
        v = verdict((b["mean"], b["ci95"]), (a["mean"], a["ci95"]), sign).replace("R-MADDPG ", "")
        report["verdicts"][name] = v
        lines.append(f"| {name} | {'larger' if sign > 0 else 'smaller'} | {a['mean']:.4f} ± "
                     f"{a['ci95']:.4f} | {b['mean']:.4f} ± {b['ci95']:.4f} | {v} |")
    lines += ["", written_verdict(report), "", "*above* / *below*: CONTINUOUS's interval lies entirely on the better / worse "
              "side of DISCRETE's. Per-seed values: `report.json`; training curves: "
              "`curve_*.dat`, `fig_curves.png`.", ""]
    plots = subprocess.run(["sh", "-c", "command -v gnuplot"], capture_output=True).returncode == 0
    parts = []
    for space in SPACES:
        k = report["spaces"][space]["seeds_done"]
        for j in range(k):
            parts.append(f"'{out}/curve_{space}.dat' u 1:{2 + j} w l t '{space} seed {SEEDS[j]}'")
    if plots and parts:
        script = ("set terminal pngcairo size 900,540 noenhanced; "
                  f"set output '{out}/fig_curves.png'; set title 'simple_spread, lambda 0, MADDPG: "
                  "true return during training (per 1,000 episodes)'; set xlabel 'episodes'; "
                  "set ylabel 'return'; set key bottom right; plot " + ", ".join(parts))
        subprocess.run(["gnuplot", "-e", script], check=False, stderr=subprocess.DEVNULL)
    with open(f"{out}/README.md", "w") as fh:
        fh.write("\n".join(lines))
    with open(f"{out}/report.json", "w") as fh:
        json.dump(report, fh, indent=1)
    print(f"continuous_report: {out}/README.md "
          f"({sum(report['spaces'][s]['seeds_done'] for s in SPACES)} of 6 runs in)")


if __name__ == "__main__":
    main(sys.argv[1])
