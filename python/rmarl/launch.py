"""What scripts/launch-local.sh --python_env=MODULE:FUNCTION runs (Debian's python3, with
BUILD/python and the current directory on PYTHONPATH):

  python3 -m rmarl.launch describe MODULE:FUNCTION NAME
      prints the env.external config block of the game FUNCTION() builds, named NAME;
  python3 -m rmarl.launch actor MODULE:FUNCTION --config FILE [--set a=b,...] --replay ADDR
                          --learner ADDR --actor_id I [--envs K] [--max_env_steps N]
      runs one rmarl.Actor on K such games until SIGTERM (then flushes and exits 0).
"""
import argparse
import importlib
import signal
import sys
from typing import Any, Callable

from .actor import Actor, external_config


def load_env_fn(spec: str) -> Callable[[], Any]:
    module, sep, function = spec.partition(":")
    if not sep or not module or not function:
        raise SystemExit(f"--python_env: '{spec}' is not MODULE:FUNCTION")
    try:
        fn = getattr(importlib.import_module(module), function)
    except (ImportError, AttributeError) as e:
        raise SystemExit(f"--python_env: cannot load {spec}: {e}")
    if not callable(fn):
        raise SystemExit(f"--python_env: {spec} is not callable")
    return fn


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m rmarl.launch")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("describe")
    d.add_argument("env")
    d.add_argument("name")
    a = sub.add_parser("actor")
    a.add_argument("env")
    a.add_argument("--config", required=True)
    a.add_argument("--set", default="")
    a.add_argument("--replay", required=True)
    a.add_argument("--learner", required=True)
    a.add_argument("--actor_id", type=int, default=0)  # 0: the token's, else the host's.
    a.add_argument("--envs", type=int, default=0)
    a.add_argument("--max_env_steps", type=int, default=0)
    args = p.parse_args(argv)
    env_fn = load_env_fn(args.env)
    if args.command == "describe":
        sys.stdout.write(external_config(env_fn, args.name))
        return 0
    # While it runs, SIGTERM and Ctrl-C stop the actor after a flush (rmarl.Actor.run).
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    actor = Actor(env_fn, config_path=args.config,
                  overrides=[o for o in args.set.split(",") if o], actor_id=args.actor_id,
                  num_envs=args.envs, replay=args.replay, learner=args.learner)
    try:
        result = actor.run(max_env_steps=args.max_env_steps)
    except KeyboardInterrupt:
        print("rmarl actor: stopped", file=sys.stderr)
        return 0
    print(f"rmarl actor: {result}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
