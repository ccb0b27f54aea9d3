#!/usr/bin/python3
"""extract_seeds: write the fuzz corpus seeds (tests/fuzz/corpus/seed-*).

Each request example of openapi.yaml (requestBody application/json
`example` and `examples.*.value`), plus the hand-written requests of
tests/fuzz/seeds.json for endpoints openapi.yaml gives no example for (and
cheap variants of the others), becomes one corpus file: the endpoint's index
in api_endpoints[] as the first byte (asked from the harness itself, so the
order is the registry's), then the compact JSON body.

Usage: tests/fuzz/extract_seeds.py build-fuzz/fuzz/fuzz_api tests/fuzz/corpus
"""
import json
import os
import subprocess
import sys

import yaml


def endpoint_indexes(fuzzer):
    out = subprocess.run([fuzzer], env=dict(os.environ, FUZZ_LIST_ENDPOINTS="1"),
                         capture_output=True, text=True, check=True).stdout
    index = {}
    for line in out.splitlines():
        i, method, path = line.split()
        index[(method.lower(), path)] = int(i)
    return index


def openapi_examples(spec):
    for path, item in spec.get("paths", {}).items():
        for method, op in item.items():
            if not isinstance(op, dict):
                continue
            content = op.get("requestBody", {}).get("content", {}).get("application/json", {})
            if "example" in content:
                yield method, path, content["example"]
            for ex in content.get("examples", {}).values():
                if "value" in ex:
                    yield method, path, ex["value"]


def main():
    fuzzer, outdir = sys.argv[1], sys.argv[2]
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    index = endpoint_indexes(fuzzer)
    with open(os.path.join(root, "openapi.yaml")) as f:
        spec = yaml.safe_load(f)
    with open(os.path.join(here, "seeds.json")) as f:
        extra = json.load(f)
    seeds = list(openapi_examples(spec))
    seeds += [(s["method"].lower(), s["path"], s.get("body")) for s in extra]
    os.makedirs(outdir, exist_ok=True)
    for name in os.listdir(outdir):
        if name.startswith("seed-"):
            os.remove(os.path.join(outdir, name))
    count = {}
    for method, path, body in seeds:
        if (method, path) not in index:
            sys.exit(f"extract_seeds: {method.upper()} {path} is not in api_endpoints[]")
        i = index[(method, path)]
        k = count.get(path, 0)
        count[path] = k + 1
        text = b"" if body is None else json.dumps(body, separators=(",", ":")).encode()
        name = f"seed-{path.strip('/').replace('/', '-')}-{k}"
        with open(os.path.join(outdir, name), "wb") as f:
            f.write(bytes([i]) + text)
    missing = [p for (m, p) in index if p not in count]
    if missing:
        sys.exit(f"extract_seeds: no seed for {', '.join(missing)}: add one to tests/fuzz/seeds.json")
    print(f"extract_seeds: {sum(count.values())} seeds for {len(count)} endpoints in {outdir}")


if __name__ == "__main__":
    main()
