"""Helpers of the install and deployment tests: unit files, summaries, processes reaped by PID."""

import contextlib
import fcntl
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77  # ctest SKIP_RETURN_CODE of these tests

# The paths the units name; in a staging root they are prefixed with the root.
INSTALLED_PREFIXES = ("/opt/ev4wd", "/etc/ev4wd", "/var/log/ev4wd", "/var/lib/ev4wd")

# Keys of summary.json that measure the machine or the run's bookkeeping, not the physics (as
# tests/services/test_lockstep_equality.cpp).
def timing_key(k):
    return (k in ("wall_s", "realtime_factor", "mode") or k.startswith("solve_time_us") or k.startswith("launcher")
            or k.startswith("recorder"))


def fail(msg):
    print("FAIL: " + msg, flush=True)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def log(msg):
    print(msg, flush=True)


def read_unit(path):
    """A unit file as a list of (section, key, value), continuation lines joined, comments dropped."""
    entries = []
    section = ""
    pending = ""
    with open(path, encoding="utf-8") as f:
        for raw in f:
            line = raw.rstrip("\n")
            if pending:
                line = pending + line.lstrip()
                pending = ""
            if line.endswith("\\"):
                pending = line[:-1] + " "
                continue
            s = line.strip()
            if not s or s[0] in "#;":
                continue
            if s.startswith("[") and s.endswith("]"):
                section = s[1:-1]
                continue
            key, _, value = s.partition("=")
            entries.append((section, key.strip(), value.strip()))
    return entries


def unit_values(entries, section, key):
    return [v for (s, k, v) in entries if s == section and k == key]


def split_command(text):
    """An ExecStart value as argv: systemd's prefixes (@-:+!) dropped; quoting as systemd reads it (shlex is
    close enough for the quotes the project's units use: none)."""
    import shlex
    argv = shlex.split(text)
    while argv and argv[0] and argv[0][0] in "@-:+!":
        argv[0] = argv[0][1:]
    return argv


def environment(entries):
    env = {}
    for v in unit_values(entries, "Service", "Environment"):
        import shlex
        for assignment in shlex.split(v):
            k, _, val = assignment.partition("=")
            env[k] = val
    return env


def in_root(text, root):
    """Every installed path in `text` (an argument, a file:// URI) prefixed with the staging root."""
    pattern = r"(?<![\w.])(" + "|".join(re.escape(p) for p in INSTALLED_PREFIXES) + r")(?=/|$)"
    return re.sub(pattern, lambda m: root + m.group(1), text)


def flatten(j, prefix, out):
    for k, v in j.items():
        key = k if not prefix else prefix + "." + k
        if isinstance(v, dict):
            flatten(v, key, out)
        else:
            out[key] = v


def same_summary(sim, up, rel_tol=1e-9):
    """Every summary number that is not timing equal to rel_tol (bit for bit in practice); returns the count."""
    a, b = {}, {}
    flatten(sim, "", a)
    flatten(up, "", b)
    compared = 0
    for k, v in a.items():
        if timing_key(k):
            continue
        check(k in b, f"{k} missing in the distributed summary")
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            check(isinstance(b[k], (int, float)), f"{k}: sim {v}, distributed {b[k]}")
            check(abs(v - b[k]) <= rel_tol * max(1.0, abs(v)), f"{k}: sim {v!r}, distributed {b[k]!r}")
            compared += 1
        else:
            check(v == b[k], f"{k}: sim {v!r}, distributed {b[k]!r}")
    check(compared > 40, f"only {compared} numbers compared")
    check(up["recorder"]["complete"] is True, "the distributed record is not complete")
    check(up["recorder"]["samples_lost"] == 0, "the distributed record lost samples")
    return compared


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


_claimed_domain = []


def private_domain():
    """A domain id of this test's own (as tests/services/process.hpp: 1..99, claimed by the same lock files for the
    process's lifetime, so that two tests running at once never share one; launchers default to 100..199)."""
    if _claimed_domain:
        return _claimed_domain[0][0]
    first = os.getpid() % 99
    for i in range(99):
        candidate = 1 + (first + i) % 99
        try:
            fd = os.open("/tmp/ev4wd-test-domain-%d.lock" % candidate, os.O_CREAT | os.O_RDWR | os.O_CLOEXEC, 0o666)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _claimed_domain.append((candidate, fd))  # fd stays open: the claim lasts as long as this process
        return candidate
    return 1 + first


class Processes:
    """Processes started by this test, each in its own session; stopped (SIGTERM, then SIGKILL) and reaped by PID
    whatever happened."""

    def __init__(self):
        self.procs = []  # (name, Popen)

    def start(self, name, argv, log_path, env=None, prefix=()):
        with open(log_path, "wb") as out:
            p = subprocess.Popen(list(prefix) + list(argv), stdout=out, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        self.procs.append((name, p))
        return p

    def stop(self, grace_s=5.0):
        """SIGTERM to every process still running, SIGKILL after grace_s; returns {name: returncode}."""
        for _, p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.monotonic() + grace_s
        for _, p in self.procs:
            try:
                p.wait(timeout=max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return {name: p.returncode for name, p in self.procs}

    def kill_all(self):
        """SIGKILL to each process's group (its session: what it started, a launcher's services included)."""
        for _, p in self.procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            if p.poll() is None:
                p.wait()


def run(argv, timeout, **kw):
    return subprocess.run(argv, timeout=timeout, capture_output=True, text=True, **kw)


def unit_dir(build):
    """The system unit directory this build installs into (cmake/Install.cmake: the release's, from its systemd.pc;
    /lib/systemd/system on Debian 12, /usr/lib/systemd/system on Debian 13, whose systemd no longer reads /lib)."""
    cache = os.path.join(build, "CMakeCache.txt")
    with open(cache, encoding="utf-8") as f:
        for line in f:
            if line.startswith("EV4WD_INSTALL_UNITDIR:"):
                return line.split("=", 1)[1].strip()
    fail(f"{cache}: no EV4WD_INSTALL_UNITDIR (configure the build with cmake/Install.cmake)")
    return ""


def unit_files(source):
    """The names of the units deploy/systemd installs: each template X.in (cmake/InstallAtPrefix.cmake) becomes X."""
    names = sorted(n[:-len(".in")] for n in os.listdir(os.path.join(source, "deploy/systemd")) if n.endswith(".in"))
    check(names, f"no unit templates (*.in) in {source}/deploy/systemd")
    return names


def in_unit_dir(root, units):
    """`units` (the absolute unit directory) inside the staging root `root`."""
    return os.path.join(root, units.lstrip("/"))


def copy_systemd_units(root, units):
    """The host's systemd units (sysinit.target, multi-user.target, ...) into the staging root's unit
    directory `units`, without replacing ours: systemd-analyze --root loads every dependency from the root, which is
    then a system with systemd and the installed tree."""
    host = units
    if not os.path.exists(os.path.join(host, "sysinit.target")):
        fail(f"{host}/sysinit.target missing: the Debian package systemd is needed (tools/dev installs it)")
    dest = in_unit_dir(root, units)
    os.makedirs(dest, exist_ok=True)
    for name in os.listdir(host):
        src = os.path.join(host, name)
        dst = os.path.join(dest, name)
        if os.path.lexists(dst):
            continue
        if os.path.islink(src):
            os.symlink(os.readlink(src), dst)
        elif os.path.isdir(src):
            shutil.copytree(src, dst, symlinks=True)
        else:
            shutil.copy2(src, dst)


def provide_host_commands(root, unit_dir):
    """The programs the project's units run from other packages (an ExecStart outside /opt/ev4wd, e.g. a daemon of
    a Debian package the services use) copied from this host into the root at the same path, as installing those
    packages would put them there; one this host lacks stays missing, and verify reports it. Returns the copies."""
    copied = []
    for n in sorted(os.listdir(unit_dir)):
        if not n.startswith("ev4wd"):
            continue
        for section, key, value in read_unit(os.path.join(unit_dir, n)):
            if section != "Service" or not key.startswith("Exec") or not value:
                continue
            prog = split_command(value)[0]
            if not prog.startswith("/") or prog.startswith(INSTALLED_PREFIXES):
                continue
            dest = root + prog
            if not os.path.lexists(dest) and os.path.isfile(prog):
                os.makedirs(os.path.dirname(dest), exist_ok=True)
                shutil.copy2(os.path.realpath(prog), dest)
                copied.append(prog)
    return copied


def unit_names(unit_dir, wheels=("fl", "fr", "rl", "rr")):
    """The project's units in unit_dir (ev4wd*), a template as its instances."""
    names = []
    for n in sorted(os.listdir(unit_dir)):
        if not n.startswith("ev4wd"):
            continue
        if "@." in n:
            names += [n.replace("@.", f"@{w}.") for w in wheels]
        else:
            names.append(n)
    return names


def verify_units(root, names, units):
    """systemd-analyze verify of the named units (in the unit directory `units`) with `root` as the filesystem root;
    returns (rc, output)."""
    if shutil.which("systemd-analyze") is None:
        fail("systemd-analyze not found: the Debian package systemd is needed (tools/dev installs it)")
    r = run(["systemd-analyze", "verify", "--root=" + root] + [os.path.join(units, n) for n in names], 120)
    return r.returncode, (r.stdout + r.stderr).strip()


def finish_temp(tmp, ok):
    """Removes a test's temporary folder after a pass (unless EV4WD_TEST_KEEP is set); otherwise says where it is."""
    if ok and not os.environ.get("EV4WD_TEST_KEEP"):
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        log(f"left for inspection: {tmp}")


@contextlib.contextmanager
def workspace(prefix):
    """A test's temporary folder: after a pass it is removed (finish_temp) and PASS is logged; after a skip (exit
    SKIP) it is removed, there being nothing to inspect; after a failure (fail, check, any exception) it is left and
    named. The exit or exception goes on."""
    tmp = tempfile.mkdtemp(prefix=prefix)
    try:
        yield tmp
    except SystemExit as e:
        finish_temp(tmp, e.code == SKIP)
        raise
    except BaseException:
        finish_temp(tmp, False)
        raise
    finish_temp(tmp, True)
    log("PASS")
