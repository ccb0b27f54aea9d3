#!/bin/sh
# replay: run every input of the committed fuzz corpus once through the
# libFuzzer harness (no exploration, so `make test` is deterministic apart
# from which inputs reach their 50 ms budget).  Exit 0 when none crashed,
# leaked, hit UB or broke an invariant of tests/fuzz/fuzz_api.c.
# FUZZER and FUZZ_CORPUS come from the Makefile (fuzz-replay).
fuzzer="${FUZZER:-build-fuzz/fuzz/fuzz_api}"
corpus="${FUZZ_CORPUS:-tests/fuzz/corpus}"
[ -x "$fuzzer" ] || { echo "replay: no harness at $fuzzer (make fuzz-build)"; exit 1; }
n=$(ls "$corpus" | wc -l)
[ "$n" -gt 0 ] || { echo "replay: $corpus is empty"; exit 1; }
echo "replay: $n inputs of $corpus"
ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" "$fuzzer" -runs=0 -timeout=60 -rss_limit_mb=4096 "$corpus"
