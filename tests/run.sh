#!/bin/sh
# Run every test binary; print each one's output and a closing tally.
# Usage: run.sh BUILD_DIR GAITD_BINARY TEST...
build="$1"; gaitd="$2"; shift 2
export GAITD_BIN="$(cd "$(dirname "$gaitd")" && pwd)/$(basename "$gaitd")"
export GAITD_OPENAPI="$(pwd)/openapi.yaml"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
pass=0; fail=0; failed=""
for t in "$@"; do
    echo "== $t"
    if "$t"; then pass=$((pass + 1)); else fail=$((fail + 1)); failed="$failed $t"; fi
done
echo "test binaries:$failed" | sed 's/binaries:$/binaries: all passed/'
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
