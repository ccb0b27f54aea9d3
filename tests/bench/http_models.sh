#!/bin/sh
# HTTP benchmark (make bench): requests per second of GET /v1/models served
# from gaitd's memoised answer, next to the same machine's ceiling, a minimal
# libmicrohttpd server answering the same constant JSON body with the same
# threading (epoll thread pool, same thread count), measured in the same run
# with wrk at 64 connections.  Prints numbers only; asserts nothing.
# Env: GAITD_BIN, GAITD_BUILD (set by tests/bench/run.sh), BENCH_SECONDS (5),
# BENCH_ROUNDS (3: alternate the servers, keep each one's best round).
set -u
bin="${GAITD_BIN:-bin/gaitd}"
build="${GAITD_BUILD:-build}"
ceiling="$build/ceiling/ceiling"
secs="${BENCH_SECONDS:-5}"
rounds="${BENCH_ROUNDS:-3}"
threads=2
tmp="$(mktemp -d /tmp/gaitd-bench-XXXXXX)"
gpid=""; cpid=""
cleanup() {
    [ -n "$gpid" ] && kill "$gpid" 2>/dev/null && wait "$gpid" 2>/dev/null
    [ -n "$cpid" ] && kill "$cpid" 2>/dev/null && wait "$cpid" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT INT TERM
command -v wrk >/dev/null 2>&1 || { echo "http_models: wrk not installed (make deps)"; exit 1; }
[ -x "$ceiling" ] || { echo "http_models: $ceiling not built"; exit 1; }

wait_port() { # file -> prints the port once the server logged it
    i=0
    while [ $i -lt 500 ]; do
        p=$(sed -n 's/.*port=\([0-9][0-9]*\).*/\1/p' "$1" | head -n 1)
        [ -n "$p" ] && { echo "$p"; return 0; }
        sleep 0.02; i=$((i + 1))
    done
    return 1
}

"$bin" --host 127.0.0.1 --port 0 --http-threads $threads --cache :memory: 2>"$tmp/gaitd.log" &
gpid=$!
gport=$(wait_port "$tmp/gaitd.log") || { echo "http_models: gaitd did not start"; cat "$tmp/gaitd.log"; exit 1; }
curl -sf "http://127.0.0.1:$gport/v1/models" -o "$tmp/models.json" || { echo "http_models: GET /v1/models failed"; exit 1; }
curl -sf "http://127.0.0.1:$gport/v1/models" -o /dev/null
"$ceiling" 0 $threads "$tmp/models.json" >"$tmp/ceiling.out" &
cpid=$!
cport=$(wait_port "$tmp/ceiling.out") || { echo "http_models: ceiling did not start"; exit 1; }

run_wrk() { # url -> "rps avg_latency p99_latency"
    wrk -c64 -t2 -d"${secs}s" --latency "$1" >"$tmp/wrk.out" 2>&1
    rps=$(awk '/^Requests\/sec:/ {print $2}' "$tmp/wrk.out")
    avg=$(awk '$1 == "Latency" && NF >= 4 {print $2; exit}' "$tmp/wrk.out")
    p50=$(awk '$1 == "50%" {print $2}' "$tmp/wrk.out")
    p99=$(awk '$1 == "99%" {print $2}' "$tmp/wrk.out")
    non2xx=$(awk '/Non-2xx/ {print $NF}' "$tmp/wrk.out")
    echo "${rps:-0} ${avg:-?} ${p50:-?} ${p99:-?} ${non2xx:-0}"
}

best_g=0; best_c=0; line_g=""; line_c=""
r=0
while [ $r -lt "$rounds" ]; do
    set -- $(run_wrk "http://127.0.0.1:$cport/")
    if awk "BEGIN{exit !($1 > $best_c)}"; then best_c=$1; line_c="$*"; fi
    set -- $(run_wrk "http://127.0.0.1:$gport/v1/models")
    if awk "BEGIN{exit !($1 > $best_g)}"; then best_g=$1; line_g="$*"; fi
    r=$((r + 1))
done
bytes=$(wc -c < "$tmp/models.json")
echo "http_models: wrk -c64 -t2 -d${secs}s, best of $rounds rounds, body $bytes bytes, $threads HTTP threads"
set -- $line_c
echo "ceiling_rps $1 latency_avg $2 p50 $3 p99 $4 non2xx $5"
set -- $line_g
echo "gaitd_models_rps $1 latency_avg $2 p50 $3 p99 $4 non2xx $5"
awk "BEGIN{printf \"ratio_gaitd_over_ceiling %.3f\n\", $best_g / ($best_c > 0 ? $best_c : 1)}"
