#!/usr/bin/env python3
"""CPU cost of serving /metrics and the dashboard, measured in CPU seconds, not updates/s.

Starts a replay server, a learner (plaintext, loopback) and one actor that runs
--actor_steps env steps and exits, so that the status holds teams, an actor and losses. Once
the learner's updates stop (the rate limiter holds it without new data) it is idle, and its
CPU time (utime + stime from /proc/PID/stat) is what the HTTP side costs:

  idle_cpu_per_s     the learner's CPU per second with --http_listen on and no scrape (the
                     dashboard's history thread: one status every 2 s, with a replay Info call)
  cpu_per_scrape_s   CPU per scrape round (GET /metrics, and /api/status?after=N as the
                     dashboard refreshes), from N rounds back to back, less the idle CPU
                     over the same wall time
  cpu_per_full_status_s  one full /api/status (a page's first load: all the history)
  cost_at_1hz        cpu_per_scrape_s * 1 + idle_cpu_per_s: the fraction of one core that one
                     scrape round a second costs. The learner's update loop runs on one core
                     (learner.threads 1), so this bounds the share of its time the HTTP side
                     can take (less still on a machine with a core to spare).

  bench/scrape_cost.py [--build build] [--rounds 2000] [--idle_s 20] [--actor_steps 40000]
                       [--json FILE]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import urllib.request

CLK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / CLK  # utime, stime (fields 14, 15)


def wait_file(path, proc, what, timeout=60):
    end = time.time() + timeout
    while time.time() < end:
        if os.path.exists(path) and open(path).read().strip():
            return int(open(path).read())
        if proc.poll() is not None:
            sys.exit(f"scrape_cost: {what} exited at start")
        time.sleep(0.1)
    sys.exit(f"scrape_cost: {what} did not start within {timeout} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--rounds", type=int, default=2000)
    ap.add_argument("--idle_s", type=float, default=20.0)
    ap.add_argument("--actor_steps", type=int, default=40000)
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="rmarl_scrape_cost.")
    common = ["--log_level=warn", "--set=learner.max_env_steps=1000000000"]
    replay = subprocess.Popen([f"{a.build}/replay/rmarl-replay", *common, "--listen=127.0.0.1:0",
                               f"--port_file={tmp}/replay.port"], stderr=open(f"{tmp}/replay.log", "w"))
    procs = [replay]
    try:
        rport = wait_file(f"{tmp}/replay.port", replay, "rmarl-replay")
        learner = subprocess.Popen(
            [f"{a.build}/learner/rmarl-learner", *common, "--listen=127.0.0.1:0",
             f"--port_file={tmp}/learner.port", f"--replay=127.0.0.1:{rport}",
             f"--run_dir={tmp}/run", "--http_listen=127.0.0.1:0",
             f"--http_port_file={tmp}/learner.http_port"], stderr=open(f"{tmp}/learner.log", "w"))
        procs.append(learner)
        hport = wait_file(f"{tmp}/learner.http_port", learner, "rmarl-learner")
        base = f"http://127.0.0.1:{hport}"
        get = lambda path: urllib.request.urlopen(base + path, timeout=10).read()
        lport = int(open(f"{tmp}/learner.port").read())
        actor = subprocess.Popen(
            [f"{a.build}/actor/rmarl-actor", *common, f"--replay=127.0.0.1:{rport}",
             f"--learner=127.0.0.1:{lport}", "--actor_id=1", "--envs=16",
             f"--max_env_steps={a.actor_steps}"], stderr=open(f"{tmp}/actor.log", "w"))
        procs.append(actor)
        if actor.wait(timeout=600) != 0:
            sys.exit("scrape_cost: the actor failed; see " + tmp)
        status = lambda: json.loads(get("/api/status"))
        last = -1
        for _ in range(60):  # Until updates stop (bounded: 2 min).
            time.sleep(2)
            u = status()["status"]["updates"]
            if u == last:
                break
            last = u
        full = status()
        if not full["status"]["losses"] or not full["status"]["teams"]:
            sys.exit("scrape_cost: the status holds no losses or teams; see " + tmp)
        history_points = len(full["history"])
        c0, t0 = cpu_seconds(learner.pid), time.monotonic()
        time.sleep(a.idle_s)
        idle = (cpu_seconds(learner.pid) - c0) / (time.monotonic() - t0)
        after = status()["history_next"]
        sizes = (len(get("/metrics")), len(get(f"/api/status?after={after}")), len(get("/api/status")))
        def measure(paths, rounds):
            c0, t0 = cpu_seconds(learner.pid), time.monotonic()
            for _ in range(rounds):
                for p in paths:
                    get(p)
            wall = time.monotonic() - t0
            cpu = cpu_seconds(learner.pid) - c0
            return wall, cpu, max(0.0, cpu - idle * wall) / rounds
        wall, cpu, per = measure(["/metrics", f"/api/status?after={after}"], a.rounds)
        _, _, per_full = measure(["/api/status"], max(1, a.rounds // 4))
        r = {"rounds": a.rounds, "wall_s": round(wall, 3), "learner_cpu_s": round(cpu, 3),
             "idle_cpu_per_s": round(idle, 6), "cpu_per_scrape_s": round(per, 7),
             "cpu_per_full_status_s": round(per_full, 7),
             "cost_at_1hz": round(per + idle, 6), "metrics_bytes": sizes[0],
             "api_status_incremental_bytes": sizes[1], "api_status_full_bytes": sizes[2],
             "history_points": history_points, "learner_updates": full["status"]["updates"]}
        print(json.dumps(r))
        if a.json:
            open(a.json, "w").write(json.dumps(r, indent=2) + "\n")
    finally:
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == "__main__":
    main()
