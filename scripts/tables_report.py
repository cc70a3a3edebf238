#!/usr/bin/env python3
"""The paper's Tables 1-3 at all four lambdas, the robustness curve past the paper, the
retrain check and the budget experiment, made from the evaluations alone.

  scripts/tables_report.py NEW [--old results/2026-12-15-grid]

NEW is the results directory of scripts/robustness-grid.sh (lambda 1, 3, 5, 10 in NEW/eval,
the retrained cells in NEW/retrain, the 200,000-episode runs in NEW/budget); OLD holds the
grid of lambda 0 and 2. Writes into NEW: README.md (every table and verdict below, each number
computed here), report.json (the same numbers), curve_<scenario>.dat and fig_curve_<scenario>.png
(gnuplot, when installed), budget.dat and fig_budget.png. Cells whose runs or evaluations are
not in yet are shown as "pending": the report can be made at any point of the grid.

Method (that of scripts/grid_report.py): a training seed is the unit; a seed's value on a side
is its mean over every opponent team of its lambda except its own co-trained partner, and an
interval is the Student-t 95% half-width over the 3 seeds. Verdicts: "above" / "below" when
the two intervals do not overlap, "overlapping" otherwise.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import grid_report as gr  # noqa: E402  (the old grid's method and the paper's lambda 0 and 2)

SEEDS = ["201", "202", "203"]
LAMBDAS_PAPER = [0, 1, 2, 3]
LAMBDAS_CURVE = [0, 1, 2, 3, 5, 10]
GAMES = ["simple_spread", "simple_push", "simple_adversary", "simple_tag"]
TITLE = {"simple_spread": "cooperative navigation", "simple_push": "keep-away",
         "simple_adversary": "physical deception", "simple_tag": "predator-prey"}

# The paper's Tables 1-3 at lambda 1 and 3 (facts quoted from Zhang et al.; lambda 0 and 2
# are in grid_report.PAPER), same keys and value order.
PAPER_MORE = {
    "simple_push": {
        1: {("M3DDPG", "M3DDPG"): (9.70, 5.84), ("M3DDPG", "MADDPG"): (9.61, 7.47),
            ("M3DDPG", "RMADDPG"): (9.53, 7.99), ("MADDPG", "M3DDPG"): (6.31, 5.96),
            ("MADDPG", "MADDPG"): (6.23, 7.33), ("MADDPG", "RMADDPG"): (6.21, 8.09),
            ("RMADDPG", "M3DDPG"): (10.19, 6.19), ("RMADDPG", "MADDPG"): (10.15, 8.02),
            ("RMADDPG", "RMADDPG"): (10.02, 8.56)},
        3: {("M3DDPG", "M3DDPG"): (1.43, 1.69), ("M3DDPG", "MADDPG"): (1.47, 1.63),
            ("M3DDPG", "RMADDPG"): (1.38, 3.1), ("MADDPG", "M3DDPG"): (1.38, 1.43),
            ("MADDPG", "MADDPG"): (1.37, 1.5), ("MADDPG", "RMADDPG"): (1.32, 2.83),
            ("RMADDPG", "M3DDPG"): (5.32, 1.61), ("RMADDPG", "MADDPG"): (5.35, 1.94),
            ("RMADDPG", "RMADDPG"): (5.26, 3.73)},
    },
    "simple_adversary": {
        1: {("MADDPG", "MADDPG"): (0.76, 0.49, 0.45), ("MADDPG", "RMADDPG"): (0.76, 0.52, 0.45),
            ("RMADDPG", "MADDPG"): (0.77, 0.52, 0.41), ("RMADDPG", "RMADDPG"): (0.77, 0.55, 0.41)},
        3: {("MADDPG", "MADDPG"): (0.61, 0.63, 0.89), ("MADDPG", "RMADDPG"): (0.61, 0.50, 0.89),
            ("RMADDPG", "MADDPG"): (0.72, 0.56, 0.54), ("RMADDPG", "RMADDPG"): (0.73, 0.57, 0.54)},
    },
    "simple_tag": {
        1: {("MADDPG", "MADDPG"): (2.38,), ("RMADDPG", "MADDPG"): (1.61,),
            ("MADDPG", "RMADDPG"): (3.82,), ("RMADDPG", "RMADDPG"): (2.37,)},
        3: {("MADDPG", "MADDPG"): (3.20,), ("RMADDPG", "MADDPG"): (2.78,),
            ("MADDPG", "RMADDPG"): (4.64,), ("RMADDPG", "RMADDPG"): (3.58,)},
    },
}

# The games' main metric per side for the curve and the verdict: (side, metric, sign, label).
MAIN = {
    "simple_spread": [("agents", "covered_any_step", +1, "every landmark covered at some step"),
                      ("agents", "agents_true_return", +1, "true return")],
    "simple_push": [("agents", "agent_on_target_steps", +1, "agent steps on target"),
                    ("adversaries", "adversary_on_target_steps", +1, "adversary steps on target")],
    "simple_adversary": [("agents", "agent_success", +1, "agents' success"),
                         ("adversaries", "adversary_success", +1, "adversary's success")],
    "simple_tag": [("agents", "prey_touches", -1, "touches on the prey (prey side)"),
                   ("adversaries", "prey_touches", +1, "touches by the predators")],
}


def paper_value(sc, lam, a, b, idx):
    table = gr.PAPER.get(sc, {}).get(lam) or PAPER_MORE.get(sc, {}).get(lam) or {}
    v = table.get((a, b))
    return None if v is None else v[idx]


def algorithms_at(sc, lam):
    if lam in (0, 2):
        return ["MADDPG", "M3DDPG", "RMADDPG"]
    if lam in (1, 3) and sc in ("simple_spread", "simple_push"):
        return ["MADDPG", "M3DDPG", "RMADDPG"]
    return ["MADDPG", "RMADDPG"]


def load_cells(base, sc, lam, algos):
    """{(a, b, i, j): metrics} of every evaluation present (b, j None for navigation)."""
    cells = {}
    d = f"{base}/eval/{sc}/lambda{lam}"
    for a in algos:
        if sc == "simple_spread":
            for i in SEEDS:
                f = f"{d}/{a}/s{i}.json"
                if os.path.exists(f):
                    cells[(a, None, i, i)] = read_metrics(f)
            continue
        for b in algos:
            for i in SEEDS:
                for j in SEEDS:
                    f = f"{d}/{a}_vs_{b}/s{i}_s{j}.json"
                    if os.path.exists(f):
                        cells[(a, b, i, j)] = read_metrics(f)
    return cells


def read_metrics(path):
    with open(path) as fh:
        return {k: v["mean"] for k, v in json.load(fh)["metrics"].items()}


def complete(cells, sc, algos):
    want = len(algos) * len(SEEDS) * (1 if sc == "simple_spread" else len(algos) * len(SEEDS))
    return len(cells) == want


def seed_stat(cells, sc, side, algo, metric):
    """(mean, half-width, seed values) with the seed as the unit; None while incomplete."""
    try:
        vals = gr.side_seed_values(cells, sc, side, algo, metric, SEEDS)
    except (KeyError, ZeroDivisionError):
        return None
    m, h = gr.mean_ci(vals)
    return m, h, vals


def verdict(rm, ma, sign):
    if rm is None or ma is None:
        return "pending"
    v = gr.verdict(rm[:2], ma[:2], sign)
    return {"R-MADDPG above": "above", "R-MADDPG below": "below"}.get(v, v)


def fmt(stat, digits=3):
    return "pending" if stat is None else f"{stat[0]:.{digits}f} ± {stat[1]:.{digits}f}"


def base_for(lam, old, new):
    return old if lam in (0, 2) else new


def table_rows(sc, lam, old, new):
    """Per (agents, adversaries) cell: the mean over its evaluations of each table metric."""
    algos = algorithms_at(sc, lam)
    cells = load_cells(base_for(lam, old, new), sc, lam, algos)
    rows = {}
    for a in algos:
        for b in (algos if sc != "simple_spread" else [None]):
            evs = [m for (a_, b_, _, _), m in cells.items() if a_ == a and b_ == b]
            want = len(SEEDS) * (1 if b is None else len(SEEDS))
            rows[(a, b)] = evs if len(evs) == want else None
    return rows, cells, algos


def cell_seed_values(cells, a, b, name, adversary_unit):
    """A table cell's values with a training seed as the unit: per seed of the unit's side,
    the mean of `name` over its pairings with the other side's seeds in the cell."""
    out = []
    for s in SEEDS:
        vals = [m[name] for (a_, b_, i, j), m in cells.items()
                if a_ == a and b_ == b and (j if adversary_unit else i) == s]
        out.append(sum(vals) / len(vals))
    return out


def paper_tables(old, new, report):
    out = []
    layouts = {
        "simple_push": ("Table 1 — keep-away: average steps on the target per episode",
                        [("agent_on_target_steps", 0, "AG"), ("adversary_on_target_steps", 1, "ADV")]),
        "simple_adversary": ("Table 2 — physical deception: success rates and the agents' "
                             "distance to the non-target landmark",
                             [("agent_success", 0, "AG succ"), ("adversary_success", 1, "ADV succ"),
                              ("agent_min_dist_non_target", 2, "AG dist")]),
        "simple_tag": ("Table 3 — predator-prey: touches on the prey per episode (prey fewer, "
                       "predators more is better)", [("prey_touches", 0, "touches")]),
    }
    short = {"MADDPG": "MA", "M3DDPG": "M3", "RMADDPG": "RM"}
    for sc, (title, metrics) in layouts.items():
        out.append(f"### {title}\n")
        out.append("Each entry: ours / the paper's. Ours is the mean ± Student-t 95% half-width "
                   "over the cell's 3 training seeds of the side the metric belongs to (the "
                   "agents team's seeds for the agents' metrics" +
                   (" and the prey's touches" if sc == "simple_tag" else "") +
                   ", the adversaries' seeds for theirs), each seed's value its mean over its 3 "
                   "pairings in the cell: the 9 pairings of a cell are a crossed 3 × 3 design, "
                   "not 9 independent draws.\n")
        head = ["agents", "adversaries"]
        for lam in LAMBDAS_PAPER:
            head += [f"λ={lam} {label}" for _, _, label in metrics]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "---|" * len(head))
        pairs = []
        for lam in LAMBDAS_PAPER:
            for a in algorithms_at(sc, lam):
                for b in algorithms_at(sc, lam):
                    if (a, b) not in pairs and (paper_value(sc, lam, a, b, 0) is not None
                                                 or sc == "simple_push"):
                        pairs.append((a, b))
        tables_by_lam = {lam: table_rows(sc, lam, old, new) for lam in LAMBDAS_PAPER}
        rows_by_lam = {lam: t[0] for lam, t in tables_by_lam.items()}
        report.setdefault("tables", {})[sc] = {}
        for a, b in pairs:
            row = [short[a], short[b]]
            for lam in LAMBDAS_PAPER:
                evs = rows_by_lam[lam].get((a, b))
                for name, idx, _ in metrics:
                    pv = paper_value(sc, lam, a, b, idx)
                    ours = None if not evs else gr.mean_ci(
                        cell_seed_values(tables_by_lam[lam][1], a, b, name,
                                         adversary_unit=idx == 1 and sc != "simple_tag"))
                    cell = ("—" if (a, b) not in rows_by_lam[lam] else
                            ("pending" if ours is None else f"{ours[0]:.2f} ± {ours[1]:.2f}"))
                    row.append(f"{cell} / {'—' if pv is None else f'{pv:.2f}'}")
                    report["tables"][sc].setdefault(f"{a}_vs_{b}", {})[f"{lam}:{name}"] = {
                        "ours": None if ours is None else list(ours), "paper": pv}
            out.append("| " + " | ".join(row) + " |")
        out.append("")
    return out


ROUNDING = 0.01  # The tables' rounding (2 decimals): a margin below it is flagged.


def margin(a, b):
    """How far apart two intervals (mean, half-width, ...) are: the gap between their edges."""
    return max(a[0] - a[1] - (b[0] + b[1]), b[0] - b[1] - (a[0] + a[1]))


def side_verdicts(old, new, report):
    """R-MADDPG against MADDPG per game, side and lambda, the seed as the unit."""
    out = ["| game | side: metric | better | " +
           " | ".join(f"λ={lam}" for lam in LAMBDAS_CURVE) + " |",
           "|---|---|---|" + "---|" * len(LAMBDAS_CURVE)]
    curves = report.setdefault("curves", {})
    for sc in GAMES:
        for side, metric, sign, label in MAIN[sc]:
            key = f"{sc}:{side}:{metric}"
            curves[key] = {}
            row = [TITLE[sc], f"{side}: {metric}", "larger" if sign > 0 else "smaller"]
            for lam in LAMBDAS_CURVE:
                algos = algorithms_at(sc, lam)
                cells = load_cells(base_for(lam, old, new), sc, lam, algos)
                st = {}
                for al in ("MADDPG", "RMADDPG"):
                    st[al] = seed_stat(cells, sc, side, al, metric) if complete(cells, sc, algos) else None
                v = verdict(st["RMADDPG"], st["MADDPG"], sign)
                gap = margin(st["RMADDPG"], st["MADDPG"]) if v in ("above", "below") else None
                curves[key][str(lam)] = {"RMADDPG": st["RMADDPG"], "MADDPG": st["MADDPG"],
                                         "verdict": v, "margin": gap}
                row.append(v + ("*" if gap is not None and gap < ROUNDING else ""))
            out.append("| " + " | ".join(row) + " |")
    return out


def written_verdict(report):
    """The verdict in words, from the verdict table and the curves: where R-MADDPG's interval
    lies apart from MADDPG's (above, below; from which lambda), where MADDPG breaks."""
    above, below, pending, thin = [], [], [], []
    for sc in GAMES:
        for side, metric, sign, label in MAIN[sc]:
            key = f"{sc}:{side}:{metric}"
            pts = report["curves"][key]
            what = f"{TITLE[sc]}, {label}" + ("" if "side" in label else f" ({side} side)")
            ups = [lam for lam in LAMBDAS_CURVE if pts[str(lam)]["verdict"] == "above"]
            downs = [lam for lam in LAMBDAS_CURVE if pts[str(lam)]["verdict"] == "below"]
            for lam in ups + downs:
                gap = pts[str(lam)]["margin"]
                if gap is not None and gap < ROUNDING:
                    thin.append(f"{what} at λ = {lam} ({pts[str(lam)]['verdict']} by {gap:.4f})")
            if any(pts[str(lam)]["verdict"] == "pending" for lam in LAMBDAS_CURVE):
                pending.append(what)
            lams = lambda ls: ", ".join(str(lam) for lam in ls)
            if ups:
                above.append(f"{what}: at λ = {lams(ups)}")
            if downs:
                below.append(f"{what}: at λ = {lams(downs)}")
    out = ["**R-MADDPG beats MADDPG** (its interval entirely on the better side), "
           + ("; ".join(above) if above else "nowhere") + ".", "",
           "**R-MADDPG loses to MADDPG** (its interval entirely on the worse side), "
           + ("; ".join(below) if below else "nowhere") + ".", "",
           "Everywhere else the intervals overlap."]
    if thin:
        out += ["", f"**Verdicts on a margin below the tables' rounding** ({ROUNDING:g}: the "
                "intervals' edges are closer than the tables can show; marked * in the verdict "
                "table): " + "; ".join(thin) + "."]
    broke, held = [], []
    for sc in GAMES:
        for side, metric, sign, label in MAIN[sc]:
            b = report.get("breaks", {}).get(f"{sc}:{side}:{metric}")
            if b == "n/a":
                continue
            (broke if b is not None else held).append(
                f"{TITLE[sc]}, {label}" + (f" at λ = {b}" if b is not None else ""))
    out += ["", "**Where MADDPG breaks** (its main metric below half its λ = 0 value; for the "
            "prey's touches, where fewer is better, above twice it): "
            + ("; ".join(broke) if broke else "nowhere")
            + ". It does not break, up to the largest λ evaluated, on "
            + ("; ".join(held) if held else "none") + "."]
    if pending:
        out += ["", "Not final: cells pending in " + "; ".join(pending) + "."]
    report["written_verdict"] = {"above": above, "below": below, "breaks": broke,
                                 "holds": held, "pending": pending, "thin_margins": thin}
    return out


def curve_tables_and_plots(new, report, plots):
    out = []
    for sc in GAMES:
        for side, metric, sign, label in MAIN[sc]:
            key = f"{sc}:{side}:{metric}"
            pts = report["curves"][key]
            out.append(f"**{TITLE[sc]} — {label}** ({side} side, `{metric}`, "
                       f"{'larger' if sign > 0 else 'smaller'} is better)\n")
            out.append("| λ | R-MADDPG | MADDPG | verdict |")
            out.append("|---|---|---|---|")
            for lam in LAMBDAS_CURVE:
                p = pts[str(lam)]
                out.append(f"| {lam} | {fmt(p['RMADDPG'])} | {fmt(p['MADDPG'])} | {p['verdict']} |")
            base0 = pts["0"]["MADDPG"]
            broke = None
            if metric.endswith("_return"):  # Negative values: "half of it" has no meaning.
                report.setdefault("breaks", {})[key] = "n/a"
                out.append("\nMADDPG breaks: not defined for a return (negative values).\n")
                base0 = None
            if base0 is not None:
                for lam in LAMBDAS_CURVE[1:]:
                    p = pts[str(lam)]["MADDPG"]
                    if p is None:
                        continue
                    worse = p[0] < base0[0] / 2 if sign > 0 else p[0] > base0[0] * 2
                    if worse:
                        broke = lam
                        break
            if not metric.endswith("_return"):
                report.setdefault("breaks", {})[key] = broke
                rule = "below half" if sign > 0 else "above twice"
                out.append(f"\nMADDPG breaks ({rule} its λ = 0 value): "
                           + ((("not up to λ = 10 (some λ pending)" if any(
                               pts[str(lam)]["MADDPG"] is None for lam in LAMBDAS_CURVE)
                               else "not up to λ = 10") if broke is None else f"at λ = {broke}"))
                           + ".\n")
            dat = os.path.join(new, f"curve_{sc}_{side}_{metric}.dat")
            with open(dat, "w") as fh:
                fh.write("# lambda rmaddpg_mean rmaddpg_ci95 maddpg_mean maddpg_ci95\n")
                for lam in LAMBDAS_CURVE:
                    p = pts[str(lam)]
                    if p["RMADDPG"] is None or p["MADDPG"] is None:
                        continue
                    fh.write(f"{lam} {p['RMADDPG'][0]:.6g} {p['RMADDPG'][1]:.6g} "
                             f"{p['MADDPG'][0]:.6g} {p['MADDPG'][1]:.6g}\n")
            if plots:
                png = os.path.join(new, f"fig_curve_{sc}_{side}_{metric}.png")
                script = (f"set terminal pngcairo size 800,480 noenhanced; set output '{png}'; "
                          f"set title '{TITLE[sc]}: {label.replace(chr(39), '')} against lambda "
                          "(95% band, seed as unit)'; "
                          f"set xlabel 'lambda'; set ylabel '{metric}'; set key outside; "
                          f"set style fill transparent solid 0.2 noborder; "
                          f"plot '{dat}' u 1:($2-$3):($2+$3) w filledcurves lc rgb '#1f77b4' notitle, "
                          f"'' u 1:2 w lp lc rgb '#1f77b4' pt 7 t 'R-MADDPG', "
                          f"'' u 1:($4-$5):($4+$5) w filledcurves lc rgb '#d62728' notitle, "
                          f"'' u 1:4 w lp lc rgb '#d62728' pt 5 t 'MADDPG'")
                if os.path.getsize(dat) > 60:
                    subprocess.run(["gnuplot", "-e", script], check=False,
                                   stderr=subprocess.DEVNULL)
    return out


def retrain_check(old, new, report):
    """Each retrained cell's seed value against the old cell's interval."""
    out = ["| cell | side: metric | old seeds 201-203 (mean ± t95) | old seeds' values | "
           "one more seed's 95% prediction interval | retrained seed 201 | inside the mean's "
           "interval | inside the prediction interval |",
           "|---|---|---|---|---|---|---|---|"]
    checks = [("simple_adversary", 2, "RMADDPG"), ("simple_adversary", 2, "MADDPG"),
              ("simple_spread", 0, "MADDPG")]
    report["retrain"] = []
    for sc, lam, algo in checks:
        old_cells = load_cells(old, sc, lam, ["MADDPG", "M3DDPG", "RMADDPG"])
        for side, metric, sign, label in MAIN[sc]:
            o = seed_stat(old_cells, sc, side, algo, metric)
            d = f"{new}/retrain/eval/{sc}/lambda{lam}"
            xs = []
            if sc == "simple_spread":
                f = f"{d}/{algo}/s201.json"
                if os.path.exists(f):
                    xs.append(read_metrics(f)[metric])
            else:
                for f in glob.glob(f"{d}/{side}_side/*_vs_*/s*_s*.json"):
                    a, b = os.path.basename(os.path.dirname(f)).split("_vs_")
                    i, j = os.path.basename(f)[1:-5].split("_s")
                    me, other = ((a, i), (b, j)) if side == "agents" else ((b, j), (a, i))
                    if me[0] == algo and other != (algo, "201"):
                        xs.append(read_metrics(f)[metric])
            want = 1 if sc == "simple_spread" else 8
            new_v = sum(xs) / len(xs) if len(xs) == want else None
            inside = (None if o is None or new_v is None
                      else o[0] - o[1] <= new_v <= o[0] + o[1])
            # One new seed is one draw: its interval is t95 * sd * sqrt(1 + 1/n), the mean's
            # half-width times sqrt(n + 1).
            pred = None if o is None else o[1] * math.sqrt(len(o[2]) + 1)
            in_pred = (None if pred is None or new_v is None
                       else o[0] - pred <= new_v <= o[0] + pred)
            report["retrain"].append({"scenario": sc, "lambda": lam, "algorithm": algo,
                                      "side": side, "metric": metric,
                                      "old": None if o is None else list(o[:2]),
                                      "old_seeds": None if o is None else o[2],
                                      "retrained": new_v, "inside": inside,
                                      "prediction_half_width": pred,
                                      "inside_prediction": in_pred})
            yes = lambda b: "pending" if b is None else ("yes" if b else "no")
            vals = "pending" if o is None else ", ".join(f"{v:.3f}" for v in o[2])
            pi = "pending" if pred is None else f"{o[0]:.3f} ± {pred:.3f}"
            out.append(f"| {TITLE[sc]}, {gr.SHORT_LONG[algo]}, λ = {lam} | {side}: {metric} | "
                       f"{fmt(o)} | {vals} | {pi} | "
                       f"{'pending' if new_v is None else f'{new_v:.3f}'} | {yes(inside)} | "
                       f"{yes(in_pred)} |")
    rs = report["retrain"]
    if all(r["inside"] is not None for r in rs):
        out_mean = [f"{TITLE[r['scenario']]} {gr.SHORT_LONG[r['algorithm']]} λ = {r['lambda']}, "
                    f"{r['side']}' {r['metric']}" for r in rs if not r["inside"]]
        out_pred = [r for r in rs if not r["inside_prediction"]]
        out += ["", f"{sum(r['inside'] for r in rs)} of {len(rs)} retrained values lie inside "
                "the old cell's interval of the mean"
                + ("." if not out_mean else "; outside: " + "; ".join(out_mean) + ".")
                + " That interval is for the mean of 3 seeds; one retrained seed is one more "
                "draw, and the interval it should land in is the prediction interval for one "
                f"more seed. {len(rs) - len(out_pred)} of {len(rs)} lie inside that: "
                + ("the new binaries train like the old ones, within seed-to-seed variation, "
                   "so the λ ∈ {0, 2} grid and this one are mixed in one table fairly."
                   if not out_pred else
                   "the cells outside it differ beyond seed-to-seed variation, and the columns "
                   "at λ ∈ {0, 2} and at the other λ are not comparable there.")]
    return out


def budget(new, report, plots):
    """The 200,000-episode navigation runs: both success criteria against episodes."""
    out = []
    series = {}
    for algo in ("MADDPG", "RMADDPG"):
        for s in SEEDS:
            f = f"{new}/budget/runs/simple_spread/{algo}_lambda0_seed{s}/metrics.csv"
            if not os.path.exists(os.path.dirname(f) + "/DONE"):
                continue
            with open(f) as fh:
                head = fh.readline().strip().split(",")
                rows = [dict(zip(head, map(float, line.split(",")))) for line in fh if line.strip()]
            series[(algo, s)] = rows
    report["budget"] = {}
    if not series:
        return ["All 6 runs pending."]
    out.append("| run | episodes | final `success` | final `covered_any_step` | `success` ≥ 0.9 at "
               "| `covered_any_step` ≥ 0.9 at |")
    out.append("|---|---|---|---|---|---|")
    for (algo, s), rows in sorted(series.items()):
        first = {}
        for crit in ("success", "covered_any_step"):
            hit = next((int(r["episodes"]) for r in rows if r[crit] >= 0.9), None)
            first[crit] = hit
        last = rows[-1]
        report["budget"][f"{algo}_seed{s}"] = {"final_success": last["success"],
                                               "final_covered": last["covered_any_step"],
                                               "first_0.9": first}
        out.append(f"| {gr.SHORT_LONG[algo]} seed {s} | {int(last['episodes'])} | "
                   f"{last['success']:.3f} | {last['covered_any_step']:.3f} | "
                   f"{first['success'] or 'never'} | {first['covered_any_step'] or 'never'} |")
    dat = os.path.join(new, "budget.dat")
    with open(dat, "w") as fh:
        fh.write("# episodes then, per run (" + " ".join(f"{a}_s{s}" for a, s in sorted(series))
                 + "): success covered_any_step (training episodes' rates per 1,000)\n")
        n = min(len(r) for r in series.values())
        for k in range(n):
            vals = [series[key][k] for key in sorted(series)]
            fh.write(f"{int(vals[0]['episodes'])} " + " ".join(
                f"{v['success']:.4f} {v['covered_any_step']:.4f}" for v in vals) + "\n")
    if plots:
        png = os.path.join(new, "fig_budget.png")
        parts = []
        for k, (algo, s) in enumerate(sorted(series)):
            parts.append(f"'{dat}' u 1:{2 + 2 * k} w l t '{algo} s{s} success'")
            parts.append(f"'{dat}' u 1:{3 + 2 * k} w l dt 2 t '{algo} s{s} covered_any_step'")
        script = ("set terminal pngcairo size 900,540 noenhanced; "
                  f"set output '{png}'; set title 'cooperative navigation, lambda 0: success "
                  "during training'; set xlabel 'episodes'; set ylabel 'rate'; set key outside; "
                  "set yrange [0:1]; plot " + ", ".join(parts))
        subprocess.run(["gnuplot", "-e", script], check=False, stderr=subprocess.DEVNULL)
    return out


def count_runs(new):
    done = len(glob.glob(f"{new}/**/runs/*/*/DONE", recursive=True))
    return done


README_BEGIN = "<!-- generated by scripts/tables_report.py --readme: the verdict -->"
README_END = "<!-- end of the generated verdict -->"


def readme_summary(report):
    """The top-level README's summary of the tables, from the written verdict."""
    w = report["written_verdict"]
    join = lambda xs: "; ".join(xs) if xs else "nowhere"
    text = ("The verdict, with the training seed as the unit (Student-t 95% over 3 seeds): "
            f"R-MADDPG beats MADDPG with intervals apart on {join(w['above'])}. It loses, its "
            f"interval entirely on the worse side, on {join(w['below'])}. Everywhere else the "
            f"intervals overlap. MADDPG breaks (below half its λ = 0 level) on {join(w['breaks'])}.")
    if w.get("thin_margins"):
        text += (" A verdict rests on a margin below the tables' rounding on "
                 + "; ".join(w["thin_margins"]) + ".")
    if w["pending"]:
        text += " Not final: cells pending."
    return text


def write_readme(path, report):
    """Replaces the marked block of `path` with the summary; exits naming a missing marker."""
    text = open(path).read()
    if README_BEGIN not in text or README_END not in text:
        sys.exit(f"tables_report: {path} has no generated-verdict markers")
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    import textwrap
    body = "\n".join(textwrap.wrap(readme_summary(report), 95, break_on_hyphens=False))
    with open(path + ".tmp", "w") as fh:
        fh.write(head + README_BEGIN + "\n" + body + "\n" + README_END + tail)
    os.replace(path + ".tmp", path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("new")
    p.add_argument("--old", default="results/2026-12-15-grid")
    p.add_argument("--readme", default="",
                   help="also rewrite the generated verdict between the markers of this file")
    args = p.parse_args()
    for d in (args.new, args.old):
        if not os.path.isdir(d):
            sys.exit(f"tables_report: {d}: not a directory")
    plots = subprocess.run(["sh", "-c", "command -v gnuplot"], capture_output=True).returncode == 0
    report = {}
    tables = paper_tables(args.old, args.new, report)
    verdicts = side_verdicts(args.old, args.new, report)
    curves = curve_tables_and_plots(args.new, report, plots)
    words = written_verdict(report)
    retrain = retrain_check(args.old, args.new, report)
    bud = budget(args.new, report, plots)
    lines = [
        "# The paper's tables whole, and the robustness curve past the paper",
        "",
        "Made by `scripts/tables_report.py` from the evaluations in `eval/` (λ = 1, 3, 5, 10, "
        "this directory's runs, binaries in `provenance.md`) and those of "
        f"`{os.path.relpath(args.old, args.new)}/eval/` (λ = 0, 2); no number here is typed "
        "by hand. Runs: `scripts/robustness-grid.sh`; "
        f"{count_runs(args.new)} finished runs in this directory so far. A cell reads "
        "\"pending\" until its runs and evaluations are in.",
        "",
        "Method: 1,000 evaluation episodes per pairing, every agents team of a λ against every "
        "adversaries team of that λ; a training seed is the unit (its mean over every "
        "opponent but its co-trained partner; in Tables 1–3, over the cell's opponents), "
        "intervals Student-t 95% over 3 seeds "
        "(`scripts/grid_report.py`'s method). The paper trained 5 seeds (25 comparisons per "
        "cell). M3DDPG is trained at λ = 1 and 3 on cooperative navigation and keep-away "
        "only, and not at λ = 5, 10: the opponent sets at those λ are smaller.",
        "",
        "To resume or reproduce (resumable: finished runs and evaluations are kept), with the "
        "commit of `provenance.md`:",
        "",
        "```sh",
        "scripts/grid-binaries.sh COMMIT ~/.cache/rmarl-grid/COMMIT   # prints its build dir",
        "scripts/robustness-grid.sh --build ~/.cache/rmarl-grid/COMMIT/build --jobs 2",
        "scripts/commit-runs.sh results/2026-12-21-tables",
        "python3 scripts/tables_report.py results/2026-12-21-tables",
        "```",
        "",
        "## Verdict",
        "",
        *words,
        "",
        "## R-MADDPG against MADDPG, per game, side and λ",
        "",
        "*above* / *below*: R-MADDPG's interval lies entirely above / below MADDPG's (in the "
        "metric's better direction); *overlapping*: they overlap.",
        "",
        *verdicts,
        "",
        "## The paper's Tables 1–3",
        "",
        *tables,
        "## The robustness curve (λ = 0 … 10)",
        "",
        "Figures: `fig_curve_<game>_<side>_<metric>.png`; the numbers: `curve_*.dat` and below.",
        "",
        *curves,
        "## Mixing the two grids: the retrained cells",
        "",
        "Three cells of the λ ∈ {0, 2} grid retrained with these binaries (seed 201) and "
        "evaluated against the old grid's teams in the same way; *inside* means within the "
        "old cell's interval.",
        "",
        *retrain,
        "",
        "## Budget: cooperative navigation at λ = 0 to 200,000 episodes",
        "",
        "The training curve's rates per 1,000 episodes (`budget.dat`, `fig_budget.png`), and "
        "the first logged episode at which each criterion reaches 0.9.",
        "",
        *bud,
        "",
    ]
    with open(os.path.join(args.new, "README.md"), "w") as fh:
        fh.write("\n".join(lines))
    with open(os.path.join(args.new, "report.json"), "w") as fh:
        json.dump(report, fh, indent=1, default=lambda x: list(x))
    if args.readme:
        write_readme(args.readme, report)
    print(f"tables_report: wrote {args.new}/README.md and report.json")


if __name__ == "__main__":
    main()
