#!/usr/bin/python3
"""test_docker: docker/Dockerfile and .dockerignore are right without a Docker engine.

There is no Docker engine on the development and CI machines, so the image is
checked by reading its files against this Debian 12 machine's package lists
(`apt-get update` has run: scripts/deps.sh test) and against the built daemon:

  - .dockerignore keeps .git, build/, build-san/, bin/ and var/ out of `COPY . .`;
  - the healthcheck takes its port from GAITD_PORT;
  - every package the build stage installs (its own list and, when it runs
    scripts/deps.sh run, that profile's `want` lines) and every package of the
    runtime stage exists in Debian 12 (apt-cache madison names a bookworm suite);
  - the runtime stage covers `ldd $GAITD_BIN`: each library's package (dpkg -S)
    is a runtime package, one of their dependencies (apt-cache depends
    --recurse) or of priority required (in every debian:12-slim image);
  - the runtime stage installs nothing else: each of its packages ships a
    library that bin/gaitd names directly (readelf -d NEEDED), or is curl, which
    the healthcheck runs.
The last two checks are also run on two broken package lists (one library
package left out, one unneeded package added), which they must reject.
Exit status 0 when all hold; one line per failure otherwise.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FAILS = []


def fail(msg):
    FAILS.append(msg)
    print("FAIL: " + msg)


def run(*cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p.returncode, p.stdout


def stages(dockerfile):
    """[(FROM line, [instruction lines with continuations joined])]"""
    out, cur = [], None
    text = re.sub(r"\\\n", " ", open(dockerfile).read())
    for line in text.split("\n"):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if s.upper().startswith("FROM "):
            cur = (s, [])
            out.append(cur)
        elif cur is not None:
            cur[1].append(s)
    return out


def apt_installs(lines):
    """Package names of every `apt-get install` in a stage's RUN lines."""
    pkgs = []
    for line in lines:
        if not line.upper().startswith("RUN "):
            continue
        for part in re.split(r"&&|;", line):
            words = part.split()
            if "apt-get" in words and "install" in words:
                for w in words[words.index("install") + 1:]:
                    if not w.startswith("-"):
                        pkgs.append(w)
    return pkgs


def deps_profile(name):
    """The packages of scripts/deps.sh's profile_NAME (and the profiles it calls)."""
    text = open(os.path.join(ROOT, "scripts", "deps.sh")).read()
    m = re.search(r"^profile_%s\(\) \{\n(.*?)^\}" % name, text, re.S | re.M)
    if not m:
        fail("scripts/deps.sh has no profile_%s" % name)
        return []
    pkgs = []
    for line in m.group(1).split("\n"):
        w = line.split()
        if w[:1] == ["want"]:
            pkgs.append(w[1])
        elif w[:1] and w[0].startswith("profile_"):
            pkgs += deps_profile(w[0][len("profile_"):])
    return pkgs


def in_debian12(pkgs):
    """The packages of pkgs that some bookworm suite has (one apt-cache call)."""
    rc, out = run("apt-cache", "madison", *pkgs)
    found = set()
    for line in out.split("\n"):
        cols = [c.strip() for c in line.split("|")]
        if len(cols) >= 3 and re.search(r"\sbookworm(-security|-updates)?/", " " + cols[2]):
            found.add(cols[0])
    return found


CLOSURES = {}


def closure(pkgs):
    key = tuple(sorted(pkgs))
    if key not in CLOSURES:
        rc, out = run("apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
                      "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances", *key)
        CLOSURES[key] = {l.strip() for l in out.split("\n")
                         if l and not l.startswith(" ") and not l.startswith("<")}
    return CLOSURES[key]


REQUIRED = set()


def load_priorities(pkgs):
    """Remember which of pkgs have priority required (one apt-cache call)."""
    rc, out = run("apt-cache", "show", "--no-all-versions", *sorted(set(pkgs)))
    for para in out.split("\n\n"):
        m = re.search(r"^Package: (\S+)$", para, re.M)
        if m and re.search(r"^Priority: required$", para, re.M):
            REQUIRED.add(m.group(1))


def priority_required(pkg):
    return pkg in REQUIRED


def package_of(path):
    """Debian package owning a library path (merged /usr: try both spellings)."""
    cands = [path, os.path.realpath(path)]
    for c in list(cands):
        if c.startswith("/usr/lib/"):
            cands.append(c[4:])
        elif c.startswith("/lib/"):
            cands.append("/usr" + c)
    for c in cands:
        rc, out = run("dpkg", "-S", c)
        if rc == 0 and out.strip():
            return out.split(":")[0].split(",")[0].strip()
    return None


def libraries(binary):
    """{soname: resolved path} of ldd, and the set of directly NEEDED sonames."""
    rc, out = run("ldd", binary)
    libs = {}
    for line in out.split("\n"):
        m = re.match(r"\s*(\S+) => (/\S+)", line)
        if m:
            libs[m.group(1)] = m.group(2)
        m = re.match(r"\s*(/\S+) \(", line)
        if m:
            libs[os.path.basename(m.group(1))] = m.group(1)
    rc, out = run("readelf", "-d", binary)
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out))
    return libs, needed


def check_runtime(runtime, lib_pkgs, direct_pkgs, tools, report):
    """Coverage and minimality of a runtime package list; returns its failures."""
    fails = []
    have = closure(runtime) | set(runtime)
    for soname, pkg in sorted(lib_pkgs.items()):
        if pkg not in have and not priority_required(pkg):
            fails.append("%s (%s) is not installed by the runtime stage nor a dependency of it"
                         % (soname, pkg))
    for pkg in runtime:
        if pkg not in direct_pkgs and pkg not in tools:
            fails.append("runtime package %s is neither the package of a library bin/gaitd "
                         "needs directly (%s) nor a healthcheck tool (%s)"
                         % (pkg, ", ".join(sorted(direct_pkgs)), ", ".join(sorted(tools))))
    if report:
        for f in fails:
            fail(f)
    return fails


def main():
    dockerfile = os.path.join(ROOT, "docker", "Dockerfile")
    binary = os.environ.get("GAITD_BIN") or os.path.join(ROOT, "bin", "gaitd")
    if not open("/etc/debian_version").read().startswith("12"):
        fail("these checks read Debian 12's package lists; this machine is not Debian 12")
    rc, out = run("apt-cache", "madison", "libc6")
    if "bookworm" not in out:
        fail("apt-cache knows no bookworm packages: run apt-get update (scripts/deps.sh test does)")

    ignore = os.path.join(ROOT, ".dockerignore")
    entries = set()
    if os.path.exists(ignore):
        entries = {l.strip().strip("/") for l in open(ignore) if l.strip() and not l.startswith("#")}
    for must in (".git", "build", "build-san", "bin", "var"):
        if must not in entries:
            fail(".dockerignore does not exclude %s (COPY . . would ship it)" % must)

    st = stages(dockerfile)
    if len(st) != 2:
        fail("expected a build and a runtime stage, found %d FROM lines" % len(st))
        return
    for frm, _ in st:
        if "debian:12" not in frm:
            fail("%s: not a Debian 12 base image" % frm)
    build_lines, runtime_lines = st[0][1], st[1][1]
    build_pkgs = apt_installs(build_lines)
    if any("scripts/deps.sh run" in l for l in build_lines):
        build_pkgs += deps_profile("run")
    runtime = apt_installs(runtime_lines)
    if not build_pkgs or not runtime:
        fail("no packages found (build: %d, runtime: %d)" % (len(build_pkgs), len(runtime)))
    everything = sorted(set(build_pkgs) | set(runtime))
    found = in_debian12(everything) if everything else set()
    for pkg in everything:
        if pkg not in found:
            fail("package %s is not in Debian 12" % pkg)
    print("ok: %d build and %d runtime packages are Debian 12 packages"
          % (len(set(build_pkgs)), len(runtime)))

    health = [l for l in runtime_lines if l.upper().startswith("HEALTHCHECK")]
    if len(health) != 1:
        fail("expected one HEALTHCHECK, found %d" % len(health))
        tools = set()
    else:
        h = health[0]
        if "${GAITD_PORT" not in h and "$GAITD_PORT" not in h:
            fail("the healthcheck does not take its port from GAITD_PORT: %s" % h)
        if "CMD [" in h:
            fail("the healthcheck is in exec form: GAITD_PORT would not be expanded")
        tools = {t for t in ("curl", "wget") if re.search(r"\b%s\b" % t, h)}

    libs, needed = libraries(binary)
    if not libs or not needed:
        fail("ldd/readelf found no libraries in %s" % binary)
        return
    lib_pkgs, direct_pkgs = {}, set()
    for soname, path in libs.items():
        pkg = package_of(path)
        if pkg is None:
            fail("%s (%s): no Debian package owns it" % (soname, path))
            continue
        lib_pkgs[soname] = pkg
        if soname in needed:
            direct_pkgs.add(pkg)
    load_priorities(list(lib_pkgs.values()) + runtime)
    before = len(FAILS)
    check_runtime(runtime, lib_pkgs, direct_pkgs, tools, True)
    if len(FAILS) == before:
        print("ok: the runtime stage (%s) covers ldd %s (%d libraries) and installs nothing else"
              % (" ".join(runtime), os.path.basename(binary), len(lib_pkgs)))
    # The checks must be able to fail.
    direct_runtime = [p for p in runtime if p in direct_pkgs and not priority_required(p)]
    if direct_runtime:
        dropped = [p for p in runtime if p != direct_runtime[0]]
        if not check_runtime(dropped, lib_pkgs, direct_pkgs, tools, False):
            fail("coverage check accepted a runtime list without %s" % direct_runtime[0])
    if not check_runtime(runtime + ["libsundials-nvecserial6"], lib_pkgs, direct_pkgs, tools, False):
        fail("minimality check accepted an unneeded libsundials-nvecserial6")
    print("%d failures" % len(FAILS))


if __name__ == "__main__":
    main()
    sys.exit(1 if FAILS else 0)
