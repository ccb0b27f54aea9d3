#!/bin/sh
# Install what one use of gaitd needs, only when something is missing (so a
# second `make run` or `make test` starts at once).  Debian 12 packages only,
# plus the npm packages pinned by tests/tools/package-lock.json.
#
# Usage: scripts/deps.sh PROFILE   (PROFILE = run | test | bench)
#   run    build and run the daemon                     (make run, make all)
#   test   run + the test tools                         (make test, make check)
#   bench  run + what tests/bench/ uses                 (make bench)
#
# Each profile is a list of `want PACKAGE CHECK` lines: PACKAGE is installed
# when the shell command CHECK fails.  To add a tool, add one `want` line to
# the profile that uses it (and nothing that nothing uses).
set -e
profile="${1:-run}"
here="$(cd "$(dirname "$0")/.." && pwd)"
missing=""

want() { # PACKAGE CHECK
    if ! sh -c "$2" >/dev/null 2>&1; then missing="$missing $1"; fi
}

profile_run() {
    want build-essential     'command -v cc && command -v make'
    want pkg-config          'command -v pkg-config'
    want libmicrohttpd-dev   'pkg-config --exists libmicrohttpd'
    want libjansson-dev      'pkg-config --exists jansson'
    want libsqlite3-dev      'pkg-config --exists sqlite3'
    want libsundials-dev     'test -f /usr/include/cvode/cvode.h && test -f /usr/include/sunlinsol/sunlinsol_dense.h'
    # direct optimisation of gaits (core/gait_direct.c)
    want libnlopt-dev        'test -f /usr/include/nlopt.h'
    # Content-Encoding: gzip of large answers (server/gzip.c)
    want zlib1g-dev          'pkg-config --exists zlib'
}

profile_test() {
    profile_run
    # cmocka tests and their HTTP client (tests/support/daemon.c)
    want libcmocka-dev        'pkg-config --exists cmocka'
    want libcurl4-openssl-dev 'pkg-config --exists libcurl'
    # tests/support/openapi_validate.py runs on Debian's python3 (not a pyenv one on PATH)
    want python3              'test -x /usr/bin/python3'
    want python3-yaml         '/usr/bin/python3 -c "import yaml"'
    want python3-jsonschema   '/usr/bin/python3 -c "import jsonschema"'
    # npm tools of tests/tools/ (the OpenAPI linter): the machine's node/npm
    # when it has them, Debian's otherwise
    want nodejs               'command -v node'
    want npm                  'command -v npm'
    # the dashboard's browser test (tests/test_dashboard_browser.c): Debian's
    # headless Chromium driven by python3-selenium through chromium-driver
    want chromium             'test -x /usr/bin/chromium'
    want chromium-driver      'test -x /usr/bin/chromedriver'
    want python3-selenium     '/usr/bin/python3 -c "import selenium"'
    # -- fuzz harness (tests/fuzz: make fuzz, and make test's corpus replay) --
    want clang                'command -v clang'
    want libclang-rt-14-dev   'ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a'
    # -- end fuzz harness --
}

profile_bench() {
    profile_run
    # bench binaries link the test support library (cmocka, libcurl)
    want libcmocka-dev        'pkg-config --exists cmocka'
    want libcurl4-openssl-dev 'pkg-config --exists libcurl'
    # tests/bench/http_ceiling.sh
    want curl                 'command -v curl'
    want wrk                  'command -v wrk'
    want valgrind             'command -v callgrind_control'
}

case "$profile" in
    run)   profile_run ;;
    test)  profile_test ;;
    bench) profile_bench ;;
    *) echo "usage: $0 run|test|bench" >&2; exit 2 ;;
esac

if [ -n "$missing" ]; then
    # one package may be wanted twice (bench and test share some): dedupe
    pkgs="$(echo $missing | tr ' ' '\n' | sort -u | tr '\n' ' ')"
    echo "deps ($profile): installing $pkgs" >&2
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -q
    $SUDO apt-get install -y -q --no-install-recommends $pkgs
fi

# tests/test_docker.py reads Debian 12's package lists (apt-cache): make sure
# they are there even when nothing had to be installed.
if [ "$profile" = test ] && ! apt-cache madison libc6 2>/dev/null | grep -q bookworm; then
    echo "deps (test): apt-get update for the package lists" >&2
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -q
fi

# npm packages of the test profile, pinned by tests/tools/package-lock.json
# and installed into tests/tools/node_modules (nothing global).
if [ "$profile" = test ] && [ -f "$here/tests/tools/package-lock.json" ]; then
    if ! cmp -s "$here/tests/tools/package-lock.json" \
                "$here/tests/tools/node_modules/.package-lock.json.installed" 2>/dev/null; then
        echo "deps (test): npm ci in tests/tools" >&2
        (cd "$here/tests/tools" && npm ci --no-audit --no-fund --loglevel=error)
        cp "$here/tests/tools/package-lock.json" "$here/tests/tools/node_modules/.package-lock.json.installed"
    fi
fi
