#!/bin/sh
# test_layout: the folders keep to their roles (README "Layout").
#   - api/ and server/ include core's public headers only: never
#     core/internal/*.h, which core and its unit tests alone may use;
#   - every header under core/internal/ is included by some core file (an
#     internal header nobody uses is dead code);
#   - core/ includes nothing of api/ or server/, nor HTTP, JSON or SQLite.
# It checks itself first: a planted violation must be found.
cd "$(dirname "$0")/.." || exit 1
status=0

internal_includes() { # DIR...: lines that include an internal header
    grep -rnE '#include[[:space:]]+"(internal/|\.\./core/internal/)' "$@" 2>/dev/null
}
core_outward_includes() { # DIR: lines of core that reach outside it
    grep -rnE '#include[[:space:]]+[<"](api\.h|jansson\.h|microhttpd\.h|sqlite3\.h|pool\.h|cache\.h|http\.h)[>"]' "$1" 2>/dev/null
}

# Self-check on a scratch copy: each rule must catch a planted violation.
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/api" "$tmp/core"
printf '#include "internal/jet.h"\n' > "$tmp/api/x.c"
printf '#include <jansson.h>\n' > "$tmp/core/y.c"
if [ -z "$(internal_includes "$tmp/api")" ] || [ -z "$(core_outward_includes "$tmp/core")" ]; then
    echo "layout: the checks do not catch a planted violation"; exit 1
fi

bad=$(internal_includes api server)
if [ -n "$bad" ]; then
    echo "layout: api/ or server/ include a core internal header:"; echo "$bad"; status=1
fi
bad=$(core_outward_includes core)
if [ -n "$bad" ]; then
    echo "layout: core/ includes outside its folder:"; echo "$bad"; status=1
fi
for h in core/internal/*.h; do
    name=$(basename "$h")
    if ! grep -rqE "#include[[:space:]]+\"(internal/)?$name\"" core --include='*.c' --include='*.h'; then
        echo "layout: $h is included by no core file"; status=1
    fi
done
[ "$status" -eq 0 ] && echo "layout: api/ and server/ use core's public headers; core stays pure"
exit "$status"
