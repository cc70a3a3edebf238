#!/usr/bin/env python3
"""Slims the committed runs under results/ to their records (issue 39, item 1), once: each
finished run (its DONE file) keeps config.textproto, DONE, metrics.csv and policy.rmpol.

For each run: with an algorithm.ckpt, `rmarlctl policy --from_checkpoint` writes policy.rmpol
from its actors (and checks it back bit for bit), recording the env steps of metrics.csv's last
row; the config's learner.max_env_steps is set to what really ran (metrics.csv's last episode
count times env.episode_limit: rmarl-train's --episodes was not folded into the config before);
then algorithm.ckpt, metrics.jsonl, the TensorBoard event files and train.log are removed.
Prints one line per change.  usage: scripts/migrate_records.py RMARLCTL [RESULTS_DIR]"""
import csv
import glob
import os
import re
import subprocess
import sys

DROP = ("algorithm.ckpt", "metrics.jsonl", "train.log")


def last_row(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    return rows[-1]


def main():
    rmarlctl = sys.argv[1]
    root = sys.argv[2] if len(sys.argv) > 2 else "results"
    runs = sorted(os.path.dirname(p) for p in glob.glob(f"{root}/**/runs/*/*/DONE", recursive=True))
    converted = folded = removed = 0
    for run in runs:
        row = last_row(f"{run}/metrics.csv")
        if os.path.exists(f"{run}/algorithm.ckpt") and not os.path.exists(f"{run}/policy.rmpol"):
            subprocess.run([rmarlctl, "policy", f"--run_dir={run}", "--from_checkpoint",
                            f"--env_steps={int(float(row['env_steps']))}", "--json"],
                           check=True, stdout=subprocess.DEVNULL)
            converted += 1
        config_path = f"{run}/config.textproto"
        text = open(config_path).read()
        limit = int(re.search(r"episode_limit: (\d+)", text).group(1))
        ran = int(float(row["episodes"])) * limit
        m = re.search(r"(\n  max_env_steps: )(\d+)", text)
        if m is None:
            raise SystemExit(f"{config_path}: no learner.max_env_steps")
        if int(m.group(2)) != ran:
            text = text[:m.start(2)] + str(ran) + text[m.end(2):]
            with open(config_path + ".tmp", "w") as f:
                f.write(text)
            os.replace(config_path + ".tmp", config_path)
            print(f"{run}: learner.max_env_steps {m.group(2)} -> {ran} "
                  f"({int(float(row['episodes']))} episodes ran)")
            folded += 1
        for name in os.listdir(run):
            if name in DROP or name.startswith("events.out.tfevents."):
                os.remove(f"{run}/{name}")
                removed += 1
    print(f"migrate_records: {len(runs)} runs, {converted} policy exports written, "
          f"{folded} configs given the episodes they ran, {removed} files removed")


if __name__ == "__main__":
    main()
