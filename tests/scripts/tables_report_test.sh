#!/usr/bin/env bash
# scripts/tables_report.py on planted evaluations with known seed values (cooperative
# navigation only; every other game must read "pending"): the curve's cells are the seed
# mean and the Student-t 95% half-width computed here, the verdicts and the written verdict
# follow from where the intervals lie, MADDPG's break is the first lambda below half its
# lambda-0 value, and the budget table finds the first logged episode at 0.9.
set -euo pipefail
cd "$(dirname "$0")/../.."
T=$(mktemp -d /tmp/rmarl_tables_report.XXXXXX)
trap 'rm -rf "$T"' EXIT
python3 - "$T" <<'PYEOF'
import json, math, os, subprocess, sys
t = sys.argv[1]
old, new = f"{t}/old", f"{t}/new"
# covered_any_step per lambda, algorithm and seed 201-203 (true return: -500 + 100 x it).
covered = {
    0: {"MADDPG": [0.80, 0.82, 0.84], "RMADDPG": [0.70, 0.80, 0.90], "M3DDPG": [0.5] * 3},
    1: {"MADDPG": [0.60, 0.62, 0.64], "RMADDPG": [0.95, 0.96, 0.97], "M3DDPG": [0.5] * 3},
    2: {"MADDPG": [0.55, 0.60, 0.65], "RMADDPG": [0.50, 0.60, 0.70], "M3DDPG": [0.5] * 3},
    3: {"MADDPG": [0.70, 0.72, 0.74], "RMADDPG": [0.10, 0.11, 0.12], "M3DDPG": [0.5] * 3},
    5: {"MADDPG": [0.30, 0.31, 0.32], "RMADDPG": [0.30, 0.32, 0.34]},
}  # lambda 10: no evaluations (pending).
for lam, algos in covered.items():
    base = old if lam in (0, 2) else new
    for algo, vals in algos.items():
        d = f"{base}/eval/simple_spread/lambda{lam}/{algo}"
        os.makedirs(d, exist_ok=True)
        for seed, v in zip(("201", "202", "203"), vals):
            with open(f"{d}/s{seed}.json", "w") as f:
                json.dump({"metrics": {"covered_any_step": {"mean": v},
                                       "agents_true_return": {"mean": -500 + 100 * v}}}, f)
# The retrain check: navigation MADDPG lambda 0 retrained at 0.90, outside the old mean's
# interval (0.82 +- 0.050) and inside one more seed's prediction interval (+- 0.099).
d = f"{new}/retrain/eval/simple_spread/lambda0/MADDPG"
os.makedirs(d)
with open(f"{d}/s201.json", "w") as f:
    json.dump({"metrics": {"covered_any_step": {"mean": 0.90},
                           "agents_true_return": {"mean": -410.0}}}, f)
run = f"{new}/budget/runs/simple_spread/MADDPG_lambda0_seed201"
os.makedirs(run)
open(f"{run}/DONE", "w").write("1\n")
with open(f"{run}/metrics.csv", "w") as f:
    f.write("episodes,success,covered_any_step\n1000,0.1,0.2\n2000,0.5,0.95\n3000,0.92,0.97\n")

r = subprocess.run([sys.executable, "scripts/tables_report.py", new, "--old", old],
                   capture_output=True, text=True)
assert r.returncode == 0, r.stderr
text = open(f"{new}/README.md").read()
fails = []
def want(s):
    if s not in text:
        fails.append(s)

T95_2DF = 4.302653  # Student's t, 97.5th percentile, 2 degrees of freedom.
def cell(vals):
    m = sum(vals) / 3
    sd = math.sqrt(sum((x - m) ** 2 for x in vals) / 2)
    return f"{m:.3f} ± {T95_2DF * sd / math.sqrt(3):.3f}"
expect = {0: "overlapping", 1: "above", 2: "overlapping", 3: "below", 5: "overlapping"}
for lam, v in expect.items():
    rm, ma = covered[lam]["RMADDPG"], covered[lam]["MADDPG"]
    # Independently of the script: apart when one interval's edge passes the other's.
    lo = lambda xs: float(cell(xs).split(" ± ")[0]) - float(cell(xs).split(" ± ")[1])
    hi = lambda xs: float(cell(xs).split(" ± ")[0]) + float(cell(xs).split(" ± ")[1])
    mine = "above" if lo(rm) > hi(ma) else "below" if hi(rm) < lo(ma) else "overlapping"
    assert mine == v, (lam, mine, v)  # The planted values mean what this test says.
    want(f"| {lam} | {cell(rm)} | {cell(ma)} | {v} |")
want("| 10 | pending | pending | pending |")
m, h = (float(x) for x in cell(covered[0]["MADDPG"]).split(" ± "))
pred = T95_2DF * 0.02 * math.sqrt(1 + 1 / 3)  # sd 0.02 of 0.80, 0.82, 0.84.
assert abs(0.90 - m) > h and abs(0.90 - m) < pred
want(f"| cooperative navigation, MADDPG, λ = 0 | agents: covered_any_step | {cell(covered[0]['MADDPG'])} "
     f"| 0.800, 0.820, 0.840 | 0.820 ± {pred:.3f} | 0.900 | no | yes |")
want("**R-MADDPG beats MADDPG** (its interval entirely on the better side), cooperative "
     "navigation, every landmark covered at some step (agents side): at λ = 1; cooperative "
     "navigation, true return (agents side): at λ = 1.")
want("**R-MADDPG loses to MADDPG** (its interval entirely on the worse side), cooperative "
     "navigation, every landmark covered at some step (agents side): at λ = 3; cooperative "
     "navigation, true return (agents side): at λ = 3.")
# 0.31 < 0.82 / 2 at lambda 5; 0.62 and 0.72 are above it.
want("cooperative navigation, every landmark covered at some step at λ = 5")
want("MADDPG breaks (below half its λ = 0 value): at λ = 5.")
want("Not final: cells pending in cooperative navigation")
want("| 3000 | 0.920 | 0.970 | 3000 | 2000 |")
for other in ("keep-away", "physical deception", "predator-prey"):
    row = next(l for l in text.splitlines() if l.startswith(f"| {other} |"))
    if row.count("pending") != 6:
        fails.append(f"{other}: not all 6 lambdas pending: {row}")
rep = json.load(open(f"{new}/report.json"))
if rep["breaks"]["simple_spread:agents:covered_any_step"] != 5:
    fails.append(f"report.json breaks: {rep['breaks']}")
# A table cell's seed-unit values by hand: a crossed 3 x 3 cell, agents seed i, adversaries j.
sys.path.insert(0, "scripts")
import tables_report as tr
cell = {("MADDPG", "RMADDPG", i, j): {"m": 10 * int(i[-1]) + int(j[-1])}
        for i in tr.SEEDS for j in tr.SEEDS}
# Agents seed 201: (11 + 12 + 13) / 3 = 12; adversaries seed 202: (12 + 22 + 32) / 3 = 22.
if tr.cell_seed_values(cell, "MADDPG", "RMADDPG", "m", adversary_unit=False) != [12, 22, 32]:
    fails.append("cell_seed_values, agents' seeds")
if tr.cell_seed_values(cell, "MADDPG", "RMADDPG", "m", adversary_unit=True) != [21, 22, 23]:
    fails.append("cell_seed_values, adversaries' seeds")
# Intervals [4, 6] and [1, 3.996]: apart by 0.004, below the rounding.
if abs(tr.margin((5, 1), (2.498, 1.498)) - 0.004) > 1e-12 or tr.margin((5, 1), (4, 1)) >= 0:
    fails.append("margin")
if fails:
    print("tables_report_test: missing from the report:\n  " + "\n  ".join(fails), file=sys.stderr)
    sys.exit(1)
print("tables_report_test: ok")
PYEOF
