#!/usr/bin/env bash
# scripts/remedies_report.py on planted evaluations with known seed values: the seed-unit
# means, the gap closure, the decision rule's verdicts and the pilot's selection follow from
# the numbers planted here (computed by hand below).
set -euo pipefail
cd "$(dirname "$0")/../.."
T=$(mktemp -d /tmp/rmarl_remedies_report.XXXXXX)
trap 'rm -rf "$T"' EXIT
python3 - "$T" <<'PY'
import json, os, subprocess, sys
t = sys.argv[1]
# Per arm, the three seeds' values on both sides (each planted as two panel pairings whose
# mean is the value: v - 1 and v + 1).
plant = {"MADDPG": [5, 6, 7], "oracle": [15, 16, 17], "armA": [12, 13, 14],
         "armB": [6, 7, 8], "tuning": [9, 10, 11]}
for arm, vals in plant.items():
    for k, v in enumerate(vals):
        d = f"{t}/runs/simple_push/{arm}_lambda2_seed{511 + k}"
        os.makedirs(d)
        open(f"{d}/DONE", "w").write("1\n")
        pairs = []
        for side, metric in (("agents", "agent_on_target_steps"),
                             ("adversaries", "adversary_on_target_steps")):
            for x in (v - 1, v + 1):
                pairs.append({"side": side, "opponent": "p",
                              "result": {"metrics": {metric: {"mean": x}}}})
        json.dump({"pairings": pairs}, open(f"{d}/eval.json", "w"))
subprocess.run([sys.executable, "scripts/remedies_report.py", t], check=True,
               stdout=subprocess.DEVNULL)
r = json.load(open(f"{t}/report.json"))
fails = []
for side in ("agents", "adversaries"):
    c = r["cells"][f"simple_push:λ=2:{side}"]
    if c["gap"] != 10:
        fails.append(f"{side}: gap {c['gap']}, planted 16 - 6 = 10")
    a = c["arms"]
    # Means 13, 7, 10; closures (13-6)/10, (7-6)/10, (10-6)/10.
    for arm, mean, closure in (("armA", 13, 0.7), ("armB", 7, 0.1), ("tuning", 10, 0.4)):
        if abs(a[arm]["mean"] - mean) > 1e-12 or abs(a[arm]["closure"] - closure) > 1e-12:
            fails.append(f"{side} {arm}: {a[arm]['mean']}, {a[arm]['closure']}")
    # Half-width 4.303 / sqrt(3) = 2.484: armA [10.5, 15.5] is above MADDPG [3.5, 8.5];
    # tuning [7.5, 12.5] overlaps it.
    if abs(a["MADDPG"]["ci95"] - 4.303 / 3 ** 0.5) > 1e-9:
        fails.append(f"half-width {a['MADDPG']['ci95']}")
    want = {"armA": "recovers", "armB": "not above MADDPG", "tuning": "not above MADDPG",
            "MADDPG": "baseline", "oracle": "baseline"}
    for arm, v in want.items():
        if a[arm]["verdict"] != v:
            fails.append(f"{side} {arm}: verdict {a[arm]['verdict']}, expected {v}")
    # armA beats MADDPG on every seed pair: P = 1. armB (6, 7, 8) against (5, 6, 7): 6 wins
    # (6>5; 7>5, 7>6; 8>5, 8>6, 8>7) and 2 ties (6=6, 7=7): (6 + 1) / 9.
    if a["armA"]["p_improvement"][0] != 1.0 or abs(a["armB"]["p_improvement"][0] - 7 / 9) > 1e-12:
        fails.append(f"P(>MADDPG): {a['armA']['p_improvement']}, {a['armB']['p_improvement']}")
if r["selection"]["selected"] != ["armA", "tuning"]:
    fails.append(f"selection {r['selection']}")
text = open(f"{t}/README.md").read()
for want in ("Selected (the protocol's rule: the two largest positive mean closures): armA, tuning.",
             "armA on simple_push:λ=2:agents", "seed is the unit"):
    if want not in text:
        fails.append(f"README lacks: {want}")
# The gap check: the planted oracle (15-17) lies above MADDPG (5-7) on both sides; with the
# oracle's seeds moved to 6-8 (interval [4.5, 9.5] against [3.5, 8.5]) the gap does not show.
subprocess.run([sys.executable, "scripts/remedies_report.py", t, "--stage", "gap"], check=True,
               stdout=subprocess.DEVNULL)
g = json.load(open(f"{t}/report.json"))["gap_check"]
if g != {"simple_push:λ=2:agents": True, "simple_push:λ=2:adversaries": True}:
    fails.append(f"gap check {g}")
for k, v in enumerate([6, 7, 8]):
    d = f"{t}/runs/simple_push/oracle_lambda2_seed{511 + k}"
    e = json.load(open(f"{d}/eval.json"))
    for p in e["pairings"]:
        for m in p["result"]["metrics"].values():
            m["mean"] = v
    json.dump(e, open(f"{d}/eval.json", "w"))
subprocess.run([sys.executable, "scripts/remedies_report.py", t, "--stage", "gap"], check=True,
               stdout=subprocess.DEVNULL)
g = json.load(open(f"{t}/report.json"))["gap_check"]
if any(g.values()) or "dropped at this budget" not in open(f"{t}/README.md").read():
    fails.append(f"gap check with an overlapping oracle: {g}")
if fails:
    sys.exit("remedies_report_test:\n  " + "\n  ".join(fails))
print("remedies_report_test: ok")
PY
