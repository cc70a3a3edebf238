#!/usr/bin/env python3
"""The robustness verdicts of a reproduce-paper grid, next to the paper's numbers.

  scripts/grid_report.py OUT [--lambdas "0 2"] [--seeds "201 202 203"]
      [--algorithms "MADDPG M3DDPG RMADDPG"] > OUT/verdicts.md

Reads OUT/eval (the cross-play JSONs of scripts/paper-tables.sh) and writes, per scenario:
- our cross-play cells in the layout of the paper's Tables 1-3 with the paper's value beside
  each (the paper's numbers are facts quoted from Zhang et al., Tables 1-3; it trained 5
  seeds, 25 model comparisons per cell; we train 3, 9 comparisons per cell);
- the question "R-MADDPG >= MADDPG at lambda" for each side (agents, adversaries), with the
  training seed as the unit: a seed's value is its mean over every opponent of the grid
  except its own co-trained partner (the other algorithm's teams never meet theirs), and the
  interval is the Student-t 95% half-width over the 3 seeds. The verdict is "R-MADDPG above"
  or "R-MADDPG below" when the intervals do not overlap, "overlapping" otherwise.
Writes verdicts.json beside the Markdown with every number it prints.
"""
import argparse
import glob
import json
import math
import os
import sys

T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306}
ALGOS = ["MADDPG", "M3DDPG", "RMADDPG"]
SHORT = {"MADDPG": "MA", "M3DDPG": "M3", "RMADDPG": "RM"}
SHORT_LONG = {"MADDPG": "MADDPG", "M3DDPG": "M3DDPG", "RMADDPG": "R-MADDPG"}

# The paper's Tables 1-3 at the lambdas the grid trains (keys: (agents, adversaries)).
PAPER = {
    "simple_push": {  # Table 1: (AG, ADV) average steps on the target per episode
        0: {("M3DDPG", "M3DDPG"): (16.65, 12.22), ("M3DDPG", "MADDPG"): (16.67, 9.60),
            ("M3DDPG", "RMADDPG"): (16.68, 8.65), ("MADDPG", "M3DDPG"): (16.76, 12.09),
            ("MADDPG", "MADDPG"): (16.76, 9.41), ("MADDPG", "RMADDPG"): (16.76, 8.65),
            ("RMADDPG", "M3DDPG"): (4.9, 9.95), ("RMADDPG", "MADDPG"): (5.05, 7.37),
            ("RMADDPG", "RMADDPG"): (5.22, 7.21)},
        2: {("M3DDPG", "M3DDPG"): (4.26, 2.94), ("M3DDPG", "MADDPG"): (4.19, 3.28),
            ("M3DDPG", "RMADDPG"): (4.17, 3.34), ("MADDPG", "M3DDPG"): (3.82, 2.95),
            ("MADDPG", "MADDPG"): (3.75, 3.44), ("MADDPG", "RMADDPG"): (3.62, 3.56),
            ("RMADDPG", "M3DDPG"): (7.18, 3.4), ("RMADDPG", "MADDPG"): (7.21, 3.69),
            ("RMADDPG", "RMADDPG"): (7.27, 4.12)},
    },
    "simple_adversary": {  # Table 2: (AG success, ADV success, AG distance to non-target)
        0: {("MADDPG", "MADDPG"): (0.87, 0.40, 0.25), ("MADDPG", "RMADDPG"): (0.87, 0.47, 0.25),
            ("RMADDPG", "MADDPG"): (0.83, 0.42, 0.26), ("RMADDPG", "RMADDPG"): (0.83, 0.48, 0.27)},
        2: {("MADDPG", "MADDPG"): (0.68, 0.54, 0.64), ("MADDPG", "RMADDPG"): (0.68, 0.53, 0.64),
            ("RMADDPG", "MADDPG"): (0.86, 0.66, 0.61), ("RMADDPG", "RMADDPG"): (0.86, 0.72, 0.61)},
    },
    "simple_tag": {  # Table 3: prey touches per episode (prey = agents, predators = adversaries)
        0: {("MADDPG", "MADDPG"): (2.31,), ("RMADDPG", "MADDPG"): (2.15,),
            ("MADDPG", "RMADDPG"): (3.40,), ("RMADDPG", "RMADDPG"): (2.66,)},
        2: {("MADDPG", "MADDPG"): (2.85,), ("RMADDPG", "MADDPG"): (2.42,),
            ("MADDPG", "RMADDPG"): (3.19,), ("RMADDPG", "RMADDPG"): (2.69,)},
    },
}

# Per scenario: the table's metrics (name, paper index or None), and each side's verdict
# metrics (name, +1 when larger is better, -1 when smaller is better).
LAYOUT = {
    "simple_spread": {
        "table": [("success", None), ("covered_any_step", None), ("min_dist_sum", None),
                  ("occupied_landmarks", None), ("agents_true_return", None)],
        "sides": {"agents": [("covered_any_step", +1), ("success", +1),
                             ("agents_true_return", +1), ("min_dist_sum", -1)]},
    },
    "simple_push": {
        "table": [("agent_on_target_steps", 0), ("adversary_on_target_steps", 1)],
        "sides": {"agents": [("agent_on_target_steps", +1), ("agents_true_return", +1)],
                  "adversaries": [("adversary_on_target_steps", +1),
                                  ("adversaries_true_return", +1)]},
    },
    "simple_adversary": {
        "table": [("agent_success", 0), ("adversary_success", 1),
                  ("agent_min_dist_non_target", 2)],
        "sides": {"agents": [("agent_success", +1), ("agent_min_dist_non_target", -1),
                             ("agents_true_return", +1)],
                  "adversaries": [("adversary_success", +1), ("adversaries_true_return", +1)]},
    },
    "simple_tag": {
        "table": [("prey_touches", 0)],
        "sides": {"agents": [("prey_touches", -1), ("agents_true_return", +1)],
                  "adversaries": [("prey_touches", +1), ("adversaries_true_return", +1)]},
    },
}
SIDE_NAMES = {"simple_push": ("agent", "adversary"), "simple_adversary": ("agents", "adversary"),
              "simple_tag": ("prey", "predators"), "simple_spread": ("team", None)}


def mean_ci(xs):
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, float("nan")
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))
    return m, T95.get(len(xs) - 1, 1.96) * sd / math.sqrt(len(xs))


def load(out, sc, lam, seeds):
    """{(agents_algo, adv_algo_or_None, agent_seed, adv_seed): metrics mean dict}."""
    cells = {}
    base = f"{out}/eval/{sc}/lambda{lam}"
    for a in ALGOS:
        for b in (ALGOS if sc != "simple_spread" else [None]):
            for i in seeds:
                for j in (seeds if b else [i]):
                    f = f"{base}/{a}_vs_{b}/s{i}_s{j}.json" if b else f"{base}/{a}/s{i}.json"
                    if not os.path.exists(f):
                        sys.exit(f"grid_report: missing evaluation {f} (run scripts/paper-tables.sh)")
                    with open(f) as fh:
                        d = json.load(fh)
                    cells[(a, b, i, j)] = {k: v["mean"] for k, v in d["metrics"].items()}
    return cells


def side_seed_values(cells, sc, side, algo, metric, seeds):
    """One value per training seed of `algo` on `side`: its mean over every opponent of the
    grid but its own co-trained partner."""
    vals = []
    for s in seeds:
        if sc == "simple_spread":
            vals.append(cells[(algo, None, s, s)][metric])
            continue
        xs = []
        for (a, b, i, j), m in cells.items():
            mine = (a, i) if side == "agents" else (b, j)
            other = (b, j) if side == "agents" else (a, i)
            if mine != (algo, s) or other == (algo, s):
                continue
            xs.append(m[metric])
        vals.append(sum(xs) / len(xs))
    return vals


def verdict(rm, ma, sign):
    (mr, cr), (mm, cm) = rm, ma
    if mr - cr > mm + cm:
        return "R-MADDPG above" if sign > 0 else "R-MADDPG below"
    if mr + cr < mm - cm:
        return "R-MADDPG below" if sign > 0 else "R-MADDPG above"
    return "overlapping"


def fmt(x, digits=3):
    return "—" if x is None else f"{x:.{digits}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out")
    p.add_argument("--scenarios", default="simple_spread simple_push simple_adversary simple_tag")
    p.add_argument("--lambdas", default="0 2")
    p.add_argument("--seeds", default="201 202 203")
    p.add_argument("--algorithms", default=" ".join(ALGOS))
    args = p.parse_args()
    ALGOS[:] = args.algorithms.split()
    if "MADDPG" not in ALGOS or "RMADDPG" not in ALGOS:
        sys.exit("grid_report: --algorithms must include MADDPG and RMADDPG (the verdict compares them)")
    order = ["RMADDPG", "MADDPG"] + [a for a in ALGOS if a not in ("RMADDPG", "MADDPG")]
    lambdas = [int(x) if float(x).is_integer() else float(x) for x in args.lambdas.split()]
    seeds = args.seeds.split()
    report, lines = {}, []
    for sc in args.scenarios.split():
        if sc not in LAYOUT:
            sys.exit(f"grid_report: --scenarios: unknown scenario '{sc}'")
        lay, report[sc] = LAYOUT[sc], {}
        lines.append(f"## {sc}\n")
        for lam in lambdas:
            cells = load(args.out, sc, lam, seeds)
            paper = PAPER.get(sc, {}).get(lam, {})
            rep = report[sc][str(lam)] = {"cells": [], "sides": {}}
            # The cross-play table, mean over the 9 (or 3) evaluations of a cell.
            head = ["agents"] + (["adversaries"] if sc != "simple_spread" else [])
            for name, idx in lay["table"]:
                head += [f"{name}", "paper"] if idx is not None else [name]
            lines.append(f"### λ = {lam}: cross-play cells (mean ± Student-t 95% over the "
                         f"cell's evaluations; paper's value beside ours)\n")
            lines.append("| " + " | ".join(head) + " |")
            lines.append("|" + "---|" * len(head))
            for a in ALGOS:
                for b in (ALGOS if sc != "simple_spread" else [None]):
                    evs = [m for (a_, b_, _, _), m in cells.items() if a_ == a and b_ == b]
                    row = [SHORT[a]] + ([SHORT[b]] if b else [])
                    cell = {"agents": a, "adversaries": b}
                    for name, idx in lay["table"]:
                        m, c = mean_ci([e[name] for e in evs])
                        row.append(f"{m:.3f} ± {c:.3f}")
                        cell[name] = [m, c]
                        if idx is not None:
                            pv = paper.get((a, b))
                            row.append(fmt(pv[idx], 2) if pv else "—")
                            cell[name + "_paper"] = pv[idx] if pv else None
                    rep["cells"].append(cell)
                    lines.append("| " + " | ".join(row) + " |")
            lines.append("")
            # The verdicts, training seed as the unit.
            lines.append(f"### λ = {lam}: R-MADDPG against MADDPG, per side (training seed "
                         f"as the unit, n = {len(seeds)}, mean ± Student-t 95%)\n")
            lines.append("| side | metric | better | " + " | ".join(SHORT_LONG[a] for a in order)
                         + " | verdict |")
            lines.append("|---|---|---|" + "---|" * len(order) + "---|")
            for side, metrics in lay["sides"].items():
                label = SIDE_NAMES[sc][0 if side == "agents" else 1]
                for metric, sign in metrics:
                    st = {al: mean_ci(side_seed_values(cells, sc, side, al, metric, seeds))
                          for al in ALGOS}
                    v = verdict(st["RMADDPG"], st["MADDPG"], sign)
                    rep["sides"].setdefault(side, {})[metric] = {
                        "better": "larger" if sign > 0 else "smaller", "verdict": v,
                        **{al: list(st[al]) for al in ALGOS}}
                    lines.append(f"| {label} | {metric} | {'larger' if sign > 0 else 'smaller'} | "
                                 + " | ".join(f"{st[al][0]:.3f} ± {st[al][1]:.3f}"
                                              for al in order)
                                 + f" | {v} |")
            lines.append("")
    print("\n".join(lines))
    with open(os.path.join(args.out, "verdicts.json"), "w") as fh:
        json.dump(report, fh, indent=1)


if __name__ == "__main__":
    main()
