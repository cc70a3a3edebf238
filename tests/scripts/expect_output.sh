#!/usr/bin/env bash
# expect_output.sh RC REGEX CMD...: passes only if CMD exits with RC and its output (stdout
# and stderr) matches the extended regex REGEX. Stricter than ctest's WILL_FAIL, which any
# non-zero exit (a crash, a missing file) would satisfy.
set -uo pipefail
want_rc="$1" pattern="$2"
shift 2
out="$("$@" 2>&1)"
rc=$?
printf '%s\n' "$out"
if [[ "$rc" != "$want_rc" ]]; then
  echo "expect_output: '$*' exited $rc, want $want_rc" >&2
  exit 1
fi
if ! grep -qE -- "$pattern" <<<"$out"; then
  echo "expect_output: no line of the output matches '$pattern'" >&2
  exit 1
fi
