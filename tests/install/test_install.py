#!/usr/bin/env python3
"""The installed tree works as the systemd units run it.

1. `cmake --install --prefix /opt/ev4wd` (the package's layout, whatever prefix the build folder has) into a staging
   root (DESTDIR): every executable, every unit of deploy/systemd, the default configuration the units read.
2. `systemd-analyze verify --root=ROOT` on the installed units (the wheel template as its four instances), with
   the host's systemd units beside them in the root: passes; and fails, naming the file, once an ExecStart binary is
   taken away (the check has teeth).
3. Every service started with its unit's own ExecStart and Environment (installed paths prefixed with the root), the
   PKI made with the installed ev4wd-make-pki, plus a private domain and a short lockstep run; the installed
   launcher attaches to them (--attach): the recorder's summary equals the installed ev4wd-sim's.
   With --realtime: the units' own mode (service.toml: real time), a short run; it completes and is recorded, and
   the launcher reports the wheels' latency as unknown (their statistics are in their logs), not as zero.

usage: test_install.py BUILD_DIR SOURCE_DIR [--realtime]
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (Processes, check, copy_systemd_units, environment, fail, finish_temp, in_root, log,  # noqa
                    in_unit_dir, private_domain, provide_host_commands, read_json, read_unit, run, same_summary,
                    split_command, unit_dir, unit_files, unit_names, unit_values, verify_units)

SCENARIO = "accel-lanechange-decel"
STRATEGY = "static-qp"
DURATION = "1.5"
WHEELS = ("fl", "fr", "rl", "rr")
SERVICES = ("ev4wd-allocator", "ev4wd-motion", "ev4wd-plant", "ev4wd-recorder", "ev4wd-wheel")
EXECUTABLES = ("ev4wd-allocator", "ev4wd-motion", "ev4wd-plant", "ev4wd-recorder", "ev4wd-wheel", "ev4wd-launch",
               "ev4wd-spy", "ev4wd-sim", "ev4wd-effmap", "ev4wd-optref", "ev4wd-make-pki")


def expand_specifiers(text, instance):
    def sub(m):
        c = m.group(1)
        if c == "%":
            return "%"
        if c == "i" and instance is not None:
            return instance
        fail(f"unit specifier %{c} in '{text}': not handled by this test")
    return re.sub(r"%(.)", sub, text)


def service_commands(unit_dir):
    """(name, argv, env) of every service the units start: each .service, the wheel template per wheel."""
    out = []
    for n in sorted(os.listdir(unit_dir)):
        if not (n.startswith("ev4wd") and n.endswith(".service")):
            continue
        entries = read_unit(os.path.join(unit_dir, n))
        starts = unit_values(entries, "Service", "ExecStart")
        check(len(starts) == 1, f"{n}: {len(starts)} ExecStart lines, expected one")
        instances = WHEELS if "@." in n else (None,)
        for inst in instances:
            name = n.replace("@.service", f"@{inst}").replace(".service", "")
            argv = [expand_specifiers(a, inst) for a in split_command(starts[0])]
            env = {k: expand_specifiers(v, inst) for k, v in environment(entries).items()}
            out.append((name, argv, env))
    return out


def main():
    build, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    units = unit_dir(build)
    tmp = tempfile.mkdtemp(prefix="ev4wd-install-")
    root = os.path.join(tmp, "root")
    procs = Processes()
    ok = False
    try:
        # 1. install
        env = dict(os.environ, DESTDIR=root)
        r = run(["cmake", "--install", build, "--prefix", "/opt/ev4wd"], 300, env=env)
        check(r.returncode == 0, f"cmake --install failed:\n{r.stdout}\n{r.stderr}")
        for exe in EXECUTABLES:
            p = os.path.join(root, "opt/ev4wd/bin", exe)
            check(os.access(p, os.X_OK), f"{p} not installed (or not executable)")
        installed_units = in_unit_dir(root, units)
        for n in unit_files(source):
            check(os.path.isfile(os.path.join(installed_units, n)),
                  f"deploy/systemd/{n}.in not installed as {installed_units}/{n}")
        for d in ("var/log/ev4wd", "var/lib/ev4wd"):
            check(os.path.isdir(os.path.join(root, d)), f"/{d} not installed")
        # The control services are started below with a run's options added; another unit (a daemon the services
        # use, e.g. a shared-memory broker) is verified but not started by this test: its command line takes none
        # of those options, and a second instance of a host-wide daemon would disturb the host's.
        commands = []
        for name, argv, uenv in service_commands(installed_units):
            if os.path.basename(argv[0]) in SERVICES:
                commands.append((name, argv, uenv))
            else:
                log(f"{name}: verified, not started by this test ({' '.join(argv)})")
        check(len(commands) == 8, f"{len(commands)} control services in the units, expected 8")
        log(f"installed into {root}: {len(EXECUTABLES)} executables, "
            f"{len(unit_files(source))} unit files")

        # The PKI the units read (/etc/ev4wd/security), made with the installed tool, without the CA keys.
        security = os.path.join(root, "etc/ev4wd/security")
        r = run([os.path.join(root, "opt/ev4wd/bin/ev4wd-make-pki"), security], 120)
        check(r.returncode == 0, f"ev4wd-make-pki failed:\n{r.stdout}\n{r.stderr}")
        shutil.rmtree(os.path.join(security, "ca-private"))

        # Every installed path the units name exists in the root (the output folders excepted: the services
        # create them).
        for name, argv, uenv in commands:
            for a in argv + list(uenv.values()):
                for m in re.finditer(r"(?<![\w.])(/(?:opt|etc)/ev4wd[^\s:]*)", a):
                    check(os.path.exists(root + m.group(1)), f"{name}: {m.group(1)} is not installed")

        # 2. systemd-analyze verify with the installed tree as root
        copy_systemd_units(root, units)
        for prog in provide_host_commands(root, installed_units):
            log(f"{prog}: from this host into the root (another package's program that a unit runs)")
        names = unit_names(installed_units)
        rc, text = verify_units(root, names, units)
        check(rc == 0 and text == "", f"systemd-analyze verify --root={root} {' '.join(names)}: rc {rc}\n{text}")
        log(f"systemd-analyze verify --root: {len(names)} units verify")
        plant = os.path.join(root, "opt/ev4wd/bin/ev4wd-plant")
        os.rename(plant, plant + ".away")
        rc, text = verify_units(root, ["ev4wd-plant.service"], units)
        os.rename(plant + ".away", plant)
        check(rc != 0 and "/opt/ev4wd/bin/ev4wd-plant" in text,
              f"verify did not notice a missing ExecStart binary (rc {rc}): {text}")
        log("systemd-analyze verify --root: a missing ExecStart binary is reported: " + text.splitlines()[-1])

        # 3. the services with the units' command lines, the installed launcher attached
        domain = str(private_domain())
        realtime = "--realtime" in sys.argv
        run_args = ["--domain", domain, "--scenario", SCENARIO, "--strategy", STRATEGY, "--duration", DURATION]
        if realtime:
            with open(os.path.join(root, "etc/ev4wd/service.toml"), encoding="utf-8") as f:
                check(re.search(r'^mode = "realtime"$', f.read(), re.M), "service.toml: not mode = \"realtime\"")
            run_args += ["--rt-priority", "0"]  # normal scheduling on a shared test machine
        else:
            run_args += ["--mode", "lockstep"]
        logs = os.path.join(tmp, "console")
        os.makedirs(logs)
        for name, argv, uenv in commands:
            penv = dict(os.environ)
            penv.pop("CYCLONEDDS_URI", None)
            penv.update({k: in_root(v, root) for k, v in uenv.items()})
            cmd = [in_root(a, root) for a in argv] + run_args
            procs.start(name, cmd, os.path.join(logs, name + ".log"), env=penv)
            log(f"started {name}: CYCLONEDDS_URI={penv.get('CYCLONEDDS_URI')} {' '.join(cmd)}")
        recorder = [argv for name, argv, _ in commands if name == "ev4wd-recorder"]
        check(len(recorder) == 1, "no ev4wd-recorder.service")
        out = in_root(recorder[0][recorder[0].index("--out") + 1], root)
        launcher_env = dict(os.environ)
        launcher_env.pop("CYCLONEDDS_URI", None)
        launch = os.path.join(root, "opt/ev4wd/bin/ev4wd-launch")
        for bad, why in ((["--attach"], "--attach needs --domain"),
                         (["--attach", "--domain", domain, "--kill-wheel", "rl@0.5"], "--kill-wheel needs processes")):
            r = run([launch, "--out", os.path.join(tmp, "refused")] + bad, 30, env=launcher_env)
            check(r.returncode == 2 and why in r.stderr, f"ev4wd-launch {' '.join(bad)}: exit {r.returncode}, "
                  f"expected 2 with '{why}':\n{r.stderr}")
        up = run([launch, "--attach", "--out", out, "--secure", security,
                  "--dds-config", os.path.join(root, "etc/ev4wd/cyclonedds.xml"), "--timeout", "90"]
                 + run_args + (["--mode", "realtime"] if realtime else []), 150, env=launcher_env)
        with open(os.path.join(tmp, "launch.log"), "w", encoding="utf-8") as f:
            f.write(up.stdout + up.stderr)
        check(up.returncode == 0, f"ev4wd-launch --attach: exit {up.returncode}; see {tmp}/launch.log and "
              f"{root}/var/log/ev4wd\n{up.stderr[-3000:]}")
        codes = procs.stop()
        for name, code in codes.items():
            check(code == 0, f"{name} exited {code} on SIGTERM after the run; see {logs}/{name}.log")
        for name, _, _ in commands:
            short = name.replace("ev4wd-", "").replace("@", "-")
            check(os.path.getsize(os.path.join(root, "var/log/ev4wd", short + ".log")) > 0,
                  f"{name} wrote no /var/log/ev4wd/{short}.log")

        up_summary = read_json(os.path.join(out, "summary.json"))
        check(up_summary["security"]["secured"] is True, "the run was not secured")
        check(up_summary["launcher"]["attached"] is True, "launcher.attached is not true")
        if realtime:
            rec = up_summary["recorder"]
            check(up_summary["mode"] == "distributed-realtime", f"mode {up_summary['mode']}")
            check(rec["steps_recorded"] == rec["steps_expected"] == round(float(DURATION) * 1000),
                  f"recorded {rec['steps_recorded']} of {rec['steps_expected']} steps")
            rt = up_summary["realtime"]
            check(rt["deadline_misses"] is None and rt["worst_wheel_latency_us"]["p99"] is None,
                  f"attached: wheel latency reported without the wheels' statistics: {rt}")
            for w in WHEELS:
                with open(os.path.join(root, f"var/log/ev4wd/wheel-{w}.log"), encoding="utf-8") as f:
                    lines = [x for x in f if "real time: loop latency" in x]
                check(len(lines) == 1, f"wheel {w}: no latency line in its log")
                log(lines[0].strip())
            log(f"installed services in real time (units' mode, domain {domain}, secured): {rec['steps_recorded']} "
                f"steps recorded, record complete {rec['complete']}")
            ok = True
            return
        sim = run([os.path.join(root, "opt/ev4wd/bin/ev4wd-sim"), "--scenario", SCENARIO, "--strategy", STRATEGY,
                   "--duration", DURATION, "--no-trace", "--out", os.path.join(tmp, "sim")], 120)
        check(sim.returncode == 0, f"ev4wd-sim failed:\n{sim.stderr}")
        n = same_summary(read_json(os.path.join(tmp, "sim/summary.json")), up_summary)
        log(f"installed services (units' command lines, domain {domain}, secured): summary equals ev4wd-sim's "
            f"({n} numbers)")
        ok = True
    finally:
        procs.kill_all()
        finish_temp(tmp, ok)
    log("PASS")


if __name__ == "__main__":
    main()
