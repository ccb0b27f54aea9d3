#!/bin/sh
# test_openapi_lint: openapi.yaml is a valid OpenAPI 3.0 document by an
# independent validator, @redocly/cli (pinned in tests/tools/package-lock.json,
# installed by `scripts/deps.sh test`), with the rules of tests/tools/redocly.yaml
# (recommended-strict, examples validated against their schemas).  The linter
# itself must be able to fail: copies of the document with one mistake each
# (below) must be rejected.
set -u
root="$(cd "$(dirname "$0")/.." && pwd)"
doc="${GAITD_OPENAPI:-$root/openapi.yaml}"
redocly="$root/tests/tools/node_modules/.bin/redocly"
config="$root/tests/tools/redocly.yaml"
if [ ! -x "$redocly" ]; then
    echo "test_openapi_lint: $redocly is missing: run scripts/deps.sh test (make test does)"
    exit 1
fi
tmp="$(mktemp -d /tmp/gaitd-lint-XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
export REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true NO_COLOR=1
lint() { # file -> redocly's exit status; its report in $tmp/out
    "$redocly" lint --config "$config" --format stylish "$1" >"$tmp/out" 2>&1
}
fail=0
if lint "$doc"; then
    echo "ok: $doc is valid ($(grep -c . "$doc") lines)"
else
    echo "FAIL: $doc does not pass redocly lint:"
    grep -v '[║╔╚]' "$tmp/out"
    fail=1
fi
# Broken copies, each with one mistake the linter must reject:
#  1. an unquoted comma inside the flow mapping of the Problem schema's "field"
#     description (YAML reads a bogus key "x of the offending member");
#  2. a nullable enum without null (OpenAPI 3.0.3: nullable does not widen an
#     enum), which the real optimal-gait answer of the examples contradicts.
broken() { # name sed-expression what
    sed "$2" "$doc" > "$tmp/$1.yaml"
    if cmp -s "$doc" "$tmp/$1.yaml"; then
        echo "FAIL: could not make the broken copy $1 (the line it edits changed?)"
        fail=1
    elif lint "$tmp/$1.yaml"; then
        echo "FAIL: redocly lint accepted $3:"
        grep -v '[║╔╚]' "$tmp/out"
        fail=1
    else
        echo "ok: $3 is rejected: $(grep -m1 ' error ' "$tmp/out" | sed 's/  */ /g')"
    fi
}
broken bogus-key 's/field: {type: string, description: JSON pointer of the offending member,/field: {type: string, description: JSON pointer, x of the offending member,/' \
    "a bogus key from an unquoted comma"
broken nullable-enum 's/enum: \[cw, ccw, null\], description: "bounded/enum: [cw, ccw], description: "bounded/' \
    "a nullable enum without null"
exit $fail
