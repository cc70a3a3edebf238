#!/usr/bin/env python3
"""Derives a host-network compose file from deploy/docker-compose.yml, for scripts/compose-test.sh.

The test must keep every packet on loopback and create no bridge network, so every service
gets network_mode: host, and:
  - every 0.0.0.0 listen address in a command becomes 127.0.0.1 (the host's interfaces are
    not the compose network: nothing may listen beyond loopback);
  - `ports` is dropped (Compose refuses ports with the host network; the services bind the
    same ports on the host's interfaces instead, which the test's dockerd keeps on this host);
  - extra_hosts maps the service names (replay, learner) to 127.0.0.1, so the shipped
    commands (--replay=replay:50051) work unchanged and TLS still checks those names;
  - `build` is dropped and `image` set to --image (the test builds the image itself);
  - the actor services (actor-1..N, each with its own credentials) are kept as they are:
    their ids follow from their tokens' names, so the shared host name does not matter;
  - relative paths (secrets, the configs mount) become absolute, against the shipped file's
    directory, or --credentials for the secrets and --configs for the configs mount.
Everything else (commands, secrets, named volumes, restart policy, init, healthcheck, stop
grace period) is kept as shipped: that is what the test checks.

  compose_hostnet.py --in deploy/docker-compose.yml --out FILE --image TAG
                     [--credentials DIR] [--configs DIR]
"""
import argparse
import copy
import os
import re
import sys

import yaml


class NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--in", dest="src", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--credentials", default="")
    ap.add_argument("--configs", default="")
    a = ap.parse_args()
    base = os.path.dirname(os.path.abspath(a.src))
    doc = yaml.safe_load(open(a.src))
    services = doc.get("services")
    if (not isinstance(services, dict) or not {"replay", "learner"} <= set(services)
            or not any(re.fullmatch(r"actor-[0-9]+", n) for n in services)):
        sys.exit(f"compose_hostnet: {a.src}: services replay, learner and actor-N are expected")

    def absolute(path):
        return path if os.path.isabs(path) else os.path.normpath(os.path.join(base, path))

    for name, secret in (doc.get("secrets") or {}).items():
        f = secret.get("file")
        if f is None:
            sys.exit(f"compose_hostnet: secret {name} has no file")
        secret["file"] = (os.path.join(os.path.abspath(a.credentials), os.path.basename(f))
                          if a.credentials else absolute(f))
    hosts = ["replay:127.0.0.1", "learner:127.0.0.1"]
    out = {}
    for name, svc in services.items():
        svc = copy.deepcopy(svc)
        svc.pop("ports", None)
        svc.pop("build", None)
        svc.pop("networks", None)
        svc["image"] = a.image
        svc["network_mode"] = "host"
        svc["extra_hosts"] = list(hosts)
        svc["command"] = [c.replace("=0.0.0.0:", "=127.0.0.1:") if isinstance(c, str) else c
                          for c in svc.get("command", [])]
        vols = []
        for v in svc.get("volumes", []):
            if isinstance(v, str) and v.startswith("."):
                src, rest = v.split(":", 1)
                if a.configs and rest.startswith("/etc/rmarl"):
                    src = os.path.abspath(a.configs)
                v = f"{absolute(src)}:{rest}"
            vols.append(v)
        if vols:
            svc["volumes"] = vols
        out[name] = svc
    doc["services"] = out
    # The shared x- anchors were expanded by the loader; drop the extension keys.
    for k in [k for k in doc if isinstance(k, str) and k.startswith("x-")]:
        del doc[k]
    with open(a.out, "w") as f:
        f.write(f"# Derived from {os.path.abspath(a.src)} by deploy/test/compose_hostnet.py.\n")
        yaml.dump(doc, f, Dumper=NoAliases, sort_keys=False)


if __name__ == "__main__":
    main()
