#!/bin/sh
# Install the Debian 12 packages gaitd builds, tests and benchmarks with,
# only when something is missing (so `make test` is quick on a ready machine).
set -e
missing=""
for mod in libmicrohttpd jansson sqlite3 cmocka libcurl; do
    pkg-config --exists "$mod" 2>/dev/null || missing="yes"
done
[ -f /usr/include/cvode/cvode.h ] || missing="yes"
[ -f /usr/include/sunlinsol/sunlinsol_dense.h ] || missing="yes"
command -v curl >/dev/null 2>&1 || missing="yes"
command -v wrk >/dev/null 2>&1 || missing="yes"
command -v valgrind >/dev/null 2>&1 || missing="yes"
# tests/support/openapi_validate.py runs on Debian's python3 (not a pyenv one on PATH).
/usr/bin/python3 -c 'import yaml, jsonschema' >/dev/null 2>&1 || missing="yes"
[ -z "$missing" ] && exit 0
PKGS="build-essential pkg-config libmicrohttpd-dev libjansson-dev libsundials-dev \
libsqlite3-dev libcmocka-dev libcurl4-openssl-dev curl wrk valgrind \
python3 python3-yaml python3-jsonschema"
echo "deps: installing $PKGS" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends $PKGS
