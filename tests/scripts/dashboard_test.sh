#!/usr/bin/env bash
# A real browser (Debian's chromium, headless) loads the learner's dashboard from a running
# tiny cluster: Chart.js must load from the learner (offline: Debian's libjs-chart.js), and
# after the page's refreshes every chart must hold data points (the page writes each chart's
# point count, read from the Chart objects, into <body data-points>). Saves a screenshot to
# $BUILD/test-artifacts/dashboard.png. The cluster runs with mutual TLS and tokens, and the
# page reads with the read-only monitor token. Loopback only, bounded, its own temp dir.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=$(cd "${BUILD_DIR:-build}" && pwd)
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
[[ -x $CHROMIUM ]] || { echo "dashboard_test: $CHROMIUM missing (scripts/setup.sh installs Debian's chromium)" >&2; exit 1; }
source tests/scripts/tiny_cluster.sh
T=$(mktemp -d /tmp/rmarl_dashboard_test.XXXXXX)
cleanup() {
  stop_tiny_cluster
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "dashboard_test: $*" >&2; tail -n 20 "$T/out.txt" >&2 2>/dev/null || true; exit 1; }

# As deployed: mutual TLS and tokens (launch-local's default); the page gets the read-only
# monitor token, the one endpoints.json names.
start_tiny_cluster "$T/run" "$T/out.txt" || fail "the cluster did not start"
read -r URL TOKEN_FILE < <(python3 -c 'import json,sys; e = json.load(open(sys.argv[1])); print(e["dashboard"], e["token_file"])' "$T/run/endpoints.json")
grep -q "launch-local: dashboard $URL" "$T/out.txt" || fail "the launch output does not print the dashboard URL"
[[ $(basename "$TOKEN_FILE") == monitor.token ]] || fail "endpoints.json names $TOKEN_FILE, not the monitor token"
# The monitor token reads /api/status; no token does not.
python3 - "$URL" "$TOKEN_FILE" <<'PY' || fail "the status page is not gated by the monitor role"
import sys, urllib.error, urllib.request
url, token = sys.argv[1], open(sys.argv[2]).read().strip()
try:
    urllib.request.urlopen(url + "api/status", timeout=10)
    sys.exit("api/status answered without a token")
except urllib.error.HTTPError as e:
    assert e.code == 401, e.code
req = urllib.request.Request(url + "api/status", headers={"Authorization": "Bearer " + token})
assert urllib.request.urlopen(req, timeout=10).status == 200
PY
# Wait (bounded) until the learner has trained and recorded some history (a point every 2 s)
# with a live actor, so that every chart has something to draw.
python3 - "$URL" "$TOKEN_FILE" <<'PY' || fail "no training history within 120 s"
import json, sys, time, urllib.request
url, token = sys.argv[1], open(sys.argv[2]).read().strip()
req = urllib.request.Request(url + "api/status", headers={"Authorization": "Bearer " + token})
deadline = time.monotonic() + 120
while time.monotonic() < deadline:
    try:
        j = json.load(urllib.request.urlopen(req, timeout=10))
        s = j.get("status", {})
        if (len(j.get("history", [])) >= 3 and int(s.get("updates", 0)) > 0
                and int(s.get("live_actors", 0)) >= 1 and s.get("teams")):
            sys.exit(0)
    except OSError:
        pass
    time.sleep(0.5)
sys.exit(1)
PY
TOKEN=$(tr -d '\n' < "$TOKEN_FILE")
B=("$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run
   --user-data-dir="$T/profile" --window-size=1400,1100 --virtual-time-budget=6000)
timeout 120 "${B[@]}" --dump-dom "$URL#token=$TOKEN" >"$T/dom.html" 2>"$T/chromium.log" || fail "chromium --dump-dom failed: $(tail -3 "$T/chromium.log")"
python3 - "$T/dom.html" <<'PY' || fail "the charts hold no data"
import html, json, re, sys
dom = open(sys.argv[1]).read()
m = re.search(r'data-points="([^"]*)"', dom)
assert m, "no data-points on <body>: the page did not refresh (Chart.js missing?)"
points = json.loads(html.unescape(m.group(1)))
print("dashboard_test: points per chart", points)
for chart in ("returns", "metrics", "rates", "replay", "losses"):
    assert points.get(chart, 0) > 0, f"chart {chart} has no points"
# Each refresh after the first asks only for the new history points (?after=N): after
# several refreshes every point is there once.
refreshes = int(re.search(r'data-refreshes="(\d+)"', dom).group(1))
hist = json.loads(html.unescape(re.search(r'data-history="([^"]*)"', dom).group(1)))
print("dashboard_test: refreshes", refreshes, "history", hist)
assert refreshes >= 2, f"the page refreshed {refreshes} times in its 6 s"
assert hist["points"] > 0 and hist["points"] == hist["distinct"], f"history points repeated: {hist}"
err = re.search(r'<div id="error">([^<]*)</div>', dom)
assert err is not None and err.group(1).strip() == "", f"the page shows an error: {err and err.group(1)}"
assert re.search(r"<td>\d+</td><td>yes</td>", dom), "the actor table shows no live actor"
PY
mkdir -p "$BUILD/test-artifacts"
timeout 120 "${B[@]}" --screenshot="$BUILD/test-artifacts/dashboard.png" "$URL#token=$TOKEN" >/dev/null 2>>"$T/chromium.log" \
  || fail "chromium --screenshot failed"
[[ -s "$BUILD/test-artifacts/dashboard.png" ]] || fail "no screenshot"
trap - EXIT
cleanup
echo "dashboard_test: ok (screenshot $BUILD/test-artifacts/dashboard.png)"
exit 0
