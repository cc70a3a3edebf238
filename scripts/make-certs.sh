#!/usr/bin/env bash
# Writes the credentials of a cluster into DIR (openssl; mode 0600 for secrets):
#   ca.pem, ca.key                 the cluster CA (P-256, --days days)
#   replay.pem/.key, learner.pem/.key
#                                  server certificates (CN replay / learner), their SANs the
#                                  compose and k8s service names (replay, rmarl-replay, ...),
#                                  localhost, 127.0.0.1 and --hosts
#   actor-1.pem/.key ... actor-N.pem/.key
#                                  one client certificate per actor (CN actor-i): the servers
#                                  take its writes only under the id of that name, whatever
#                                  token it also holds
#   admin.pem/.key, monitor.pem/.key
#                                  client certificates (CN admin / monitor; the learner's own
#                                  certificate is its client certificate to the replay server)
#   actor-1.token ... actor-N.token, learner.token, admin.token, monitor.token
#                                  bearer tokens role.name.secret, one per holder: an actor
#                                  with its own token may write only under its own id; monitor
#                                  may only read (/metrics, /api/status, the dashboard,
#                                  GetStatus): what Prometheus and browsers should hold
#   tokens.txt                     what the servers accept: "role name sha256" lines (digests
#                                  only: the file reveals no token)
#   With --shared_actor_token also actor.pem/.key (CN actor) and actor.token, shared by
#   replicas that cannot get credentials each (compose --scale, a k8s Deployment). WEAKER: they
#   prove the role only, so any holder may write under any actor id. Off by default; without
#   the flag an earlier actor.token is left out of tokens.txt (the servers refuse it).
#
#   scripts/make-certs.sh DIR [--actors N] [--days D] [--hosts "name ..."]
#                             [--shared_actor_token] [--force]
#
# Files that exist are kept (a resumed run keeps its credentials), except with --force. Run it
# again with a larger --actors to add tokens. Exit 2 on bad arguments, 1 if openssl fails.
set -euo pipefail
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
DIR="" ACTORS=8 DAYS=365 HOSTS="" FORCE=0 SHARED=0
while (($#)); do
  case "$1" in
    --actors) ACTORS=$2; shift 2 ;;
    --actors=*) ACTORS=${1#*=}; shift ;;
    --days) DAYS=$2; shift 2 ;;
    --days=*) DAYS=${1#*=}; shift ;;
    --hosts) HOSTS=$2; shift 2 ;;
    --hosts=*) HOSTS=${1#*=}; shift ;;
    --force) FORCE=1; shift ;;
    --shared_actor_token) SHARED=1; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make-certs: unknown flag '$1'" >&2; usage >&2; exit 2 ;;
    *) [[ -z $DIR ]] || { echo "make-certs: one DIR only" >&2; exit 2; }; DIR=$1; shift ;;
  esac
done
[[ -n $DIR ]] || { echo "make-certs: DIR is required" >&2; usage >&2; exit 2; }
[[ $ACTORS =~ ^[1-9][0-9]{0,3}$ ]] || { echo "make-certs: --actors must be 1..9999, got '$ACTORS'" >&2; exit 2; }
[[ $DAYS =~ ^[1-9][0-9]{0,4}$ ]] || { echo "make-certs: --days must be a positive integer, got '$DAYS'" >&2; exit 2; }
for h in $HOSTS; do
  [[ $h =~ ^[A-Za-z0-9.-]+$ ]] || { echo "make-certs: --hosts: '$h' is not a host name or IPv4 address" >&2; exit 2; }
done
command -v openssl >/dev/null || { echo "make-certs: openssl not found (apt-get install openssl)" >&2; exit 1; }
mkdir -p "$DIR"
umask 077
cd "$DIR"
((FORCE)) && rm -f ca.pem ca.key ./*.pem ./*.key ./*.token tokens.txt ./*.srl

have() { [[ -s $1 ]]; }

if ! have ca.pem || ! have ca.key; then
  openssl ecparam -name prime256v1 -genkey -noout -out ca.key 2>/dev/null
  openssl req -x509 -new -key ca.key -sha256 -days "$DAYS" -subj "/CN=rmarl cluster CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -out ca.pem 2>/dev/null
fi

# leaf NAME CN SAN_LIST
leaf() {
  local name=$1 cn=$2 san=$3
  have "$name.pem" && have "$name.key" && return 0
  openssl ecparam -name prime256v1 -genkey -noout -out "$name.key" 2>/dev/null
  openssl req -new -key "$name.key" -subj "/CN=$cn" -out "$name.csr" 2>/dev/null
  printf '%s\n' "basicConstraints=critical,CA:FALSE" \
    "keyUsage=critical,digitalSignature,keyAgreement" \
    "extendedKeyUsage=serverAuth,clientAuth" ${san:+"subjectAltName=$san"} > "$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 \
    -days "$DAYS" -extfile "$name.ext" -out "$name.pem" 2>/dev/null
  rm -f "$name.csr" "$name.ext"
}

# Server names: compose services (replay, learner), k8s Services (rmarl-replay,
# rmarl-learner: the names clients in the same namespace use), loopback, and --hosts (add
# rmarl-replay.NAMESPACE.svc and the like there when clients use qualified names).
server_san() {
  local svc=$1
  local san="DNS:$svc,DNS:rmarl-$svc,DNS:localhost,IP:127.0.0.1"
  for h in $HOSTS; do
    if [[ $h =~ ^[0-9.]+$ ]]; then san="$san,IP:$h"; else san="$san,DNS:$h"; fi
  done
  echo "$san"
}
leaf replay replay "$(server_san replay)"
leaf learner learner "$(server_san learner)"
leaf admin admin ""
leaf monitor monitor ""
for i in $(seq 1 "$ACTORS"); do leaf "actor-$i" "actor-$i" ""; done
((SHARED)) && leaf actor actor ""

token() {  # FILE ROLE NAME
  have "$1" || printf '%s.%s.%s\n' "$2" "$3" "$(openssl rand -hex 32)" > "$1"
}
token learner.token learner learner
token admin.token admin admin
token monitor.token monitor monitor
((SHARED)) && token actor.token actor actor   # Shared by replicas: role only (weaker).
for i in $(seq 1 "$ACTORS"); do token "actor-$i.token" actor "actor-$i"; done

accepted=(learner.token admin.token monitor.token)
((SHARED)) && accepted+=(actor.token)
{
  echo "# role name sha256(token): written by scripts/make-certs.sh"
  for f in "${accepted[@]}" actor-*.token; do
    t=$(tr -d '\n' < "$f")
    IFS=. read -r role name _ <<< "$t"
    echo "$role $name $(printf '%s' "$t" | sha256sum | cut -d' ' -f1)"
  done
} > tokens.txt.tmp
mv tokens.txt.tmp tokens.txt
chmod 0644 ca.pem ./*.pem tokens.txt
echo "make-certs: CA, certificates and $(ls actor-*.token | wc -l) per-actor credentials in $PWD$( ((SHARED)) && echo ' (and the shared actor token: role only)')"
