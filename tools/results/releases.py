#!/usr/bin/env python3
"""The same numbers on two Debian releases: runs ev4wd-sim on every built-in scenario with the strategies whose
results the docs print, and ev4wd-optref's Ipopt allocation at a few points, on the release this runs on (`run`);
then compares two such runs (`compare`) and writes docs/releases.md.

Physics and energy keys are compared; the machine's keys (wall time, solve times, real-time factor) are not. A
figure "agrees to the printed precision" when the two values round to the same 6 significant digits (the docs print
at most 6); the table gives the largest relative difference of each run either way.

usage: tools/results/releases.py run --build build --out out/releases/deb12 [--reuse]
       tools/results/releases.py compare out/releases/deb12 out/releases/deb13 [--doc docs/releases.md]
"""
import argparse
import json
import math
import os
import platform
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = ["nedc", "wltc-class3b", "accel-lanechange-decel", "lanechange-80-high-mu", "lanechange-80-low-mu",
             "dlc-80-high-mu", "dlc-80-low-mu", "slc-paper-high-mu", "slc-paper-low-mu"]
STRATEGIES = ["even", "static-qp", "mpc-motor", "mpc-total", "twuo", "mpca-slip"]
# Ipopt in the loop: the short maneuvers only (a drive cycle takes minutes).
IPOPT_STRATEGY = "mpca-slip-ipopt"
IPOPT_SCENARIOS = ["lanechange-80-high-mu", "slc-paper-low-mu"]
# ev4wd-optref's loss-minimising allocation (Ipopt): speed m/s, Fx N, Mz N m.
POINTS = [(13.9, 500.0, 300.0), (27.8, 800.0, -300.0), (5.0, -800.0, 150.0)]
PACKAGES = ["libc6", "libstdc++6", "coinor-libipopt-dev", "cyclonedds-dev", "libeigen3-dev", "libspdlog-dev"]
SIGNIFICANT = 6
# Below this magnitude a figure is zero to any precision a doc prints (e.g. an unallocated moment of 6e-14 N m).
ZERO = 1e-9


def machine_key(k):
    return (k in ("wall_s", "realtime_factor", "mode", "iterations") or k.startswith("solve_time_us")
            or "wall" in k or k.endswith("_us") or k.startswith("launcher") or k.startswith("recorder"))


def flatten(obj, prefix=""):
    """Numeric leaves of a JSON value as {dotted.key: float}."""
    out = {}
    if isinstance(obj, dict):
        for k, v in obj.items():
            if machine_key(k):
                continue
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}{i}."))
    elif isinstance(obj, bool):
        out[prefix[:-1]] = float(obj)
    elif isinstance(obj, (int, float)):
        out[prefix[:-1]] = float(obj)
    return out


def release():
    return platform.freedesktop_os_release().get("PRETTY_NAME", "unknown")


def package_versions():
    out = {}
    for p in PACKAGES:
        r = subprocess.run(["dpkg-query", "-W", "-f=${Version}", p], capture_output=True, text=True)
        out[p] = r.stdout.strip() if r.returncode == 0 else "not installed"
    return out


def cmd_run(args):
    sim = os.path.join(args.build, "bin", "ev4wd-sim")
    optref = os.path.join(args.build, "bin", "ev4wd-optref")
    os.makedirs(args.out, exist_ok=True)
    results = {}
    runs = [(sc, st) for st in STRATEGIES for sc in SCENARIOS] + [(sc, IPOPT_STRATEGY) for sc in IPOPT_SCENARIOS]
    for sc, st in runs:
        out = os.path.join(args.out, f"{sc}-{st}")
        if not (args.reuse and os.path.exists(os.path.join(out, "summary.json"))):
            subprocess.run([sim, "--scenario", sc, "--strategy", st, "--out", out, "--no-trace", "--log-level",
                            "warn"], check=True)
        with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
            results[f"sim {sc} {st}"] = json.load(f)
        print(f"{sc} {st}: {results[f'sim {sc} {st}'].get('energy_kj')} kJ", flush=True)
    for speed, fx, mz in POINTS:
        r = subprocess.run([optref, "point", f"--speed={speed}", f"--fx={fx}", f"--mz={mz}"], check=True,
                           capture_output=True, text=True)
        results[f"optref point {speed} {fx} {mz}"] = json.loads(r.stdout)
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    manifest = {"release": release(), "packages": package_versions(), "results": results,
                "commit": commit.stdout.strip() if commit.returncode == 0 else "unknown"}
    with open(os.path.join(args.out, "releases.json"), "w", encoding="utf-8") as f:
        json.dump(manifest, f, indent=1, sort_keys=True)
    print(f"wrote {os.path.join(args.out, 'releases.json')}")


def rounded(x):
    if abs(x) < ZERO:
        return 0.0
    if not math.isfinite(x):
        return x
    return float(f"{x:.{SIGNIFICANT - 1}e}")


def rel(a, b):
    if a == b or max(abs(a), abs(b)) < ZERO:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def cmd_compare(args):
    docs = []
    for d in (args.a, args.b):
        with open(os.path.join(d, "releases.json"), encoding="utf-8") as f:
            docs.append(json.load(f))
    a, b = docs
    rows = []
    moved = []
    for name in sorted(set(a["results"]) | set(b["results"])):
        if name not in a["results"] or name not in b["results"]:
            rows.append((name, "missing on one side", "", ""))
            continue
        fa, fb = flatten(a["results"][name]), flatten(b["results"][name])
        keys = sorted(set(fa) & set(fb))
        identical = sum(1 for k in keys if fa[k] == fb[k])
        worst_key, worst = "", 0.0
        for k in keys:
            r = rel(fa[k], fb[k])
            if r > worst:
                worst_key, worst = k, r
            if rounded(fa[k]) != rounded(fb[k]):
                moved.append((name, k, fa[k], fb[k], r))
        energy = a["results"][name].get("energy_kj")
        energy_b = b["results"][name].get("energy_kj")
        e = f"{energy:.3f} / {energy_b:.3f}" if energy is not None and energy_b is not None else ""
        rows.append((name, f"{identical} of {len(keys)}", f"{worst:.1e}" + (f" ({worst_key})" if worst_key else ""),
                     e))
    lines = [
        "# The same numbers on Debian 12 and Debian 13",
        "",
        "Generated by `tools/results/releases.py compare` from two `tools/results/releases.py run` folders, one made",
        "on each release from the same commit (docs/deploy.md: the package of each release). Physics and energy keys",
        "of summary.json and of `ev4wd-optref point` are compared; the machine's keys (wall and solve times) are not.",
        f"A figure agrees to the printed precision when both round to the same {SIGNIFICANT} significant digits",
        f"(magnitudes below {ZERO:g} count as zero, here and in the relative differences).",
        "",
        f"| | A | B |",
        "| --- | --- | --- |",
        f"| release | {a['release']} | {b['release']} |",
        f"| commit | {a.get('commit', 'not recorded')} | {b.get('commit', 'not recorded')} |",
    ]
    for p in PACKAGES:
        lines.append(f"| {p} | {a['packages'].get(p, '')} | {b['packages'].get(p, '')} |")
    lines += ["", "| run | keys bit-identical | largest relative difference (key) | energy kJ, A / B |",
              "| --- | --- | --- | --- |"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} |" for r in rows]
    lines += ["", "Reproduce: on each release, `tools/dev build && tools/results/releases.py run --out DIR`; then",
              "`tools/results/releases.py compare DIR12 DIR13 --doc docs/releases.md`."]
    lines += ["", f"Figures that differ at {SIGNIFICANT} significant digits: {len(moved)}."]
    if moved:
        lines += ["", "| run | key | A | B | relative |", "| --- | --- | --- | --- | --- |"]
        lines += [f"| {m[0]} | {m[1]} | {m[2]:.9g} | {m[3]:.9g} | {m[4]:.1e} |" for m in moved[:60]]
        if len(moved) > 60:
            lines.append(f"| ... {len(moved) - 60} more | | | | |")
    text = "\n".join(lines) + "\n"
    if args.doc:
        with open(args.doc, "w", encoding="utf-8") as f:
            f.write(text)
        print(f"wrote {args.doc}")
    else:
        sys.stdout.write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--build", default=os.path.join(ROOT, "build"))
    r.add_argument("--out", required=True)
    r.add_argument("--reuse", action="store_true", help="keep the runs whose folder already holds a summary.json")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--doc")
    args = ap.parse_args()
    cmd_run(args) if args.cmd == "run" else cmd_compare(args)


if __name__ == "__main__":
    main()
