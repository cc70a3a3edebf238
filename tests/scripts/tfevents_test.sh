#!/usr/bin/env bash
# rmarl-train writes a TensorBoard event file beside metrics.csv; an independent reader
# (tfevents_reader.py: its own CRC-32C and protobuf decoding) checks every record's CRCs and
# that the scalars equal metrics.csv. Then a corrupted copy must be refused. Bounded.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD_DIR:-build}
OUT=$(mktemp -d /tmp/rmarl_tfevents_test.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "tfevents_test: $*" >&2; exit 1; }

timeout 120 "$BUILD/learner/rmarl-train" --set=env.scenario=simple_adversary,algorithm.batch_size=64,algorithm.learning_starts=200 \
  --episodes=60 --log_every=20 --run_dir="$OUT/run" >"$OUT/log.txt" 2>&1 \
  || { cat "$OUT/log.txt" >&2; fail "rmarl-train failed"; }
python3 tests/scripts/tfevents_reader.py "$OUT/run" || fail "event file does not match metrics.csv"

# A flipped byte in the last record's data must be caught by the data CRC.
mkdir "$OUT/bad" && cp "$OUT/run/metrics.csv" "$OUT/bad/"
f=$(ls "$OUT"/run/events.out.tfevents.*)
cp "$f" "$OUT/bad/"
b="$OUT/bad/$(basename "$f")"
size=$(stat -c %s "$b")
printf '\x00' | dd of="$b" bs=1 seek=$((size - 10)) conv=notrunc status=none
if out=$(python3 tests/scripts/tfevents_reader.py "$OUT/bad" 2>&1); then fail "corrupt file accepted"; fi
grep -q "data CRC mismatch" <<<"$out" || fail "corrupt file: unexpected error: $out"
echo "tfevents_test: ok"
