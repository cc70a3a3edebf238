#!/usr/bin/env python3
"""Fails on an #include that runs against the layering of README.md's layout table.

Every source file belongs to a layer (by folder; the replay core by file name). A layer may
include its own headers and those of the layers it depends on, nothing above. Third-party
headers are checked too where a layer promises not to use them (LibTorch, gRPC). Comments and
code must not point at files outside the repository.

  scripts/check-layering.py [--root DIR]    # exit 0: clean, 1: violations (listed), 2: usage
"""
import argparse
import os
import re
import sys

# layer -> the project layers its files may include ("proto" is the generated rmarl/v1/*).
ALLOWED = {
    "base": {"base"},
    "envs": {"envs", "base"},
    "codec": {"codec", "base", "proto"},
    "config": {"config", "base", "proto", "envs", "codec"},
    "rpc": {"rpc", "base", "proto", "obs"},
    "obs": {"obs", "base", "proto"},
    "replay_core": {"replay_core", "base", "codec", "proto"},
    "replay": {"replay", "replay_core", "base", "codec", "proto", "rpc", "config", "obs"},
    "models": {"models", "base", "proto", "codec"},
    "tabular": {"tabular", "base", "proto"},
    "learner": {"learner", "models", "replay", "replay_core", "rpc", "config", "codec", "base",
                "proto", "envs", "obs"},
    "actor": {"actor", "models", "replay", "replay_core", "rpc", "config", "codec", "base",
              "proto", "envs", "obs"},
}
# Layers that must not see LibTorch or gRPC headers.
NO_TORCH = {"base", "envs", "codec", "config", "rpc", "replay_core", "replay", "tabular", "obs"}
NO_GRPC = {"base", "envs", "codec", "config", "replay_core", "models", "tabular", "obs"}
REPLAY_CORE = {"table", "sampler", "rate_limiter", "checkpoint", "batch_prefetcher"}
SOURCE = re.compile(r"\.(cc|h)$")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
OUTSIDE = re.compile(r"\.\./shared\b|\bshared/(?:algorithms|DESIGN|STYLE|mpe|paper|peer)")


def layer_of(path):
    parts = path.split("/")
    top = parts[0]
    if top == "replay":
        stem = os.path.splitext(parts[-1])[0]
        return "replay_core" if stem in REPLAY_CORE else "replay"
    return top if top in ALLOWED else None


def layer_of_include(inc):
    if inc.startswith("rmarl/v1/"):
        return "proto"
    return layer_of(inc) if "/" in inc else None


def check(root):
    problems = []
    for dirpath, dirnames, filenames in os.walk(root):
        rel_dir = os.path.relpath(dirpath, root)
        dirnames[:] = [d for d in dirnames
                       if not d.startswith(".") and not d.startswith("build") and d != "results"]
        for name in filenames:
            rel = os.path.normpath(os.path.join(rel_dir, name))
            if not SOURCE.search(name) and not name.endswith((".sh", ".py", ".txt", ".proto")):
                continue
            with open(os.path.join(dirpath, name), encoding="utf-8", errors="replace") as f:
                lines = f.read().splitlines()
            if rel != "scripts/check-layering.py":
                for n, line in enumerate(lines, 1):
                    if OUTSIDE.search(line):
                        problems.append(f"{rel}:{n}: points outside the repository: {line.strip()}")
            if not SOURCE.search(name):
                continue
            layer = layer_of(rel)
            if layer is None:
                continue  # tools/, bench/, tests/: may use any layer.
            for n, line in enumerate(lines, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                inc = m.group(2)
                if m.group(1) == "<" or not "/" in inc:
                    if layer in NO_TORCH and re.match(r"(torch|ATen|c10)/", inc):
                        problems.append(f"{rel}:{n}: {layer} must not include LibTorch: {inc}")
                    continue
                if layer in NO_TORCH and re.match(r"(torch|ATen|c10)/", inc):
                    problems.append(f"{rel}:{n}: {layer} must not include LibTorch: {inc}")
                if layer in NO_GRPC and re.match(r"grpcpp?/", inc):
                    problems.append(f"{rel}:{n}: {layer} must not include gRPC: {inc}")
                if layer in NO_GRPC and inc.endswith(".grpc.pb.h"):
                    problems.append(f"{rel}:{n}: {layer} must not include gRPC stubs: {inc}")
                target = layer_of_include(inc)
                if target is None:
                    continue
                if target not in ALLOWED[layer]:
                    problems.append(f"{rel}:{n}: {layer} may not include {target}: {inc}")
    return problems


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."))
    root = os.path.abspath(p.parse_args().root)
    problems = check(root)
    for line in problems:
        print(line)
    print(f"check-layering: {len(problems)} violation(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
