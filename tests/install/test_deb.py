#!/usr/bin/env python3
"""The Debian package: cpack builds it; its control fields, contents, conffiles and maintainer scripts are what a
compute unit needs; extracted into a throwaway root its units verify there (systemd-analyze verify --root).

With --dpkg-root, instead: dpkg installs it into a throwaway root (this host copy-on-write, dpkg_root.sh) and the
maintainer scripts' work, the conffiles, the units, an upgrade, remove and purge are checked. That needs root and a
private mount namespace with overlayfs; where they are not permitted it exits 77 (ctest: skipped) with the reason.

usage: test_deb.py BUILD_DIR SOURCE_DIR [--dpkg-root]
"""

import glob
import os
import platform
import re
import subprocess
import sys
import tarfile

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (SKIP, check, copy_systemd_units, in_unit_dir, log,  # noqa: E402
                    provide_host_commands, run, unit_dir, unit_files, unit_names, verify_units, workspace)

EXECUTABLES = ("ev4wd-allocator", "ev4wd-motion", "ev4wd-plant", "ev4wd-recorder", "ev4wd-wheel", "ev4wd-launch",
               "ev4wd-spy", "ev4wd-sim", "ev4wd-effmap", "ev4wd-optref", "ev4wd-make-pki")


def debian_release():
    """'+debNN' for the Debian release this runs on (/etc/os-release VERSION_ID), '' elsewhere."""
    fields = platform.freedesktop_os_release()
    return f"+deb{fields['VERSION_ID']}" if fields.get("ID") == "debian" and fields.get("VERSION_ID") else ""


def dpkg_root(deb, tmp, units_dir):
    if os.geteuid() != 0:
        print("SKIP: dpkg into a throwaway root needs root (chroot, mounts)", flush=True)
        sys.exit(SKIP)
    probe = run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                 f"mkdir -p {tmp}/p/l {tmp}/p/u {tmp}/p/w {tmp}/p/m && mount -t overlay overlay -o "
                 f"lowerdir={tmp}/p/l,upperdir={tmp}/p/u,workdir={tmp}/p/w {tmp}/p/m"], 30)
    if probe.returncode != 0:
        print(f"SKIP: a private mount namespace with overlayfs is not permitted here: {probe.stderr.strip()}",
              flush=True)
        sys.exit(SKIP)
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "dpkg_root.sh")
    r = run(["unshare", "-m", "--propagation", "private", "bash", script, deb, os.path.join(tmp, "dpkg"), units_dir],
            300)
    print(r.stdout + r.stderr, flush=True)
    if r.returncode == SKIP:
        sys.exit(SKIP)  # the script said which step this machine does not permit
    check(r.returncode == 0 and r.stdout.rstrip().endswith("OK"), "dpkg into a throwaway root failed (above)")


def main():
    build, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    units_dir = unit_dir(build)
    with workspace("ev4wd-deb-") as tmp:
        r = run(["cpack", "--config", os.path.join(build, "CPackConfig.cmake"), "-B", tmp], 600)
        check(r.returncode == 0, f"cpack failed:\n{r.stdout}\n{r.stderr}")
        debs = glob.glob(os.path.join(tmp, "*.deb"))
        check(len(debs) == 1, f"cpack made {debs}, expected one .deb")
        deb = debs[0]
        if "--dpkg-root" in sys.argv:
            dpkg_root(deb, tmp, units_dir)
            return
        arch = run(["dpkg", "--print-architecture"], 30).stdout.strip()
        # Built for the release it is built on (its Depends are that release's library packages, from shlibdeps):
        # the Debian revision names it, 1+deb12 on Debian 12, 1+deb13 on Debian 13.
        release = debian_release()
        with open(os.path.join(source, "CMakeLists.txt"), encoding="utf-8") as f:
            version = re.search(r"project\(ev4wd VERSION (\S+)", f.read()).group(1) + "-1" + release
        expected = f"ev4wd_{version}_{arch}.deb"
        check(os.path.basename(deb) == expected, f"package file name {os.path.basename(deb)}: expected {expected}")

        # Control fields.
        info = run(["dpkg-deb", "-f", deb], 30)
        check(info.returncode == 0, f"dpkg-deb -f: {info.stderr}")
        fields = dict(re.findall(r"^(\S+): (.*)$", info.stdout, re.M))
        check(fields.get("Package") == "ev4wd", f"Package: {fields.get('Package')}")
        check(fields.get("Architecture") == arch, f"Architecture: {fields.get('Architecture')}")
        check(fields.get("Version") == version, f"Version: {fields.get('Version')}, project {version}")
        depends = [d.strip().split(" ")[0] for d in fields.get("Depends", "").split(",")]
        for needed in ("adduser", "systemd", "libstdc++6", "libc6"):
            check(needed in depends, f"Depends lacks {needed}: {fields.get('Depends')}")
        check(any(d.startswith("libddsc") for d in depends), f"Depends lacks Cyclone DDS: {fields.get('Depends')}")
        check(any(d.startswith("libipopt") or d.startswith("coinor-libipopt") for d in depends),
              f"Depends lacks Ipopt: {fields.get('Depends')}")
        log("control: Package ev4wd, Version " + version + ", Depends " + fields["Depends"])

        # Contents.
        listing = run(["dpkg-deb", "-c", deb], 30)
        check(listing.returncode == 0, f"dpkg-deb -c: {listing.stderr}")
        entries = {}
        for line in listing.stdout.splitlines():
            parts = line.split(None, 5)
            path = parts[5].split(" -> ")[0]
            entries[path.rstrip("/").lstrip(".")] = (parts[0], parts[1])
        for exe in EXECUTABLES:
            p = "/opt/ev4wd/bin/" + exe
            check(p in entries and entries[p][0].startswith("-rwx"), f"{p} missing or not executable")
        units = unit_files(source)
        for n in units:
            check(os.path.join(units_dir, n) in entries, f"unit {n} not in the package (in {units_dir})")
        for p in ("/etc/ev4wd/service.toml", "/etc/ev4wd/lockstep.toml", "/etc/ev4wd/cyclonedds.xml",
                  "/etc/ev4wd/cyclonedds/multi-host.xml", "/etc/ev4wd/params/vehicle-a.yaml", "/var/log/ev4wd",
                  "/var/lib/ev4wd"):
            check(p in entries, f"{p} not in the package")
        for p, (mode, owner) in entries.items():
            check(owner == "root/root", f"{p} owned by {owner} in the package, expected root/root")
        log(f"contents: {len(entries)} entries, {len(units)} units, every executable, /etc/ev4wd, /var/log/ev4wd, "
            "/var/lib/ev4wd")

        # Control archive: conffiles are exactly the files under /etc; the maintainer scripts parse.
        ctrl = os.path.join(tmp, "control")
        r = run(["dpkg-deb", "-e", deb, ctrl], 30)
        check(r.returncode == 0, f"dpkg-deb -e: {r.stderr}")
        with open(os.path.join(ctrl, "conffiles"), encoding="utf-8") as f:
            conffiles = sorted(line.strip() for line in f if line.strip())
        etc_files = sorted(p for p, (mode, _) in entries.items() if p.startswith("/etc/") and mode.startswith("-"))
        check(conffiles == etc_files, f"conffiles {conffiles} != files under /etc {etc_files}")
        for script in ("postinst", "prerm", "postrm"):
            p = os.path.join(ctrl, script)
            check(os.access(p, os.X_OK), f"{script} missing or not executable")
            r = run(["sh", "-n", p], 30)
            check(r.returncode == 0, f"{script}: sh -n: {r.stderr}")
        with open(os.path.join(ctrl, "postinst"), encoding="utf-8") as f:
            postinst = f.read()
        check("adduser --system" in postinst and "/var/log/ev4wd" in postinst and "/var/lib/ev4wd" in postinst,
              "postinst creates no system user or directories")
        log(f"conffiles: {len(conffiles)} (every file under /etc/ev4wd); postinst, prerm, postrm parse")

        # The extracted package as a root: its units verify there.
        root = os.path.join(tmp, "root")
        r = run(["dpkg-deb", "-x", deb, root], 60)
        check(r.returncode == 0, f"dpkg-deb -x: {r.stderr}")
        copy_systemd_units(root, units_dir)
        for prog in provide_host_commands(root, in_unit_dir(root, units_dir)):
            log(f"{prog}: from this host into the root (another package's program that a unit runs)")
        names = unit_names(in_unit_dir(root, units_dir))
        rc, text = verify_units(root, names, units_dir)
        check(rc == 0 and text == "", f"systemd-analyze verify --root={root}: rc {rc}\n{text}")
        log(f"extracted package: {len(names)} units verify with it as root")


if __name__ == "__main__":
    main()
