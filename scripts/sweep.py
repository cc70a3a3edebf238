#!/usr/bin/env python3
"""sweep: trains a study from a spec file (JSON), resumable, with progress, and commits the
finished runs' records as they land.

  scripts/sweep.py list SPEC            every run of the spec, and whether it is done
  scripts/sweep.py run SPEC [--jobs N] [--commit] [--only SUBSTRING]
  scripts/sweep.py eval SPEC [--jobs N] [--commit] [--only SUBSTRING]
  scripts/sweep.py binaries SPEC        builds the spec's pinned binaries (scripts/grid-binaries.sh)

A spec names the study's output directory, the commit its binaries are built from, the arms
(each a name and its config overrides), and one or more blocks of cells; a block is
games x lambdas x arms x seeds at one episode budget, in a subdirectory of the output. Runs
land in OUT/[SUBDIR/]runs/<game>/<arm>_lambda<l>_seed<s>/ (what the report generators read).

  {"out": "results/2026-12-25-noise", "commit": "abc123",
   "train_flags": ["--diagnose_every=1000"],            # optional, for every run
   "arms": {"MADDPG": ["algorithm.agents=MADDPG", "algorithm.adversaries=MADDPG"], ...},
   "blocks": [{"subdir": "diagnosis", "games": ["simple_push"], "lambdas": [2],
               "arms": ["MADDPG", "oracle"], "seeds": [501, 502, 503], "episodes": 20000}]}

A run is done when rmarl-train exited 0 and logged its whole budget: DONE then holds its
training seconds. A run stopped midway (a signal, the session's end) has no DONE and is
trained again from scratch by the next `run`. rmarl-train runs inside the run directory with
checkpoint.dir "." so that nothing written names a path of this machine. Binaries come from
$RMARL_BINARIES/<commit> (default ~/.cache/rmarl-binaries), built once per commit by
`binaries`, so that work on main never changes a study midway. --commit commits each finished
run's record (scripts/commit-runs.sh) as it lands.

`eval` plays each finished run against the spec's fixed panel of opponents and writes the
run's eval.json (part of its record):
  "eval": {"episodes": 1000, "seed": 1,
           "panels": {"simple_push": {"2": ["results/2026-12-15-grid/runs/simple_push/MADDPG_lambda2_seed201", ...]}}}
A game with adversaries is played from both sides: the run's agents against each panel run's
adversaries ("agents" side), and each panel run's agents against the run's adversaries
("adversaries" side); a game without them is played by the run alone. Every pairing is
`rmarlctl eval --json` at the run's lambda, run from the repository's root so that the
results name runs by their paths in the tree."""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(msg):
    sys.exit(f"sweep: {msg}")


def load(path):
    try:
        spec = json.load(open(path))
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    for field in ("out", "commit", "arms", "blocks"):
        if field not in spec:
            fail(f"{path}: no field '{field}'")
    if not isinstance(spec["arms"], dict) or not spec["arms"]:
        fail(f"{path}: 'arms' must be an object of arm name -> list of overrides")
    for name, overrides in spec["arms"].items():
        if not isinstance(overrides, list) or not all(isinstance(o, str) and "=" in o
                                                      for o in overrides):
            fail(f"{path}: arms.{name}: must be a list of 'field.path=value' strings")
        if "_lambda" in name or "/" in name:
            fail(f"{path}: arms.{name}: a name may not hold '_lambda' or '/'")
    for k, b in enumerate(spec["blocks"]):
        for field in ("games", "lambdas", "arms", "seeds", "episodes"):
            if field not in b:
                fail(f"{path}: blocks[{k}]: no field '{field}'")
        for a in b["arms"]:
            if a not in spec["arms"]:
                fail(f"{path}: blocks[{k}].arms: '{a}' is not in 'arms'")
        if not isinstance(b["episodes"], int) or b["episodes"] < 1:
            fail(f"{path}: blocks[{k}].episodes: must be a positive integer")
    return spec


def runs_of(spec):
    """Every run: (directory, overrides, episodes), in the spec's order."""
    out = []
    for b in spec["blocks"]:
        base = os.path.join(spec["out"], b["subdir"]) if b.get("subdir") else spec["out"]
        for game in b["games"]:
            for lam in b["lambdas"]:
                for arm in b["arms"]:
                    for seed in b["seeds"]:
                        d = os.path.join(base, "runs", game, f"{arm}_lambda{lam:g}_seed{seed}")
                        sets = [f"env.scenario={game}", f"env.reward_uncertainty.lambda={lam:g}",
                                f"seed={seed}"] + spec["arms"][arm] + b.get("overrides", [])
                        out.append((d, sets, b["episodes"]))
    return out


def binaries_dir(spec):
    base = os.environ.get("RMARL_BINARIES", os.path.expanduser("~/.cache/rmarl-binaries"))
    return os.path.join(base, spec["commit"])


def train(binary, run, flags):
    d, sets, episodes = run
    os.makedirs(d, exist_ok=True)
    if episodes * 25 < 51200:  # Learning must start within a small run.
        sets = sets + ["replay.rate_limiter.min_size_to_sample=1024",
                       "algorithm.learning_starts=1024"]
    log_every = 1000 if episodes >= 10000 else max(1, episodes // 10)
    cmd = [binary, "--set=" + ",".join(["checkpoint.dir=."] + sets), f"--episodes={episodes}",
           f"--log_every={log_every}", f"--checkpoint_every={episodes}", "--run_dir=."] + flags
    start = time.time()
    with open(os.path.join(d, "train.log"), "w") as log:
        rc = subprocess.run(cmd, cwd=d, stderr=log, stdout=log).returncode
    text = open(os.path.join(d, "train.log")).read()
    if rc != 0 or f"done: {episodes} episodes," not in text:
        return False, time.time() - start
    with open(os.path.join(d, "DONE.tmp"), "w") as f:
        f.write(f"{int(time.time() - start)}\n")
    os.replace(os.path.join(d, "DONE.tmp"), os.path.join(d, "DONE"))
    return True, time.time() - start


def has_adversaries(run_dir):
    """Whether the run's game has adversaries (its policy export's header says)."""
    sys.path.insert(0, os.path.join(ROOT, "scripts/lib"))
    import policy_header
    return any(a["adversary"] for a in policy_header.read_header(
        os.path.join(run_dir, "policy.rmpol"))["agents"])


def evaluate(spec, runs, rmarlctl, a):
    ev = spec.get("eval")
    if not ev:
        fail("the spec has no 'eval'")
    episodes, seed = int(ev.get("episodes", 1000)), int(ev.get("seed", 1))
    pending = []
    for d, sets, _ in runs:
        if not os.path.exists(os.path.join(d, "DONE")) or os.path.exists(os.path.join(d, "eval.json")):
            continue
        game = next(x.split("=", 1)[1] for x in sets if x.startswith("env.scenario="))
        lam = next(x.split("=", 1)[1] for x in sets if x.startswith("env.reward_uncertainty.lambda="))
        if has_adversaries(d):
            panel = ev.get("panels", {}).get(game, {}).get(lam)
            if not panel:
                fail(f"eval.panels.{game}.{lam}: no panel for {d}")
            for p in panel:
                if not os.path.exists(os.path.join(p, "policy.rmpol")):
                    fail(f"eval.panels.{game}.{lam}: {p} has no policy.rmpol")
            pairs = [("agents", p, d, p) for p in panel] + [("adversaries", p, p, d) for p in panel]
        else:
            pairs = [("self", d, d, d)]
        pending.append((d, lam, pairs))
    print(f"sweep: {len(pending)} runs to evaluate, {episodes} episodes a pairing", flush=True)
    lock = threading.Lock()
    count = [0]

    def one(item):
        d, lam, pairs = item
        out = []
        for side, opponent, agents, adversaries in pairs:
            r = subprocess.run([rmarlctl, "eval", f"--agents={agents}", f"--adversaries={adversaries}",
                                f"--lambda={lam}", f"--episodes={episodes}", f"--seed={seed}",
                                "--json", "--progress=false"], capture_output=True, text=True)
            if r.returncode != 0:
                return d, f"rmarlctl eval {agents} vs {adversaries}: {r.stderr.strip()}"
            out.append({"side": side, "opponent": opponent, "result": json.loads(r.stdout)})
        path = os.path.join(d, "eval.json")
        with open(path + ".tmp", "w") as f:
            json.dump({"episodes": episodes, "seed": seed, "pairings": out}, f, indent=1)
            f.write("\n")
        os.replace(path + ".tmp", path)
        return d, None

    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for d, err in pool.map(one, pending):
            with lock:
                count[0] += 1
                if err:
                    print(f"sweep: eval FAILED {d}: {err}", file=sys.stderr, flush=True)
                else:
                    print(f"sweep: [{count[0]}/{len(pending)}] evaluated {d}", flush=True)
    if a.commit:
        subprocess.run([os.path.join(ROOT, "scripts/commit-runs.sh"), spec["out"],
                        f"Evaluations of {spec['out']}"], check=False,
                       env=dict(os.environ, RMARLCTL=rmarlctl))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("verb", choices=["list", "run", "eval", "binaries"])
    p.add_argument("spec")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--commit", action="store_true")
    p.add_argument("--only", default="")
    a = p.parse_args()
    if a.jobs < 1:
        fail("--jobs: must be >= 1")
    os.chdir(ROOT)
    spec = load(a.spec)
    runs = [r for r in runs_of(spec) if a.only in r[0]]
    done = lambda r: os.path.exists(os.path.join(r[0], "DONE"))
    if a.verb == "list":
        for r in runs:
            print(f"{'done' if done(r) else 'to train'} {r[0]} ({r[2]} episodes)")
        print(f"sweep: {sum(map(done, runs))}/{len(runs)} done")
        return
    bdir = binaries_dir(spec)
    if a.verb == "binaries" or not os.path.exists(os.path.join(bdir, "build/learner/rmarl-train")):
        subprocess.run([os.path.join(ROOT, "scripts/grid-binaries.sh"), spec["commit"], bdir,
                        str(a.jobs)], check=True, stdout=subprocess.DEVNULL)
        if a.verb == "binaries":
            print(os.path.join(bdir, "build"))
            return
    if a.verb == "eval":
        evaluate(spec, runs, os.path.join(bdir, "build/tools/rmarlctl"), a)
        return
    binary = os.path.join(bdir, "build/learner/rmarl-train")
    pending = [r for r in runs if not done(r)]
    total, finished = len(runs), len(runs) - len(pending)
    print(f"sweep: {total} runs, {finished} done, {len(pending)} to train, {a.jobs} at a time, "
          f"binaries of {spec['commit'][:12]}", flush=True)
    lock = threading.Lock()
    failed = []

    def one(run):
        nonlocal finished
        ok, seconds = train(binary, run, spec.get("train_flags", []))
        with lock:
            if ok:
                finished += 1
                print(f"sweep: [{finished}/{total}] {run[0]} in {seconds:.0f} s "
                      f"({time.strftime('%H:%M:%S')})", flush=True)
                if a.commit:
                    subprocess.run([os.path.join(ROOT, "scripts/commit-runs.sh"), spec["out"],
                                    f"Results: {os.path.relpath(run[0], spec['out'])} of "
                                    f"{spec['out']}"],
                                   env=dict(os.environ, RMARLCTL=os.path.join(
                                       bdir, "build/tools/rmarlctl")), check=False)
            else:
                failed.append(run[0])
                print(f"sweep: FAILED {run[0]}: see its train.log", file=sys.stderr, flush=True)

    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        list(pool.map(one, pending))
    if failed:
        fail(f"{len(failed)} runs failed")
    print(f"sweep: all {total} runs done")


if __name__ == "__main__":
    main()
