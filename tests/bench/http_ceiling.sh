#!/bin/sh
# HTTP benchmark (make bench): gaitd's answers from memory next to the same
# machine's ceiling, a minimal libmicrohttpd server (tests/bench/ceiling)
# with the same threading (epoll thread pool, same thread count) that sends
# the same body with the same headers (Content-Type, ETag, X-Cache,
# X-Request-Id, Vary: whatever gaitd's answer carries) and, for a POST,
# reads the same request body first.
# Logging is off in both.  Three rows, each against its own ceiling:
#   models      GET /v1/models (memoised)                    goal >= 0.9
#   hit_memory  POST /v1/displacement cache hit, --cache :memory:   goal >= 0.7
#   hit_file    POST /v1/displacement cache hit, --cache FILE       goal >= 0.7
# Each row alternates the two servers for BENCH_ROUNDS rounds (wrk -c64 -t2
# for BENCH_SECONDS each) and prints the median of the rounds' ratios (each
# round's ceiling and gaitd runs are back to back, so load from other
# processes hits both alike) with both servers' median requests per second
# and median CPU time per request (the server process's user + system time
# over the run, which other processes on the machine inflate far less than
# wall time).  Prints numbers only; asserts nothing.
# Env: GAITD_BIN, GAITD_BUILD (set by tests/bench/run.sh), BENCH_SECONDS (2),
# BENCH_ROUNDS (5).
set -u
bin="${GAITD_BIN:-bin/gaitd}"
build="${GAITD_BUILD:-build}"
ceiling="$build/ceiling/ceiling"
secs="${BENCH_SECONDS:-2}"
rounds="${BENCH_ROUNDS:-5}"
threads=2
tmp="$(mktemp -d /tmp/gaitd-bench-XXXXXX)"
gpid=""; cpid=""
stop_servers() {
    [ -n "$gpid" ] && kill "$gpid" 2>/dev/null && wait "$gpid" 2>/dev/null
    [ -n "$cpid" ] && kill "$cpid" 2>/dev/null && wait "$cpid" 2>/dev/null
    gpid=""; cpid=""
}
cleanup() { stop_servers; rm -rf "$tmp"; }
trap cleanup EXIT INT TERM
command -v wrk >/dev/null 2>&1 || { echo "http_ceiling: wrk not installed (make deps)"; exit 1; }
[ -x "$ceiling" ] || { echo "http_ceiling: $ceiling not built"; exit 1; }

displacement_body='{"model":{"preset":"purcell"},"gait":{"type":"circle","amplitude":1}}'
cat > "$tmp/post.lua" <<EOF
wrk.method = "POST"
wrk.body = '$displacement_body'
wrk.headers["Content-Type"] = "application/json"
EOF

wait_port() { # file -> prints the port once the server logged it
    i=0
    while [ $i -lt 500 ]; do
        p=$(sed -n 's/.*port=\([0-9][0-9]*\).*/\1/p' "$1" 2>/dev/null | head -n 1)
        [ -n "$p" ] && { echo "$p"; return 0; }
        sleep 0.02; i=$((i + 1))
    done
    return 1
}

cpu_ticks() { # pid -> user + system clock ticks of the process so far
    awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0
}

run_wrk() { # url lua pid -> "requests_per_second server_cpu_us_per_request"
    t0=$(cpu_ticks "$3")
    if [ -n "${2:-}" ]; then
        wrk -c64 -t2 -d"${secs}s" -s "$2" "$1" >"$tmp/wrk.out" 2>&1
    else
        wrk -c64 -t2 -d"${secs}s" "$1" >"$tmp/wrk.out" 2>&1
    fi
    non2xx=$(awk '/Non-2xx/ {print $NF}' "$tmp/wrk.out")
    [ -n "$non2xx" ] && echo "http_ceiling: $non2xx non-2xx answers from $1" >&2
    t1=$(cpu_ticks "$3")
    rps=$(awk '/^Requests\/sec:/ {print $2}' "$tmp/wrk.out")
    n=$(awk '/requests in/ {print $1}' "$tmp/wrk.out")
    hz=$(getconf CLK_TCK)
    echo "${rps:-0} $(awk "BEGIN{printf \"%.2f\", ($t1 - $t0) * 1e6 / $hz / (${n:-0} > 0 ? ${n:-0} : 1)}")"
}

median() { # numbers... -> the median
    printf '%s\n' "$@" | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'
}

# row NAME GOAL CACHE METHOD PATH: gaitd with --cache CACHE, the answer
# fetched twice (the second a hit), the ceiling set up with its body and
# headers, then the alternating rounds.
row() {
    name=$1; goal=$2; cache=$3; method=$4; path=$5
    rm -f "$tmp/cache.sqlite" "$tmp/cache.sqlite-wal" "$tmp/cache.sqlite-shm" "$tmp/gaitd.log" \
        "$tmp/ceiling.out"
    # (the files go first: a background job opens its redirection later, and
    # wait_port must not read the previous row's port)
    "$bin" --host 127.0.0.1 --port 0 --http-threads $threads --cache "$cache" --log-requests 0 \
        2>"$tmp/gaitd.log" &
    gpid=$!
    gport=$(wait_port "$tmp/gaitd.log") || { echo "http_ceiling: gaitd did not start"; cat "$tmp/gaitd.log"; return 1; }
    url="http://127.0.0.1:$gport$path"
    lua=""
    if [ "$method" = POST ]; then
        lua="$tmp/post.lua"
        fetch() { curl -sf -X POST -H 'Content-Type: application/json' -d "$displacement_body" "$url" "$@"; }
    else
        fetch() { curl -sf "$url" "$@"; }
    fi
    fetch -o /dev/null || { echo "http_ceiling: $method $path failed"; return 1; }
    fetch -D "$tmp/headers" -o "$tmp/body" || { echo "http_ceiling: $method $path failed"; return 1; }
    grep -qi '^X-Cache: HIT' "$tmp/headers" || { echo "http_ceiling: $method $path was not a hit"; return 1; }
    # gaitd's own headers (ETag, X-Cache, Vary ...) but those libmicrohttpd
    # or the ceiling writes itself; a request id of the same length.
    set --
    while IFS= read -r line; do
        line=$(printf '%s' "$line" | tr -d '\r')
        case "$line" in
            *:*) ;;
            *) continue ;;
        esac
        hname=$(printf "%s" "${line%%:*}" | tr "A-Z" "a-z")
        case "$hname" in
            date|content-length|content-type|connection) continue ;;
            x-request-id) line="X-Request-Id: 0123456789abcdef0123456789abcdef" ;;
        esac
        set -- "$@" "$line"
    done < "$tmp/headers"
    "$ceiling" 0 $threads "$tmp/body" "$@" >"$tmp/ceiling.out" &
    cpid=$!
    cport=$(wait_port "$tmp/ceiling.out") || { echo "http_ceiling: ceiling did not start"; return 1; }
    ratios=""; cs=""; gs=""; ccpu=""; gcpu=""
    r=0
    while [ $r -lt "$rounds" ]; do
        set -- $(run_wrk "http://127.0.0.1:$cport$path" "$lua" "$cpid")
        c=$1; ccpu="$ccpu $2"
        set -- $(run_wrk "$url" "$lua" "$gpid")
        g=$1; gcpu="$gcpu $2"
        cs="$cs $c"; gs="$gs $g"
        ratios="$ratios $(awk "BEGIN{printf \"%.3f\", $g / ($c > 0 ? $c : 1)}")"
        r=$((r + 1))
    done
    stop_servers
    bytes=$(wc -c < "$tmp/body")
    # shellcheck disable=SC2086
    printf '%s: %s %s, answer %s bytes; median of %s rounds: ceiling_rps %s gaitd_rps %s\n' \
        "$name" "$method" "$path" "$bytes" "$rounds" "$(median $cs)" "$(median $gs)"
    # shellcheck disable=SC2086
    printf '%s_cpu_us_per_request ceiling %s gaitd %s (server process CPU time, median)\n' "$name" \
        "$(median $ccpu)" "$(median $gcpu)"
    # shellcheck disable=SC2086
    printf 'ratio_%s %s goal >= %s (rounds:%s)\n' "$name" "$(median $ratios)" "$goal" "$ratios"
}

echo "http_ceiling: wrk -c64 -t2 -d${secs}s per run, $threads HTTP threads, logging off"
row models 0.9 :memory: GET /v1/models
row hit_memory 0.7 :memory: POST /v1/displacement
row hit_file 0.7 "$tmp/cache.sqlite" POST /v1/displacement
