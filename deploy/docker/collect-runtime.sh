#!/bin/sh
# Copies what the service binaries need at run time into DEST, for the runtime image:
#   DEST/lib/    every shared library in their ldd closure, under its soname, links resolved,
#                less glibc's own (the base image's glibc and its loader must stay together)
#   DEST/share/  Debian's Chart.js, which the learner serves for its dashboard
# Used by deploy/docker/Dockerfile's build stage and by scripts/compose-test.sh --fast (on the
# host's build: the same Debian release). Installing the packages instead (libtorch1.13 pulls
# in OpenCV, Qt, GDAL and FFmpeg through its dependencies) made a 1.39 GB image; the closure
# is what the loader actually maps.
#   collect-runtime.sh DEST BINARY...
set -eu
[ $# -ge 2 ] || { echo "usage: collect-runtime.sh DEST BINARY..." >&2; exit 2; }
dest=$1
shift
mkdir -p "$dest/lib" "$dest/share"
missing=$(for b in "$@"; do ldd "$b"; done | grep "not found" || true)
[ -z "$missing" ] || { echo "collect-runtime: unresolved libraries: $missing" >&2; exit 1; }
for b in "$@"; do ldd "$b"; done | awk '$2 == "=>" && $3 ~ /^\// { print $1, $3 }' | sort -u |
  while read -r name path; do
    case "$name" in
      libc.so.*|libm.so.*|libpthread.so.*|libdl.so.*|librt.so.*|libresolv.so.*|ld-linux*) continue ;;
    esac
    cp -L "$path" "$dest/lib/$name"
  done
chart=/usr/share/javascript/chart.js/chart.min.js
[ -f "$chart" ] || { echo "collect-runtime: $chart missing (Debian's libjs-chart.js)" >&2; exit 1; }
cp "$chart" "$dest/share/chart.min.js"
echo "collect-runtime: $(ls "$dest/lib" | wc -l) libraries, $(du -sm "$dest" | cut -f1) MB in $dest"
