#!/usr/bin/env bash
# Static checks of the deployment files (no Docker daemon, no cluster needed):
#   (a) deploy/docker-compose.yml: `docker-compose config` accepts it; services replay, learner
#       and actor-1..N exist; actors have no container_name and no host ports; the --config
#       files it names exist in deploy/configs.
#   (b) deploy/k8s/*.yaml parse; every object has apiVersion, kind, metadata.name; the kinds
#       StatefulSet, Deployment, Service, ConfigMap, ResourceQuota appear; the learner's
#       livenessProbe (and compose's healthcheck) run `rmarlctl health`; --replay/--learner args name a
#       Service of this directory on that port; `kubectl kustomize` renders it (only where
#       kubectl is installed; it is not required).
#   (c) deploy/docker/Dockerfile: at least two stages, every FROM is debian:bookworm, no pip,
#       curl or wget.
#   (d) deploy/k8s/configmap.yaml: each *.textproto entry equals deploy/configs/<same name>,
#       and simple_spread.textproto is there.
#   (e) security: in compose and k8s, both servers run mutual TLS with a tokens file, actors
#       present a certificate and a token, no one has --allow_insecure_remote or
#       --allow_unauthenticated, and every credential path names a file of a secret that
#       service mounts (compose secrets; k8s Secrets from the Kustomization's
#       secretGenerator). Every actor has credentials of its own: no two actor services or
#       workloads mount the same certificate, key or token, none is the shared actor.pem or
#       actor.token, and a k8s actor workload runs one pod. NetworkPolicies: the replay server
#       admits only actors and the learner, the learner only actors and admin pods.
#   (f) deploy/test/compose_hostnet.py (what scripts/compose-test.sh runs): the file it derives
#       validates, every service is on the host network with no ports, listens on 127.0.0.1
#       only, maps replay and learner to 127.0.0.1, and the actors keep distinct credentials.
# Needs the Debian packages docker-compose and python3-yaml (scripts/setup.sh). Exits 1
# naming every check that failed. Usage: tests/deploy/check_deploy.sh (from anywhere).
set -uo pipefail
cd "$(dirname "$0")/../.." || exit 1

COMPOSE_FILE=deploy/docker-compose.yml
K8S_DIR=deploy/k8s
DOCKERFILE=deploy/docker/Dockerfile
# Debian's python3 (with python3-yaml), not whatever python3 comes first on PATH (pyenv).
PYTHON=/usr/bin/python3

failures=()
fail() {
  echo "FAIL: $*" >&2
  failures+=("$1")
}

# ---- Tools. A missing tool is a failure, not a skip. ----
have_compose=1
if ! command -v docker-compose >/dev/null 2>&1; then
  fail "docker-compose: command not found; install it with scripts/setup.sh (Debian package docker-compose)"
  have_compose=0
fi
have_yaml=1
if [[ ! -x $PYTHON ]] || ! "$PYTHON" -c 'import yaml' 2>/dev/null; then
  fail "python3-yaml: $PYTHON cannot import yaml; install it with scripts/setup.sh (Debian package python3-yaml)"
  have_yaml=0
fi

# ---- (a) docker-compose ----
if ((have_compose)); then
  if ! out=$(docker-compose -f "$COMPOSE_FILE" config -q 2>&1); then
    fail "compose: docker-compose -f $COMPOSE_FILE config -q rejected the file: $out"
  else
    services=$(docker-compose -f "$COMPOSE_FILE" config --services 2>&1)
    for s in replay learner actor-1; do
      grep -qx "$s" <<<"$services" || fail "compose: service '$s' missing (services: ${services//$'\n'/ })"
    done
    if ((have_yaml)); then
      # The resolved file (variables substituted, anchors merged), checked in Python.
      if ! msg=$(docker-compose -f "$COMPOSE_FILE" config 2>&1 | "$PYTHON" -c '
import re, sys, yaml
import os
cfg = yaml.safe_load(sys.stdin)
services = cfg.get("services", {})
errors = []
actors = {n: s for n, s in services.items() if re.fullmatch(r"actor-[0-9]+", n)}
if not actors:
    errors.append("no actor-N service")
health = (services.get("learner", {}).get("healthcheck") or {}).get("test") or []
if "rmarlctl" not in health or "health" not in health:
    errors.append("service learner has no healthcheck running `rmarlctl health`")
for name, actor in sorted(actors.items()):
    for key in ("container_name", "ports"):
        if key in actor:
            errors.append("service %s has %s" % (name, key))
for name, svc in sorted(services.items()):
    cmd = svc.get("command") or []
    if isinstance(cmd, str):
        cmd = cmd.split()
    configs = [a.split("=", 1)[1] for a in cmd if a.startswith("--config=")]
    if not configs:
        errors.append("service %s has no --config" % name)
    for c in configs:
        m = re.fullmatch(r"/etc/rmarl/(.+)", c)
        if not m:
            errors.append("service %s: --config=%s is not under /etc/rmarl" % (name, c))
        else:
            try:
                open("deploy/configs/" + m.group(1)).close()
            except OSError:
                errors.append("service %s: --config=%s but deploy/configs/%s does not exist"
                              % (name, c, m.group(1)))
# (e) Security: credential flags name mounted secrets.
top_secrets = cfg.get("secrets") or {}
owner = {}  # A credential file -> the actor service that uses it.
need = {"replay": ["--tls_cert", "--tls_key", "--tls_ca", "--tokens_file"],
        "learner": ["--tls_cert", "--tls_key", "--tls_ca", "--tokens_file", "--token_file"],
        "actor": ["--tls_cert", "--tls_key", "--tls_ca", "--token_file"]}
for name, svc in sorted(services.items()):
    cmd = svc.get("command") or []
    if isinstance(cmd, str):
        cmd = cmd.split()
    health = (svc.get("healthcheck") or {}).get("test") or []
    mounted = {}  # The file name under /run/secrets -> the secret.
    for entry in svc.get("secrets") or []:
        src = entry if isinstance(entry, str) else entry.get("source")
        mounted[src if isinstance(entry, str) else (entry.get("target") or src)] = src
    flags = {}
    for a in list(cmd) + list(health):
        if "=" in str(a):
            k, v = str(a).split("=", 1)
            flags.setdefault(k, v)
            if k in ("--tls_cert", "--tls_key", "--tls_ca", "--tokens_file", "--token_file"):
                m = re.fullmatch(r"/run/secrets/([A-Za-z0-9_.-]+)", v)
                if not m or m.group(1) not in mounted or mounted[m.group(1)] not in top_secrets:
                    errors.append("service %s: %s=%s is not a secret it mounts" % (name, k, v))
                elif name in actors and k != "--tls_ca":
                    f = os.path.basename((top_secrets[mounted[m.group(1)]] or {}).get("file", ""))
                    if f in ("actor.pem", "actor.key", "actor.token"):
                        errors.append("service %s: %s is the shared %s (per-actor credentials)"
                                      % (name, k, f))
                    if f in owner and owner[f] != name:
                        errors.append("services %s and %s both use %s" % (owner[f], name, f))
                    owner[f] = name
    for bad in ("--allow_insecure_remote", "--allow_unauthenticated"):
        if bad in cmd:
            errors.append("service %s runs %s" % (name, bad))
    for k in need.get("actor" if name in actors else name, []):
        if k not in flags:
            errors.append("service %s has no %s (mutual TLS and tokens)" % (name, k))
for sname, spec in sorted(top_secrets.items()):
    f = (spec or {}).get("file", "")
    if "/credentials/" not in f:
        errors.append("secret %s: file %s is not under deploy/credentials" % (sname, f))
print("; ".join(errors))
sys.exit(1 if errors else 0)
'); then
        fail "compose: $msg"
      fi
    fi
  fi
fi

# ---- (b) and (d): Kubernetes manifests and the ConfigMap's copy of the configs ----
if ((have_yaml)); then
  if ! msg=$("$PYTHON" - "$K8S_DIR" <<'PY'
import glob, os, re, sys, yaml

k8s_dir = sys.argv[1]
errors = []
objects = []  # (file, document)
kustomizations = []
files = sorted(glob.glob(os.path.join(k8s_dir, "**", "*.yaml"), recursive=True) +
               glob.glob(os.path.join(k8s_dir, "**", "*.yml"), recursive=True))
if not files:
    errors.append("no YAML files under %s" % k8s_dir)
for path in files:
    try:
        with open(path) as f:
            docs = [d for d in yaml.safe_load_all(f) if d is not None]
    except yaml.YAMLError as e:
        errors.append("%s does not parse: %s" % (path, str(e).replace("\n", " ")))
        continue
    for i, doc in enumerate(docs):
        where = "%s (document %d)" % (path, i + 1)
        if not isinstance(doc, dict):
            errors.append("%s is not a mapping" % where)
            continue
        for key in ("apiVersion", "kind"):
            if not doc.get(key):
                errors.append("%s has no %s" % (where, key))
        if doc.get("kind") == "Kustomization":
            kustomizations.append(doc)
            for res in doc.get("resources", []):
                if not os.path.exists(os.path.join(os.path.dirname(path), res)):
                    errors.append("%s lists %s, which does not exist" % (where, res))
            continue
        if not (doc.get("metadata") or {}).get("name"):
            errors.append("%s has no metadata.name" % where)
        objects.append((path, doc))

kinds = {d.get("kind") for _, d in objects}
for kind in ("StatefulSet", "Deployment", "Service", "ConfigMap", "ResourceQuota", "NetworkPolicy"):
    if kind not in kinds:
        errors.append("no %s under %s" % (kind, k8s_dir))

# The learner's liveness is training health (rmarlctl health), not an open port.
for path, d in objects:
    if d.get("kind") in ("Deployment", "StatefulSet") and d["metadata"]["name"].endswith("learner"):
        for c in d.get("spec", {}).get("template", {}).get("spec", {}).get("containers", []):
            cmd = ((c.get("livenessProbe") or {}).get("exec") or {}).get("command") or []
            if cmd[:2] != ["rmarlctl", "health"]:
                errors.append("%s %s: no livenessProbe running `rmarlctl health`"
                              % (path, d["metadata"]["name"]))

# Every --replay=HOST:PORT / --learner=HOST:PORT must name a Service here with that port.
service_ports = {}
for _, d in objects:
    if d.get("kind") == "Service":
        ports = {p.get("port") for p in (d.get("spec") or {}).get("ports", [])}
        service_ports[d["metadata"]["name"]] = ports
for path, d in objects:
    if d.get("kind") not in ("Deployment", "StatefulSet"):
        continue
    containers = d.get("spec", {}).get("template", {}).get("spec", {}).get("containers", [])
    for c in containers:
        for arg in (c.get("command") or []) + (c.get("args") or []):
            m = re.fullmatch(r"--(replay|learner)=([^:]+):(\d+)", str(arg))
            if m and int(m.group(3)) not in service_ports.get(m.group(2), set()):
                errors.append("%s %s: %s names no Service:port defined in %s"
                              % (path, d["metadata"]["name"], arg, k8s_dir))

# (e) Security: mounted Secrets exist in the secretGenerator and hold every credential file
# the args name; servers run mutual TLS with tokens; actors present certificate and token.
generated = {}
sources = {}  # Secret -> {key: credentials/file}
for k in kustomizations:
    for g in k.get("secretGenerator") or []:
        keys = set()
        for f in g.get("files") or []:
            key, _, src = str(f).partition("=")
            if not src.startswith("credentials/"):
                errors.append("secretGenerator %s: %s is not under credentials/" % (g.get("name"), f))
            keys.add(key)
            sources.setdefault(g.get("name"), {})[key] = src
        generated[g.get("name")] = keys
actor_file_owner = {}
need = {"replay": ["--tls_cert", "--tls_key", "--tls_ca", "--tokens_file"],
        "learner": ["--tls_cert", "--tls_key", "--tls_ca", "--tokens_file", "--token_file"],
        "actor": ["--tls_cert", "--tls_key", "--tls_ca", "--token_file"]}
for path, d in objects:
    if d.get("kind") not in ("Deployment", "StatefulSet"):
        continue
    name = d["metadata"]["name"]
    role = re.sub(r"-[0-9]+$", "", name.replace("rmarl-", ""))
    pod = d.get("spec", {}).get("template", {}).get("spec", {})
    secret_of_volume = {}
    if role == "actor":
        if d.get("kind") != "StatefulSet" or d.get("spec", {}).get("replicas") != 1:
            errors.append("%s %s: an actor workload must be a StatefulSet of 1 replica (its "
                          "credentials are its own)" % (path, name))
    for v in pod.get("volumes") or []:
        if "secret" in v:
            sn = v["secret"].get("secretName")
            if sn not in generated:
                errors.append("%s %s: volume %s mounts Secret %s, which nothing generates"
                              % (path, name, v.get("name"), sn))
            secret_of_volume[v.get("name")] = generated.get(sn, set())
            if role == "actor":
                for key, src in sorted(sources.get(sn, {}).items()):
                    if key == "rmarl_ca":
                        continue
                    if os.path.basename(src) in ("actor.pem", "actor.key", "actor.token"):
                        errors.append("%s %s: Secret %s holds the shared %s" % (path, name, sn, src))
                    if actor_file_owner.setdefault(src, name) != name:
                        errors.append("%s and %s both mount %s" % (actor_file_owner[src], name, src))
    for c in pod.get("containers") or []:
        dirs = {m.get("mountPath"): secret_of_volume[m.get("name")]
                for m in c.get("volumeMounts") or [] if m.get("name") in secret_of_volume}
        probe = ((c.get("livenessProbe") or {}).get("exec") or {}).get("command") or []
        args = [str(a) for a in (c.get("command") or []) + (c.get("args") or []) + probe]
        flags = {}
        for a in args:
            k, _, v = a.partition("=")
            flags.setdefault(k, v)
            if k in ("--tls_cert", "--tls_key", "--tls_ca", "--tokens_file", "--token_file"):
                parent, _, key = v.rpartition("/")
                if key not in dirs.get(parent, set()):
                    errors.append("%s %s: %s=%s is not a file of a mounted Secret" % (path, name, k, v))
        for bad in ("--allow_insecure_remote", "--allow_unauthenticated"):
            if bad in args:
                errors.append("%s %s runs %s" % (path, name, bad))
        for k in need.get(role, []):
            if k not in flags:
                errors.append("%s %s has no %s (mutual TLS and tokens)" % (path, name, k))

def selects(selector, component):
    labels = (selector or {}).get("matchLabels") or {}
    return labels.get("app.kubernetes.io/component") == component
policies = [d for _, d in objects if d.get("kind") == "NetworkPolicy"]
# Per target: who may reach the gRPC port, and who the /metrics port (monitor and admin).
HTTP_PORT = {"replay": 50061, "learner": 50062}
for target, allowed in (("replay", {"actor", "learner"}), ("learner", {"actor", "admin"})):
    mine = [p for p in policies if selects(p.get("spec", {}).get("podSelector"), target)]
    if not mine:
        errors.append("no NetworkPolicy selects the %s pods" % target)
        continue
    for p in mine:
        spec = p.get("spec", {})
        if "Ingress" not in (spec.get("policyTypes") or []):
            errors.append("NetworkPolicy %s does not restrict Ingress" % p["metadata"]["name"])
        for rule in spec.get("ingress") or []:
            peers = rule.get("from")
            ports = {q.get("port") for q in rule.get("ports") or []}
            if ports == {HTTP_PORT[target]}:  # The metrics port: monitor and admin pods only.
                for peer in peers or []:
                    labels = ((peer.get("podSelector") or {}).get("matchLabels") or {})
                    if (labels not in ({"rmarl.io/role": "admin"}, {"rmarl.io/role": "monitor"})
                            or set(peer) - {"podSelector"}):
                        errors.append("NetworkPolicy %s admits %s to the %s's /metrics port "
                                      "(monitor and admin pods only)"
                                      % (p["metadata"]["name"], peer, target))
                if not peers:
                    errors.append("NetworkPolicy %s admits every source" % p["metadata"]["name"])
                continue
            if not peers:
                errors.append("NetworkPolicy %s admits every source" % p["metadata"]["name"])
            for peer in peers or []:
                labels = ((peer.get("podSelector") or {}).get("matchLabels") or {})
                who = labels.get("app.kubernetes.io/component") or (
                    "admin" if labels.get("rmarl.io/role") == "admin" else None)
                if who not in allowed or set(peer) - {"podSelector"}:
                    errors.append("NetworkPolicy %s admits %s (only %s may connect to the %s)"
                                  % (p["metadata"]["name"], peer, sorted(allowed), target))

# (d) The ConfigMap entries are verbatim copies of deploy/configs.
configmaps = [d for _, d in objects if d.get("kind") == "ConfigMap"]
entries = {}
for cm in configmaps:
    entries.update((cm.get("data") or {}))
if "simple_spread.textproto" not in entries:
    errors.append("configmap: no simple_spread.textproto entry")
for key, text in sorted(entries.items()):
    if not key.endswith(".textproto"):
        continue
    source = os.path.join("deploy", "configs", key)
    try:
        with open(source) as f:
            expected = f.read()
    except OSError:
        errors.append("configmap entry %s has no source file %s" % (key, source))
        continue
    if text != expected:
        errors.append("configmap entry %s differs from %s (run deploy/k8s/update-configmap.sh)"
                      % (key, source))

print("; ".join(errors))
sys.exit(1 if errors else 0)
PY
  ); then
    fail "k8s: $msg"
  fi
fi

# Where kubectl happens to be installed (it is not required), kustomize must render the dir,
# with credentials from scripts/make-certs.sh in a scratch copy, into the three Secrets.
if command -v kubectl >/dev/null 2>&1; then
  scratch=$(mktemp -d)
  cp -r "$K8S_DIR" "$scratch/k8s" && rm -rf "$scratch/k8s/credentials"
  n_actors=$(grep -c "^kind: StatefulSet$" "$K8S_DIR/actor.yaml")
  if ! scripts/make-certs.sh "$scratch/k8s/credentials" --actors "$n_actors" >/dev/null 2>&1; then
    fail "k8s: scripts/make-certs.sh failed"
  elif ! out=$(kubectl kustomize "$scratch/k8s" 2>&1); then
    fail "k8s: kubectl kustomize $K8S_DIR failed: $out"
  elif [[ $(grep -c "^kind: Secret$" <<<"$out") -ne $((2 + n_actors)) ]]; then
    fail "k8s: kubectl kustomize rendered $(grep -c "^kind: Secret$" <<<"$out") Secrets, expected $((2 + n_actors))"
  fi
  rm -rf "$scratch"
fi

# ---- (c) Dockerfile ----
if [[ ! -f $DOCKERFILE ]]; then
  fail "dockerfile: $DOCKERFILE does not exist"
else
  mapfile -t froms < <(grep -iE '^[[:space:]]*FROM[[:space:]]' "$DOCKERFILE")
  if ((${#froms[@]} < 2)); then
    fail "dockerfile: ${#froms[@]} FROM line(s) in $DOCKERFILE, a multi-stage build needs at least 2"
  fi
  for line in "${froms[@]}"; do
    image=$(awk '{ for (i = 2; i <= NF; i++) if ($i !~ /^--/) { print $i; exit } }' <<<"$line")
    [[ $image == debian:bookworm* ]] || fail "dockerfile: '$line' is not FROM debian:bookworm"
  done
  if grep -nE '(^|[^[:alnum:]_-])(pip3?|curl|wget)[[:space:]]' "$DOCKERFILE" | grep -v '^[0-9]*:[[:space:]]*#' >/dev/null; then
    fail "dockerfile: uses pip, curl or wget (Debian packages only): $(grep -nE '(^|[^[:alnum:]_-])(pip3?|curl|wget)[[:space:]]' "$DOCKERFILE" | grep -v '^[0-9]*:[[:space:]]*#' | head -1)"
  fi
fi

# ---- (f) the host-network file of scripts/compose-test.sh ----
if ((have_compose && have_yaml)); then
  scratch=$(mktemp -d)
  if ! out=$("$PYTHON" deploy/test/compose_hostnet.py --in "$COMPOSE_FILE" --out "$scratch/c.yml" \
        --image rmarl:check --credentials "$scratch/cred" 2>&1); then
    fail "hostnet: compose_hostnet.py failed: $out"
  elif ! out=$(docker-compose -f "$scratch/c.yml" config -q 2>&1); then
    fail "hostnet: the derived file does not validate: $out"
  elif ! msg=$(docker-compose -f "$scratch/c.yml" config 2>&1 | "$PYTHON" -c '
import sys, yaml
d = yaml.safe_load(sys.stdin)
svc = d["services"]
errs = []
if sorted(svc) != ["actor-1", "actor-2", "learner", "replay"]:
    errs.append(f"services {sorted(svc)}")
tokens = set()
for name, s in svc.items():
    if s.get("network_mode") != "host": errs.append(name + ": network_mode " + str(s.get("network_mode")))
    if s.get("ports"): errs.append(f"{name}: has ports")
    if "build" in s: errs.append(f"{name}: has build")
    if sorted(s.get("extra_hosts", [])) != ["learner:127.0.0.1", "replay:127.0.0.1"]:
        errs.append(name + ": extra_hosts " + str(s.get("extra_hosts")))
    for c in s["command"]:
        if "listen=" in c and "=127.0.0.1:" not in c: errs.append(f"{name}: {c}")
        if c.startswith("--actor_id="): errs.append(f"{name}: {c} (ids follow from tokens)")
    for e in s.get("secrets", []):
        if isinstance(e, dict) and e.get("target") == "rmarl_actor_token": tokens.add(e["source"])
for n, sec in d.get("secrets", {}).items():
    if not sec["file"].startswith(sys.argv[1]): errs.append("secret " + n + ": " + sec["file"])
if len(tokens) != 2: errs.append(f"actor token secrets {sorted(tokens)}")
print("; ".join(errs)); sys.exit(1 if errs else 0)' "$scratch/cred"); then
    fail "hostnet: $msg"
  fi
  rm -rf "$scratch"
fi

if ((${#failures[@]})); then
  echo "check_deploy: ${#failures[@]} check(s) failed: ${failures[*]%%:*}" >&2
  exit 1
fi
echo "check_deploy: OK (compose: replay, learner, actor-N; k8s manifests; Dockerfile; configmap; security, per-actor credentials; host-network derivation)"
