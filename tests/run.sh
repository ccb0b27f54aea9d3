#!/bin/sh
# Test runner of `make check` / `make check-san` / `make test`.
#
#   run.sh BUILD_DIR GAITD_BINARY LABEL TEST...
#     Runs every TEST (a cmocka binary, or a tests/test_*.sh / test_*.py
#     script), prints its output, then a per-build summary
#     "LABEL build: N tests passed, N failed" and writes the counts
#     ("passed failed skipped") to BUILD_DIR/tally.  A cmocka binary counts
#     its own test cases; one that exits non-zero without reporting a failed
#     case (a sanitizer report, a crash, a leak at exit) counts one failure;
#     a script counts as one test judged by its exit status.
#   run.sh --tally TALLY_FILE...
#     Prints the combined closing line "N passed, N failed" (", N skipped"
#     when some were) of the given builds, and exits non-zero if any test
#     failed or a build left no tally (it did not compile).
if [ "$1" = "--tally" ]; then
    shift
    p=0; f=0; s=0
    for file in "$@"; do
        if [ -r "$file" ]; then
            read -r tp tf ts < "$file"
            p=$((p + tp)); f=$((f + tf)); s=$((s + ts))
        else
            echo "no tally in $file: that build did not get to run its tests"
            f=$((f + 1))
        fi
    done
    if [ "$s" -gt 0 ]; then echo "$p passed, $f failed, $s skipped"; else echo "$p passed, $f failed"; fi
    [ "$f" -eq 0 ]
    exit
fi

build="$1"; gaitd="$2"; label="$3"; shift 3
export GAITD_BIN="$(cd "$(dirname "$gaitd")" && pwd)/$(basename "$gaitd")"
export GAITD_OPENAPI="$(pwd)/openapi.yaml"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
mkdir -p "$build"
rm -f "$build/tally"
log="$build/run.log.$$"
trap 'rm -f "$log" "$log.rc"' EXIT
pass=0; fail=0; skip=0; failed=""
start=$(date +%s)
for t in "$@"; do
    echo "== $t"
    t0=$(date +%s)
    case "$t" in
        *.sh) cmd="sh $t" ;;
        *.py) cmd="/usr/bin/python3 $t" ;;
        *)    cmd="$t" ;;
    esac
    { $cmd 2>&1; echo $? > "$log.rc"; } | tee "$log"
    rc=$(cat "$log.rc")
    case "$t" in
        *.sh|*.py)
            if [ "$rc" -eq 0 ]; then tp=1; tf=0; else tp=0; tf=1; fi; ts=0 ;;
        *)
            # cmocka: "[  PASSED  ] N test(s)." etc., once per group run
            tp=$(sed -n 's/^\[  PASSED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{n += $1} END {print n + 0}')
            tf=$(sed -n 's/^\[  FAILED  \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{n += $1} END {print n + 0}')
            ts=$(sed -n 's/^\[  SKIPPED \] \([0-9][0-9]*\) test.*/\1/p' "$log" | awk '{n += $1} END {print n + 0}')
            [ "$rc" -ne 0 ] && [ "$tf" -eq 0 ] && tf=1 ;;
    esac
    pass=$((pass + tp)); fail=$((fail + tf)); skip=$((skip + ts))
    [ "$rc" -ne 0 ] && failed="$failed $t"
    echo "   => $tp ok, $tf failing, $ts skipped; exit $rc; $(( $(date +%s) - t0 )) s"
done
echo "$pass $fail $skip" > "$build/tally"
echo "$label build: failed binaries:${failed:- none}"
echo "$label build: $pass tests passed, $fail failed, $skip skipped in $# binaries and scripts, $(( $(date +%s) - start )) s"
[ "$fail" -eq 0 ]
