#!/usr/bin/env python3
"""The diagnosis of issue 40 from its runs' records: what the critic probes
(diagnostics.csv, learner/training_probe.h) and the learning curves (metrics.csv) say about
MADDPG against the oracle, and about R-MADDPG's reward model, on one cell.

  scripts/diagnosis_report.py DIR [--lambda 2] [--reference_lambda 0] [--final 5]

DIR holds runs/<game>/<arm>_lambda<l>_seed<s>/. Writes DIR/README.md, DIR/report.json,
DIR/diag_<team>_<stat>.dat and DIR/curve_<metric>.dat (per arm: the seed mean and the
Student-t 95% interval over seeds at each probe or log row) and, with gnuplot, a figure per
file. A statistic's final value for a run is its mean over the last FINAL probes; the seed is
the unit. Every sentence of the verdict is made from the numbers."""
import argparse
import csv
import glob
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib"))
import policy_header  # noqa: E402
import study_stats  # noqa: E402

STATS = ["td_true_mse", "td_trained_mse", "target_var", "overestimation", "overestimation_t0",
         "q_mean", "target_reward_r2", "reward_model_r2", "policy_entropy"]
BY_CONSTRUCTION = ["td_trained_mse", "target_var", "target_reward_r2"]
LEARNED = ["td_true_mse", "overestimation", "overestimation_t0", "q_mean", "policy_entropy"]
ABOUT = {
    "td_true_mse": "TD error against the true reward's target",
    "td_trained_mse": "TD error against the target it is trained on",
    "target_var": "variance of its critic targets",
    "overestimation": "Q minus the bootstrapped discounted true return (mean over steps)",
    "overestimation_t0": "the same at the episode's first step",
    "q_mean": "mean Q",
    "target_reward_r2": "R² of the reward in its target against the true reward",
    "reward_model_r2": "R² of its reward model against the true reward",
    "policy_entropy": "entropy of its actor's action distribution (nats)",
}


def rows(path):
    with open(path) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def load(dirname):
    """{(arm, lambda): {seed: run dir}}."""
    runs = {}
    for d in sorted(glob.glob(f"{dirname}/runs/*/*")):
        m = re.fullmatch(r"(.+)_lambda([0-9.]+)_seed(\d+)", os.path.basename(d))
        if m and os.path.exists(f"{d}/DONE"):
            runs.setdefault((m.group(1), float(m.group(2))), {})[int(m.group(3))] = d
    return runs


def fmt(stat, digits=3):
    m, h, n = stat
    if math.isnan(m):
        return "—"
    return f"{m:.{digits}f} ± {h:.{digits}f}" if not math.isnan(h) else f"{m:.{digits}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("dir")
    p.add_argument("--lambda", dest="lam", type=float, default=2)
    p.add_argument("--reference_lambda", type=float, default=0)
    p.add_argument("--final", type=int, default=5)
    a = p.parse_args()
    runs = load(a.dir)
    if not runs:
        sys.exit(f"diagnosis_report: {a.dir}: no finished run")
    any_run = next(iter(next(iter(runs.values())).values()))
    header = policy_header.read_header(f"{any_run}/policy.rmpol")
    game = header["scenario"]
    teams = {}
    for k, agent in enumerate(header["agents"]):
        teams.setdefault("adversaries" if agent["adversary"] else "agents", []).append(k)
    arms = sorted({arm for arm, lam in runs if lam == a.lam},
                  key=lambda s: (s not in ("MADDPG", "oracle"), s))
    cells = [(arm, a.lam) for arm in arms]
    if ("MADDPG", a.reference_lambda) in runs:
        cells.append(("MADDPG", a.reference_lambda))
    label = lambda c: f"{c[0]} λ={c[1]:g}"

    # Final values per seed: each team's mean over its agents of the last probes' mean.
    final = {}
    series = {}
    for c in cells:
        for seed, d in sorted(runs[c].items()):
            path = f"{d}/diagnostics.csv"
            if not os.path.exists(path):
                continue
            probe = rows(path)
            for team, ks in teams.items():
                for s in STATS:
                    per_row = [sum(r.get(f"agent{k}_{s}", math.nan) for k in ks) / len(ks)
                               for r in probe]
                    tail = [v for v in per_row[-a.final:] if not math.isnan(v)]
                    final.setdefault((c, team, s), []).append(
                        sum(tail) / len(tail) if tail else float("nan"))
                    series.setdefault((c, team, s), []).append(
                        [(r["episodes"], v) for r, v in zip(probe, per_row)])
    metric_names = []
    curves = {}
    for c in cells:
        for seed, d in sorted(runs[c].items()):
            m = rows(f"{d}/metrics.csv")
            names = [k for k in m[0] if k.endswith(("_steps", "_success", "covered_any_step"))
                     and not k.startswith(("env_", "agent0", "agent1", "agent2", "agent3"))]
            names += ["agents_true_return", "adversaries_true_return"]
            metric_names = metric_names or names
            for name in names:
                curves.setdefault((c, name), []).append([(r["episodes"], r[name]) for r in m])
                final.setdefault((c, "curve", name), []).append(
                    sum(r[name] for r in m[-a.final:]) / len(m[-a.final:]))

    def stat(c, team, s):
        return study_stats.mean_ci([v for v in final.get((c, team, s), [])
                                    if not math.isnan(v)])

    report = {"game": game, "lambda": a.lam, "reference_lambda": a.reference_lambda,
              "final_probes": a.final, "teams": teams,
              "seeds": {label(c): sorted(runs[c]) for c in cells}, "cells": {}}
    for (c, team, s), values in sorted(final.items()):
        m, h, n = stat(c, team, s)
        report["cells"].setdefault(label(c), {}).setdefault(team, {})[s] = {
            "mean": m, "ci95": h, "seeds": n, "per_seed": values}

    # Curve files and figures.
    plots = subprocess.run(["sh", "-c", "command -v gnuplot"], capture_output=True).returncode == 0
    def write_series(name, keyed, title):
        path = f"{a.dir}/{name}.dat"
        with open(path, "w") as fh:
            fh.write(f"# {title}; per arm: seed mean, lo, hi (Student-t 95% over seeds)\n")
            fh.write("# episodes " + " ".join(f"{label(c).replace(' ', '_')}_mean lo hi"
                                               for c in cells) + "\n")
            xs = sorted({x for c in cells for run in keyed.get(c, []) for x, _ in run})
            for x in xs:
                parts = [f"{x:g}"]
                for c in cells:
                    vals = [v for run in keyed.get(c, []) for xx, v in run
                            if xx == x and not math.isnan(v)]
                    mm, hh, _ = study_stats.mean_ci(vals)
                    hh = 0.0 if math.isnan(hh) else hh
                    parts += [f"{mm:.6g}", f"{mm - hh:.6g}", f"{mm + hh:.6g}"]
                fh.write(" ".join(parts) + "\n")
        if plots:
            plot = ", ".join(f"'{path}' using 1:{2 + 3 * k} with lines lw 2 title '{label(c)}'"
                             for k, c in enumerate(cells))
            subprocess.run(["gnuplot", "-e",
                            f"set terminal pngcairo size 900,500 noenhanced; "
                            f"set output '{a.dir}/{name}.png'; set title '{title}'; "
                            f"set xlabel 'episodes'; set key outside; plot {plot}"],
                           check=False, stderr=subprocess.DEVNULL)
    for team in teams:
        for s in STATS:
            write_series(f"diag_{team}_{s}", {c: series.get((c, team, s), []) for c in cells},
                         f"{game} lambda {a.lam:g}, {team}: {ABOUT[s]}")
    for name in metric_names:
        write_series(f"curve_{name}", {c: curves.get((c, name), []) for c in cells},
                     f"{game}: {name} (training, per 1,000 episodes)")

    # The verdict, from the numbers.
    ma, orc = ("MADDPG", a.lam), ("oracle", a.lam)
    lines = [f"# Diagnosis: reward noise on {game} at λ = {a.lam:g}", "",
             "Generated by `scripts/diagnosis_report.py` from the runs' `diagnostics.csv` and "
             "`metrics.csv`; do not edit. Protocol: `../PROTOCOL.md`, stage 0.", "",
             f"Final values: each run's mean over its last {a.final} probes (one probe every "
             "1,000 episodes on 64 fresh games), then the mean ± Student-t 95% half-width over "
             "seeds (the seed is the unit; seeds listed in `report.json`). "
             f"Team values average the team's agents ({', '.join(f'{t}: agents {v}' for t, v in teams.items())}).",
             ""]
    lines += ["## Learning (training curves, last 5,000 episodes)", "",
              "| metric | " + " | ".join(label(c) for c in cells) + " |",
              "|---|" + "---|" * len(cells)]
    for name in metric_names:
        lines.append(f"| {name} | " + " | ".join(fmt(stat(c, 'curve', name)) for c in cells) + " |")
    lines.append("")
    separating = []
    for team in teams:
        lines += [f"## The critics of the {team}", "",
                  "| statistic | " + " | ".join(label(c) for c in cells) + " |",
                  "|---|" + "---|" * len(cells)]
        for s in STATS:
            lines.append(f"| {ABOUT[s]} (`{s}`) | " +
                         " | ".join(fmt(stat(c, team, s)) for c in cells) + " |")
            if ma in runs and orc in runs and s not in ("reward_model_r2",):
                side = study_stats.apart(stat(orc, team, s)[:2], stat(ma, team, s)[:2])
                if side:
                    separating.append((team, s, side))
        lines.append("")
    lines += ["## What separates the oracle from MADDPG", ""]
    for title, group in (("What the noise puts into the targets (different by construction: "
                          "the oracle's targets hold no noise)", BY_CONSTRUCTION),
                         ("What the critics learned from them", LEARNED)):
        found = [(t, s, side) for t, s, side in separating if s in group]
        lines.append(f"{title}:")
        for team, s, side in found:
            lines.append(f"- the {team}' {ABOUT[s]}: the oracle's interval lies "
                         f"{'above' if side > 0 else 'below'} MADDPG's "
                         f"({fmt(stat(orc, team, s))} against {fmt(stat(ma, team, s))}).")
        apart_none = [f"the {t}' `{s}`" for t in teams for s in group
                      if not any(x[:2] == (t, s) for x in found)]
        if apart_none:
            lines.append(f"- intervals that overlap: {', '.join(apart_none)}.")
        lines.append("")
    one_team = [c for c in cells if c[0] in ("oracle_agents", "oracle_adversaries")]
    if one_team and ma in runs and orc in runs:
        lines += ["## Whose noise costs whom (the oracle for one team only)", ""]
        rel = {1: "above", -1: "below", 0: "overlapping"}
        for c in one_team:
            whose = "the agents'" if c[0] == "oracle_agents" else "the adversaries'"
            parts = []
            for name in metric_names:
                st = stat(c, "curve", name)
                vs_ma = study_stats.apart(st[:2], stat(ma, "curve", name)[:2])
                vs_or = study_stats.apart(st[:2], stat(orc, "curve", name)[:2])
                parts.append(f"{name} {fmt(st)}: {rel[vs_ma]} MADDPG's, {rel[vs_or]} the oracle's")
            lines.append(f"- `{c[0]}` (only {whose} rewards true): " + "; ".join(parts) + ".")
        lines.append("")
    rho0 = ("box_rho0", a.lam)
    if rho0 in runs:
        lines += ["## The reward model without pessimism (`box_rho0`)", ""]
        for team in teams:
            model = stat(rho0, team, "reward_model_r2")
            raw = stat(ma, team, "target_reward_r2")
            verdict = study_stats.apart(model[:2], raw[:2])
            word = {1: "fits the true reward better than", -1: "fits the true reward worse than",
                    0: "is not distinguishable from"}[verdict]
            lines.append(f"- the {team}: its reward model's R² against the true reward, "
                         f"{fmt(model)}, {word} the noisy sample's that MADDPG trains on "
                         f"({fmt(raw)}).")
            for s in ("td_true_mse", "overestimation"):
                side = study_stats.apart(stat(rho0, team, s)[:2], stat(ma, team, s)[:2])
                rel = {1: "above", -1: "below", 0: "overlapping"}[side]
                lines.append(f"  Its {ABOUT[s]}: {fmt(stat(rho0, team, s))}, {rel} MADDPG's "
                             f"({fmt(stat(ma, team, s))}); the oracle's: {fmt(stat(orc, team, s))}.")
        lines.append("")
    lines += ["Figures: `diag_<team>_<statistic>.png`, `curve_<metric>.png`; their numbers are "
              "the `.dat` files beside them.", ""]
    study_stats.write_report(a.dir, lines, report)
    print(f"diagnosis_report: wrote {a.dir}/README.md ({sum(len(v) for v in runs.values())} runs)")


if __name__ == "__main__":
    main()
