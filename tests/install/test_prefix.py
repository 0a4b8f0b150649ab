#!/usr/bin/env python3
"""`cmake --install` follows the prefix it is given, and the default prefix is the package's layout.

1. `cmake --install BUILD --prefix P` (P a new temporary folder, no DESTDIR): every path it reports and every path
   of install_manifest.txt is under P, and nothing changed in the default layout's folders on this host
   (/opt/ev4wd, /etc/ev4wd, /var/log/ev4wd, /var/lib/ev4wd, the ev4wd* units of the system unit directories).
   P/bin holds every executable ev4wd-* of services/ and tools/ (read from their CMakeLists.txt) and
   ev4wd-make-pki; the configuration is in P/etc/ev4wd, the units in P/lib/systemd/system, the log and state
   folders in P/var; every unit runs P/bin/ev4wd-* and names only paths under P for the project's files.
2. With --destdir: `DESTDIR=D cmake --install BUILD` with the prefix the build was configured with, which must be
   the default (/opt/ev4wd; another one configured by hand: skipped with the reason): D/opt/ev4wd/bin,
   D/etc/ev4wd, D/var/log/ev4wd, D/var/lib/ev4wd, the release's unit directory under D, and nothing else; the
   units there run /opt/ev4wd/bin and read /etc/ev4wd (the package's paths, not D's).

usage: test_prefix.py BUILD_DIR SOURCE_DIR [--destdir]
"""

import glob
import os
import re
import sys

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (SKIP, check, environment, fail, log, read_unit, run, split_command,  # noqa: E402
                    unit_dir, unit_files, unit_values, workspace)

# The default layout's folders (cmake/Install.cmake): a prefix install must leave them as they were.
DEFAULT_PREFIX = "/opt/ev4wd"
DEFAULT_FOLDERS = ("/opt/ev4wd", "/etc/ev4wd", "/var/log/ev4wd", "/var/lib/ev4wd")
SYSTEM_UNIT_DIRS = ("/lib/systemd/system", "/usr/lib/systemd/system", "/etc/systemd/system")
# A project path in a unit: one of the default layout's folders, or any path under a prefix naming ev4wd.
PROJECT_PATH = re.compile(r"(?<![\w.])/[^\s:=\"']*ev4wd[^\s:\"']*")


def expected_executables(source):
    """Every executable named ev4wd-* that services/ and tools/ declare, and the PKI tool."""
    names = {"ev4wd-make-pki"}
    for area in ("services", "tools"):
        for cml in glob.glob(os.path.join(source, area, "**", "CMakeLists.txt"), recursive=True):
            with open(cml, encoding="utf-8") as f:
                names.update(re.findall(r"add_executable\(\s*(ev4wd-[A-Za-z0-9_-]+)", f.read()))
    check(len(names) > 10, f"only {sorted(names)} found in services/ and tools/")
    return sorted(names)


def snapshot():
    """(mtime, size) of every path in the default layout's folders and of the ev4wd* units on this host."""
    seen = {}
    roots = list(DEFAULT_FOLDERS) + [p for d in SYSTEM_UNIT_DIRS for p in glob.glob(os.path.join(d, "ev4wd*"))]
    for top in roots:
        if not os.path.lexists(top):
            continue
        paths = [top]
        for base, dirs, files in os.walk(top):
            paths += [os.path.join(base, n) for n in dirs + files]
        for p in paths:
            st = os.lstat(p)
            seen[p] = (st.st_mtime_ns, st.st_size)
    return seen


def reported_paths(stdout):
    """What `cmake --install` says it wrote (file(INSTALL)'s Installing / Up-to-date lines)."""
    return [m.group(1) for m in re.finditer(r"^-- (?:Installing|Up-to-date): (.*)$", stdout, re.M)]


def read_manifest(build):
    with open(os.path.join(build, "install_manifest.txt"), encoding="utf-8") as f:
        return [line.rstrip("\n") for line in f if line.strip()]


def check_executables(bindir, source):
    names = expected_executables(source)
    for n in names:
        p = os.path.join(bindir, n)
        check(os.path.isfile(p) and os.access(p, os.X_OK), f"{p} not installed (or not executable)")
    return names


def check_units(units_dir, source, bindir, project_roots):
    """Every unit of deploy/systemd installed in units_dir, no placeholder left, each ev4wd ExecStart in bindir, and
    every project path its commands, environment and comments name under one of project_roots; returns the count."""
    names = unit_files(source)
    services = 0
    for n in names:
        path = os.path.join(units_dir, n)
        check(os.path.isfile(path), f"deploy/systemd/{n} not installed in {units_dir}")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        left = re.findall(r"@[A-Z][A-Z0-9_]*@", text)
        check(not left, f"{path}: placeholders left: {left}")
        for m in PROJECT_PATH.finditer(text.replace("file://", "")):
            p = m.group(0)
            check(p.startswith(project_roots), f"{path} names {p}, not under {' or '.join(project_roots)}")
        entries = read_unit(path)
        for start in unit_values(entries, "Service", "ExecStart"):
            prog = split_command(start)[0]
            if os.path.basename(prog).startswith("ev4wd"):
                check(os.path.dirname(prog) == bindir, f"{n}: ExecStart runs {prog}, not one in {bindir}")
                services += 1
        for k, v in environment(entries).items():
            for m in PROJECT_PATH.finditer(v.replace("file://", "")):
                check(m.group(0).startswith(project_roots), f"{n}: {k}={v} not under {project_roots}")
    check(services >= 5, f"{services} units run an ev4wd executable, expected the five services at least")
    return len(names)


def prefix_install(build, source, tmp):
    prefix = os.path.join(tmp, "prefix")
    os.makedirs(prefix)
    before = snapshot()
    env = dict(os.environ)
    env.pop("DESTDIR", None)
    r = run(["cmake", "--install", build, "--prefix", prefix], 300, env=env)
    check(r.returncode == 0, f"cmake --install --prefix {prefix} failed:\n{r.stdout}\n{r.stderr}")
    reported = reported_paths(r.stdout)
    check(len(reported) > 20, f"cmake --install reported {len(reported)} paths:\n{r.stdout}")
    outside = [p for p in reported if not p.startswith(prefix + "/")]
    check(not outside, f"cmake --install --prefix {prefix} wrote outside it:\n" + "\n".join(outside))
    manifest = read_manifest(build)
    outside = [p for p in manifest if not p.startswith(prefix + "/")]
    check(not outside, "install_manifest.txt: outside the prefix:\n" + "\n".join(outside))
    after = snapshot()
    changed = sorted(p for p in set(before) | set(after) if before.get(p) != after.get(p))
    check(not changed, "the default layout's folders on this host changed during the install:\n" + "\n".join(changed))
    log(f"cmake --install --prefix P: {len(reported)} paths reported, {len(manifest)} in the manifest, all under P; "
        f"{len(before)} paths of the default layout on this host unchanged")

    bindir = os.path.join(prefix, "bin")
    exes = check_executables(bindir, source)
    etc = os.path.join(prefix, "etc/ev4wd")
    for n in ("service.toml", "lockstep.toml", "cyclonedds.xml", "roudi.toml", "cyclonedds/multi-host.xml",
              "params/vehicle-a.yaml"):
        check(os.path.isfile(os.path.join(etc, n)), f"{etc}/{n} not installed")
    for d in ("var/log/ev4wd", "var/lib/ev4wd", "share/ev4wd/maneuvers"):
        check(os.path.isdir(os.path.join(prefix, d)), f"P/{d} not installed")
    units_dir = os.path.join(prefix, "lib/systemd/system")
    n = check_units(units_dir, source, bindir, (prefix + "/",))
    # What the units read is what was installed there (the PKI is made per vehicle, the logs by the services).
    for path in glob.glob(os.path.join(units_dir, "ev4wd*.service")):
        entries = read_unit(path)
        for start in unit_values(entries, "Service", "ExecStart"):
            argv = split_command(start)
            for flag in ("--config",):
                if flag in argv:
                    p = argv[argv.index(flag) + 1]
                    check(os.path.isfile(p), f"{os.path.basename(path)}: {flag} {p} not installed")
        uri = environment(entries).get("CYCLONEDDS_URI")
        if uri:
            check(uri.startswith("file://") and os.path.isfile(uri[len("file://"):]),
                  f"{os.path.basename(path)}: CYCLONEDDS_URI={uri} not installed")
    log(f"P/bin: {len(exes)} executables ({' '.join(exes)}); P/etc/ev4wd, P/var; {n} units in P/lib/systemd/system "
        "running P/bin")


def destdir_install(build, source, tmp):
    with open(os.path.join(build, "CMakeCache.txt"), encoding="utf-8") as f:
        m = re.search(r"^CMAKE_INSTALL_PREFIX:[A-Z]+=(.*)$", f.read(), re.M)
    configured = m.group(1) if m else ""
    if configured.rstrip("/") != DEFAULT_PREFIX:
        print(f"SKIP: {build} is configured with CMAKE_INSTALL_PREFIX={configured}, not the default "
              f"{DEFAULT_PREFIX}", flush=True)
        sys.exit(SKIP)
    units = unit_dir(build)
    root = os.path.join(tmp, "root")
    r = run(["cmake", "--install", build], 300, env=dict(os.environ, DESTDIR=root))
    check(r.returncode == 0, f"DESTDIR={root} cmake --install failed:\n{r.stdout}\n{r.stderr}")
    layout = ("/opt/ev4wd/", "/etc/ev4wd/", "/var/log/ev4wd/", "/var/lib/ev4wd/", units.rstrip("/") + "/")
    manifest = read_manifest(build)
    outside = [p for p in manifest if not (p + "/").startswith(layout)]
    check(not outside, "install_manifest.txt: outside the default layout:\n" + "\n".join(outside))
    # Everything under the root is the layout or a folder leading to it.
    for base, dirs, files in os.walk(root):
        for name in dirs + files:
            p = os.path.join(base, name)[len(root):]
            check((p + "/").startswith(layout) or any(d.startswith(p + "/") for d in layout),
                  f"DESTDIR=D: D{p} is not in the default layout")
    exes = check_executables(os.path.join(root, "opt/ev4wd/bin"), source)
    for p in ("etc/ev4wd/service.toml", "etc/ev4wd/cyclonedds.xml", "etc/ev4wd/roudi.toml"):
        check(os.path.isfile(os.path.join(root, p)), f"D/{p} not installed")
    for d in ("var/log/ev4wd", "var/lib/ev4wd", "opt/ev4wd/share/ev4wd/maneuvers"):
        check(os.path.isdir(os.path.join(root, d)), f"D/{d} not installed")
    # The units name the package's paths: the staging root is not where they run.
    n = check_units(root + units, source, "/opt/ev4wd/bin", tuple(p.rstrip("/") for p in DEFAULT_FOLDERS))
    log(f"DESTDIR=D: D/opt/ev4wd/bin ({len(exes)} executables), D/etc/ev4wd, D/var/log/ev4wd, D/var/lib/ev4wd, "
        f"{n} units in D{units} running /opt/ev4wd/bin; nothing else under D")


def main():
    if len(sys.argv) < 3:
        fail(__doc__.strip().splitlines()[-1])
    build, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    with workspace("ev4wd-prefix-") as tmp:
        if "--destdir" in sys.argv:
            destdir_install(build, source, tmp)
        else:
            prefix_install(build, source, tmp)


if __name__ == "__main__":
    main()
