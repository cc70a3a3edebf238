#!/usr/bin/env bash
# Builds the training and evaluation binaries of a long grid (rmarl-train, rmarlctl) from one
# commit, into a directory of their own, so that work on main during the grid's hours changes
# nothing the grid runs. The source is `git archive` of exactly that commit (no local changes);
# the build is Release with the project's default allocator. Idempotent: a directory that
# already holds both binaries of that commit is kept as it is.
#
#   scripts/grid-binaries.sh COMMIT DIR [JOBS]
#
# Prints DIR/build (the BUILD_DIR for reproduce-paper.sh) on its last line. DIR/COMMIT records
# the full commit id the binaries were built from.
set -euo pipefail
cd "$(dirname "$0")/.."
(($# >= 2)) || { echo "usage: scripts/grid-binaries.sh COMMIT DIR [JOBS]" >&2; exit 2; }
COMMIT=$(git rev-parse --verify "$1^{commit}") || { echo "grid-binaries: '$1' is not a commit here" >&2; exit 2; }
DIR=$2 JOBS=${3:-1}
[[ "$JOBS" =~ ^[1-9][0-9]*$ ]] || { echo "grid-binaries: JOBS must be a positive integer, got '$JOBS'" >&2; exit 2; }
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd)
if [[ -f "$DIR/COMMIT" && $(cat "$DIR/COMMIT") != "$COMMIT" ]]; then
  echo "grid-binaries: $DIR holds binaries of $(cat "$DIR/COMMIT"), not $COMMIT; use another DIR" >&2
  exit 2
fi
if [[ -x "$DIR/build/learner/rmarl-train" && -x "$DIR/build/tools/rmarlctl" && -f "$DIR/COMMIT" ]]; then
  echo "grid-binaries: $DIR has the binaries of $COMMIT" >&2
  echo "$DIR/build"
  exit 0
fi
scripts/setup.sh --no-build >&2
rm -rf "$DIR/src" "$DIR/build"
mkdir -p "$DIR/src"
git archive "$COMMIT" | tar -x -C "$DIR/src"
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/rmarl-ccache}
export CCACHE_BASEDIR=$DIR/src
echo "grid-binaries: building rmarl-train and rmarlctl of $COMMIT in $DIR/build (-j$JOBS)" >&2
# The build lives in src/build, as build/ does in a checkout, so that ccache's base_dir makes
# the same relative paths and a commit main has built compiles from the cache; DIR/build links
# to it.
cmake -S "$DIR/src" -B "$DIR/src/build" -DCMAKE_BUILD_TYPE=Release >&2
cmake --build "$DIR/src/build" -j "$JOBS" --target rmarl-train rmarlctl >&2
ln -sfn src/build "$DIR/build"
echo "$COMMIT" > "$DIR/COMMIT"
echo "$DIR/build"
