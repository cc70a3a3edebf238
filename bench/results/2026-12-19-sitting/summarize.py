#!/usr/bin/env python3
"""The sitting's tables from its JSON files: e2e rounds (env steps/s and ratios), the PyTorch
ratio, learner_bench's 2-thread ratios. Prints Markdown. Usage: summarize.py [DIR] (default: the
directory of this script)."""
import glob, json, os, re, statistics as st, sys

D = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))

def load(name):
    p = os.path.join(D, name)
    return json.load(open(p)) if os.path.exists(p) else None

def cluster(d):
    return next(r["env_steps_per_s"] for r in d["results"] if r["mode"] == "cluster")

def trainer(d, envs, key="env_steps_per_s"):
    return next(r.get(key) for r in d["results"] if r["mode"] == "single_process_trainer" and r["envs"] == envs)

rows = []
for k in range(1, 20):
    h = load(f"e2e_host_{k}.json")
    if h is None: continue
    b, o = load(f"e2e_before_{k}.json"), load(f"e2e_on_{k}.json")
    rows.append(dict(k=k, before=cluster(b) if b else None, on=cluster(o) if o else None,
                     host=cluster(h), t1=trainer(h, 1), t64=trainer(h, 64),
                     t64e=trainer(h, 64, "early_env_steps_per_s")))
f = lambda x: "—" if x is None else f"{x:,.0f}"
r2 = lambda x: "—" if x is None else f"{x:.2f}"
print("| round | before | on | hosted | trainer 1 env | trainer 64 envs | trainer 64 envs, early window |"
      " on / before | hosted / before | on / trainer (64) | hosted / trainer (64) | hosted / trainer (64, early) | hosted / trainer (1) |")
print("|" + "---|" * 13)
cols = {c: [] for c in ["before", "on", "host", "t1", "t64", "t64e", "ob", "hb", "ot", "ht", "hte", "ht1"]}
for r in rows:
    ob = r["on"] / r["before"] if r["before"] and r["on"] else None
    hb = r["host"] / r["before"] if r["before"] else None
    ot = r["on"] / r["t64"] if r["on"] else None
    ht, hte, ht1 = r["host"] / r["t64"], (r["host"] / r["t64e"] if r["t64e"] else None), r["host"] / r["t1"]
    for c, v in [("before", r["before"]), ("on", r["on"]), ("host", r["host"]), ("t1", r["t1"]),
                 ("t64", r["t64"]), ("t64e", r["t64e"]), ("ob", ob), ("hb", hb), ("ot", ot),
                 ("ht", ht), ("hte", hte), ("ht1", ht1)]:
        if v is not None: cols[c].append(v)
    print(f"| {r['k']} | {f(r['before'])} | {f(r['on'])} | {f(r['host'])} | {f(r['t1'])} | {f(r['t64'])} | {f(r['t64e'])} |"
          f" {r2(ob)} | {r2(hb)} | {r2(ot)} | {r2(ht)} | {r2(hte)} | {r2(ht1)} |")
m = {c: (st.median(v) if v else None) for c, v in cols.items()}
print(f"| median | {f(m['before'])} | {f(m['on'])} | {f(m['host'])} | {f(m['t1'])} | {f(m['t64'])} | {f(m['t64e'])} |"
      f" **{r2(m['ob'])}** | **{r2(m['hb'])}** | **{r2(m['ot'])}** | **{r2(m['ht'])}** | {r2(m['hte'])} | {r2(m['ht1'])} |")
for c in ["ob", "hb", "ot", "ht", "hte", "ht1"]:
    if cols[c]: print(f"{c}: range {min(cols[c]):.2f}-{max(cols[c]):.2f}, n={len(cols[c])}")

# The PyTorch ratio.
print()
def pt_ms(name):
    p = os.path.join(D, name)
    if not os.path.exists(p): return None
    txt = open(p).read()
    m = re.search(r'"update_ms"\s*:\s*([0-9.]+)', txt)
    return float(m.group(1)) if m else None
def lb_ms(name):
    d = load(name)
    if d is None: return None
    s = json.dumps(d)
    m = re.search(r'"update_ms"\s*:\s*([0-9.]+)', s)
    return float(m.group(1)) if m else None
ratios = []
for k in range(1, 11):
    p, pj, b, bs = pt_ms(f"ratio_pytorch_{k}.txt"), pt_ms(f"ratio_pytorch_jemalloc_{k}.txt"), lb_ms(f"ratio_build_{k}.json"), lb_ms(f"ratio_build-sys_{k}.json")
    if None in (p, b): continue
    ratios.append(p / b)
    print(f"ratio run {k}: pytorch {p:.2f} ms, pytorch+jemalloc {pj}, rmarl {b:.2f}, rmarl glibc {bs}, ratio {p / b:.2f}, jemalloc both {pj / b if pj else float('nan'):.2f}")
if ratios: print(f"ratio median (runs 1-5) {st.median(ratios[:5]):.2f} range {min(ratios[:5]):.2f}-{max(ratios[:5]):.2f}; all {len(ratios)} runs: median {st.median(ratios):.2f}")

# learner_bench's agent-parallel rounds against the sequential 1-thread round (build/).
p = os.path.join(D, "learner_bench_build.txt")
if os.path.exists(p):
    print()
    print("| scenario | algorithm | sequential, 1 thread | parallel, 2 threads | parallel, N threads |")
    print("|---|---|---|---|---|")
    par = {}
    for line in open(p):
        m = re.match(r"(\S+)\s+parallel (\d+)\s+(\S+)\s+update\s+([0-9.]+) ms/round.*\(([0-9.]+)x the sequential 1-thread round, ([0-9.]+) ms\)", line)
        if m:
            sc, n, alg, ms, x, seq = m.groups()
            par.setdefault((sc, alg), {"seq": seq})[int(n)] = (ms, x)
    for (sc, alg), d in par.items():
        n = max(k for k in d if k != "seq")
        print(f"| {sc} | {alg} | {d['seq']} | {d[2][0]} (**{d[2][1]}**) | {d[n][0]} ({d[n][1]}) |")
