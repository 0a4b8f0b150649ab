#!/usr/bin/env python3
"""docs/deploy.md's steps for three hosts, applied to three staging roots (one per host: ecu-wheels, ecu-control,
ecu-plant) with `systemctl --root` and checked with `systemd-analyze verify --root`:

- the drop-in /etc/systemd/system/ev4wd-.service.d/network.conf is read by every ev4wd service unit, the wheel
  template's instances included (shown with a probe drop-in that verify must complain about for each unit);
- with the units this host does not run masked and ev4wd.target enabled, the target and this host's units
  verify, the others are masked, the target is enabled (wanted by multi-user.target);
- /etc/ev4wd/cyclonedds.xml is the multi-host configuration.

usage: test_hosts.py BUILD_DIR SOURCE_DIR
"""

import filecmp
import os
import shutil
import sys

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (check, copy_systemd_units, in_unit_dir, log, run, unit_dir, unit_names,  # noqa: E402
                    verify_units, workspace)

WHEELS = [f"ev4wd-wheel@{w}.service" for w in ("fl", "fr", "rl", "rr")]
HOSTS = {
    "ecu-wheels": WHEELS,
    "ecu-control": ["ev4wd-allocator.service", "ev4wd-motion.service"],
    "ecu-plant": ["ev4wd-plant.service", "ev4wd-recorder.service"],
}
ALL = [u for units in HOSTS.values() for u in units]
NETWORK = ("[Service]\nEnvironment=EV4WD_DDS_IFACE=eth0\n"
           "Environment=EV4WD_DDS_PEER_1=10.0.0.11 EV4WD_DDS_PEER_2=10.0.0.12 EV4WD_DDS_PEER_3=10.0.0.13\n")


def systemctl(root, *args):
    r = run(["systemctl", "--root=" + root] + list(args), 60)
    check(r.returncode == 0 or args[0] == "is-enabled", f"systemctl --root {' '.join(args)}: {r.stderr}")
    return r.stdout.split()


def main():
    build, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    units_dir = unit_dir(build)
    with workspace("ev4wd-hosts-") as tmp:
        # Every unit of the seven services of the three hosts is one this installation has.
        for host, units in HOSTS.items():
            root = os.path.join(tmp, host)
            r = run(["cmake", "--install", build, "--prefix", "/opt/ev4wd"], 300, env=dict(os.environ, DESTDIR=root))
            check(r.returncode == 0, f"cmake --install: {r.stderr}")
            copy_systemd_units(root, units_dir)
            installed = set(unit_names(in_unit_dir(root, units_dir)))
            check(set(ALL) <= installed, f"units of the hosts not installed: {sorted(set(ALL) - installed)}")
            etc = os.path.join(root, "etc/ev4wd")
            shutil.copyfile(os.path.join(etc, "cyclonedds/multi-host.xml"), os.path.join(etc, "cyclonedds.xml"))
            check(filecmp.cmp(os.path.join(etc, "cyclonedds.xml"),
                              os.path.join(source, "deploy/cyclonedds/multi-host.xml"), shallow=False),
                  "cyclonedds.xml is not multi-host.xml")
            dropins = os.path.join(root, "etc/systemd/system/ev4wd-.service.d")
            os.makedirs(dropins)
            # The drop-in reaches every unit: a probe with a key systemd does not know is reported for each.
            probe = os.path.join(dropins, "probe.conf")
            with open(probe, "w", encoding="utf-8") as f:
                f.write("[Service]\nEv4wdProbeKey=1\n")
            for unit in ALL:
                rc, text = verify_units(root, [unit], units_dir)
                check("probe.conf" in text and "Ev4wdProbeKey" in text,
                      f"{host}: {unit} does not read ev4wd-.service.d/: {text}")
            os.remove(probe)
            with open(os.path.join(dropins, "network.conf"), "w", encoding="utf-8") as f:
                f.write(NETWORK)
            others = [u for u in ALL if u not in units]
            systemctl(root, "mask", *others)
            systemctl(root, "enable", "ev4wd.target")
            states = dict(zip(others + ["ev4wd.target"], systemctl(root, "is-enabled", *others, "ev4wd.target")))
            check(all(states[u] == "masked" for u in others), f"{host}: not masked: {states}")
            check(states["ev4wd.target"] == "enabled", f"{host}: ev4wd.target {states['ev4wd.target']}")
            check(os.path.islink(os.path.join(root, "etc/systemd/system/multi-user.target.wants/ev4wd.target")),
                  f"{host}: ev4wd.target not wanted by multi-user.target")
            rc, text = verify_units(root, ["ev4wd.target"] + units, units_dir)
            check(rc == 0 and text == "", f"{host}: systemd-analyze verify: rc {rc}\n{text}")
            log(f"{host}: the drop-in reaches all {len(ALL)} units; {', '.join(units)} and ev4wd.target verify; "
                f"{len(others)} others masked; ev4wd.target enabled")


if __name__ == "__main__":
    main()
