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
# Each row runs BENCH_ROUNDS rounds.  A round is BENCH_SLICES slices, each
# a wrk run (-c64 -t2, BENCH_SECONDS) against the ceiling and then one
# against gaitd; the round's ratio is gaitd's best slice over the
# ceiling's best (requests per second).  Interference from other processes
# only ever slows a run down, so a server's fastest slice is its least
# disturbed one: on this shared 2-core machine, whose speed moves by 20% or
# more within seconds, rounds of one run each gave ratios from 0.69 to 1.24
# for the same two servers.  The row prints the median of the rounds'
# ratios, both servers' median requests per second (of the rounds' best)
# and median CPU time per request (the server process's user + system time
# over a slice, which other processes inflate less than wall time).
# Prints numbers only; asserts nothing.
# Env: GAITD_BIN, GAITD_BUILD (set by tests/bench/run.sh), BENCH_SECONDS
# (1, whole seconds: wrk's unit), BENCH_SLICES (3), BENCH_ROUNDS (5).
set -u
bin="${GAITD_BIN:-bin/gaitd}"
build="${GAITD_BUILD:-build}"
ceiling="$build/ceiling/ceiling"
secs="${BENCH_SECONDS:-1}"
slices="${BENCH_SLICES:-3}"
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

# ceiling_args HEADERS: gaitd's own header lines of an answer (ETag,
# X-Cache, Vary ...), one per line, but those libmicrohttpd or the ceiling
# writes itself; a request id of the same length.
ceiling_args() {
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
        printf '%s\n' "$line"
    done < "$1"
}

# row NAME GOAL CACHE METHOD PATH: gaitd with --cache CACHE, the answer
# fetched twice (the second a hit), the ceiling set up with its body and
# headers (kept as $tmp/NAME.body and $tmp/NAME.args), then the
# alternating rounds.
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
    cp "$tmp/body" "$tmp/$name.body"
    ceiling_args "$tmp/headers" >"$tmp/$name.args"
    set --
    while IFS= read -r arg; do set -- "$@" "$arg"; done < "$tmp/$name.args"
    "$ceiling" 0 $threads "$tmp/$name.body" "$@" >"$tmp/ceiling.out" &
    cpid=$!
    cport=$(wait_port "$tmp/ceiling.out") || { echo "http_ceiling: ceiling did not start"; return 1; }
    ratios=""; cs=""; gs=""; ccpu=""; gcpu=""
    r=0
    while [ $r -lt "$rounds" ]; do
        # Slices alternate the two servers; each server's best slice
        # stands for it: interference from other processes only ever
        # slows a run down, so the fastest of a few is the least disturbed.
        c=0; g=0; cc=""; gc=""; k=0
        while [ $k -lt "$slices" ]; do
            set -- $(run_wrk "http://127.0.0.1:$cport$path" "$lua" "$cpid")
            c=$(awk "BEGIN{print ($1 > $c) ? $1 : $c}"); cc="$cc $2"
            set -- $(run_wrk "$url" "$lua" "$gpid")
            g=$(awk "BEGIN{print ($1 > $g) ? $1 : $g}"); gc="$gc $2"
            k=$((k + 1))
        done
        # shellcheck disable=SC2086
        ccpu="$ccpu $(median $cc)"; gcpu="$gcpu $(median $gc)"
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

# instructions NAME URL_PATH CMD...: the server CMD under callgrind, warmed
# up, then instructions executed per request over wrk -c8 -t1 for 3 s
# (callgrind counts every thread of the process; wrk is not in it).  Unlike
# the wall-time rounds this does not depend on what else the machine runs.
instructions() {
    iname=$1; ipath=$2; shift 2
    rm -f "$tmp/cg.out" "$tmp/cg.log"
    valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="$tmp/cg.out" "$@" \
        >"$tmp/cg.log" 2>&1 &
    vpid=$!
    iport=$(wait_port "$tmp/cg.log") || { echo "http_ceiling: $iname under callgrind did not start"; kill $vpid; return 1; }
    iurl="http://127.0.0.1:$iport$ipath"
    curl -sf "$iurl" -o /dev/null; curl -sf "$iurl" -o /dev/null
    wrk -c8 -t1 -d1s "$iurl" >/dev/null 2>&1
    callgrind_control -i on "$vpid" >/dev/null 2>&1
    wrk -c8 -t1 -d3s "$iurl" >"$tmp/wrk.out" 2>&1
    callgrind_control -i off "$vpid" >/dev/null 2>&1
    kill "$vpid"; wait "$vpid" 2>/dev/null
    n=$(awk '/requests in/ {print $1}' "$tmp/wrk.out")
    ir=$(callgrind_annotate "$tmp/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')
    awk "BEGIN{printf \"%.0f\", ${ir:-0} / (${n:-0} > 0 ? ${n:-0} : 1)}"
}

# The models row once more as instructions a request, the ceiling with
# the body and headers the models row gave it.
instructions_row() {
    command -v valgrind >/dev/null 2>&1 || { echo "http_ceiling: valgrind not installed (make deps)"; return 1; }
    [ -f "$tmp/models.args" ] || { echo "http_ceiling: the models row did not run"; return 1; }
    set --
    while IFS= read -r arg; do set -- "$@" "$arg"; done < "$tmp/models.args"
    ci=$(instructions ceiling /v1/models "$ceiling" 0 $threads "$tmp/models.body" "$@") || return 1
    gi=$(instructions gaitd /v1/models "$bin" --host 127.0.0.1 --port 0 --http-threads $threads \
        --cache :memory: --log-requests 0) || return 1
    printf 'models_instructions_per_request ceiling %s gaitd %s ratio %s (callgrind; libmicrohttpd zeroing each connection'"'"'s 32 KiB memory pool is some 49,000 of them in both)\n' \
        "$ci" "$gi" "$(awk "BEGIN{printf \"%.3f\", $ci / ($gi > 0 ? $gi : 1)}")"
}

echo "http_ceiling: rounds of $slices slices, each wrk -c64 -t2 -d${secs}s against the ceiling then gaitd; $threads HTTP threads, logging off"
row models 0.9 :memory: GET /v1/models
row hit_memory 0.7 :memory: POST /v1/displacement
row hit_file 0.7 "$tmp/cache.sqlite" POST /v1/displacement
instructions_row
