#!/bin/sh
# make bench: run every benchmark binary, then every HTTP benchmark script
# (tests/bench/*.sh other than this one).  Benchmarks print numbers; none of
# them asserts a time.  Usage: run.sh BUILD_DIR GAITD_BINARY BENCH...
build="$1"; gaitd="$2"; shift 2
export GAITD_BIN="$(cd "$(dirname "$gaitd")" && pwd)/$(basename "$gaitd")"
export GAITD_BUILD="$build"
for b in "$@"; do
    echo "== $b"
    "$b" || echo "bench $b exited with $?"
done
for s in tests/bench/*.sh; do
    [ "$(basename "$s")" = run.sh ] && continue
    echo "== $s"
    sh "$s" || echo "bench $s exited with $?"
done
