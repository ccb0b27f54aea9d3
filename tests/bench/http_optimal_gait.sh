#!/bin/sh
# HTTP benchmark (make bench): POST /v1/optimal-gait, Purcell, default
# answer, answer cache off, timed by curl (request sent to last byte read).
#  - "best gaits stored": the daemon has answered one such request, so the
#    best circle and square (kept in its blob store) are found and the
#    request costs the shooting, the re-integration, the local check and
#    the encoding;
#  - the same with "Accept-Encoding: gzip": the ~50 KB answer is also
#    deflated (level 1) for every request, the cache being off;
#  - "fully cold": a fresh daemon per request (empty blob store): all that
#    plus the best circle and square.
# Each figure is printed next to the goal (30 ms, best gaits stored).
# Prints numbers only; asserts nothing.  Env: GAITD_BIN, BENCH_REPS (9).
set -u
bin="${GAITD_BIN:-bin/gaitd}"
reps="${BENCH_REPS:-9}"
body='{"model":{"preset":"purcell"}}'
tmp="$(mktemp -d /tmp/gaitd-bench-XXXXXX)"
gpid=""
stop() { [ -n "$gpid" ] && kill "$gpid" 2>/dev/null && wait "$gpid" 2>/dev/null; gpid=""; }
cleanup() { stop; rm -rf "$tmp"; }
trap cleanup EXIT INT TERM

wait_port() { # file -> prints the port once the server logged it
    i=0
    while [ $i -lt 500 ]; do
        p=$(sed -n 's/.*port=\([0-9][0-9]*\).*/\1/p' "$1" 2>/dev/null | head -n 1)
        [ -n "$p" ] && { echo "$p"; return 0; }
        sleep 0.02; i=$((i + 1))
    done
    return 1
}
starts=0
start() { # a fresh log per daemon: never read the previous one's port
    starts=$((starts + 1))
    log="$tmp/gaitd.$starts.log"
    "$bin" --host 127.0.0.1 --port 0 --cache off --log-requests 0 2>"$log" &
    gpid=$!
    port=$(wait_port "$log") || { echo "http_optimal_gait: gaitd did not start"; cat "$log"; exit 1; }
}
post() { # [curl options] -> seconds, or nothing on failure
    curl -sf -o /dev/null -w '%{time_total}\n' -H 'Content-Type: application/json' "$@" \
        -d "$body" "http://127.0.0.1:$port/v1/optimal-gait"
}
median_ms() { # file of seconds -> "median min"
    sort -g "$1" | awk '{v[NR] = $1} END {if (NR == 0) {print "? ?"; exit}
        printf "%.1f %.1f\n", 1e3 * v[int((NR + 1) / 2)], 1e3 * v[1]}'
}

: >"$tmp/stored"
start
post >/dev/null || { echo "http_optimal_gait: POST /v1/optimal-gait failed"; exit 1; }
i=0
while [ $i -lt "$reps" ]; do post >>"$tmp/stored"; i=$((i + 1)); done
: >"$tmp/gzip"
i=0
while [ $i -lt "$reps" ]; do post -H 'Accept-Encoding: gzip' >>"$tmp/gzip"; i=$((i + 1)); done
stop

: >"$tmp/cold"
i=0
while [ $i -lt "$reps" ]; do start; post >>"$tmp/cold" || echo "http_optimal_gait: a cold POST failed"; stop; i=$((i + 1)); done

set -- $(median_ms "$tmp/stored")
echo "optimal-gait purcell default, cold over HTTP, best gaits stored: median $1 ms (min $2, $reps runs)  goal <= 30 ms"
set -- $(median_ms "$tmp/gzip")
echo "optimal-gait purcell default, best gaits stored, Accept-Encoding: gzip: median $1 ms (min $2, $reps runs)  goal <= 30 ms"
set -- $(median_ms "$tmp/cold")
echo "optimal-gait purcell default, fully cold over HTTP (fresh daemon): median $1 ms (min $2, $reps runs)  (goal 30 ms is for best gaits stored)"
