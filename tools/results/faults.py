#!/usr/bin/env python3
"""Fault campaigns against the live distributed system (real time), with ev4wd-chaos: the published campaigns of
docs/faults.md. Every number in its generated block comes from the runs this script makes:

  - every single wheel killed at the worst moment of the ISO 3888-1 double lane change at 80 km/h (mid-transition,
    both mu), against a fault-free real-time run of the same scenario;
  - two wheels killed at once: one side, one axle, a diagonal (high mu);
  - the degraded-mode policies (mz-first, fx-first, proportional) with fl and rl killed on accel-lanechange-decel;
  - a random kill/restart campaign of the wheels in one long real-time run (--cycles, default 100);
  - a seeded 20-fault campaign of every kind (restart, stop, torque lost, torque stuck, derating);
  - the allocator killed, and hung;
  - detection + reaction against the ISO 26262 fault tolerant time interval of a torque fault (~100 ms).

Writes docs/faults.md's block between <!-- results:faults --> and <!-- /results:faults --> and docs/img/faults-*.png.

usage: tools/results/faults.py [--build build] [--out out/faults] [--cycles 100] [--strategy static-qp] [--reuse]
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WHEELS = ["fl", "fr", "rl", "rr"]
FTTI_MS = 100.0


def replace_block(doc_path, begin, end, lines):
    """Writes `lines` (which start with `begin` and end with `end`) over that block of the doc, or appends them."""
    with open(doc_path, encoding="utf-8") as f:
        doc = f.read()
    block = "\n".join(lines)
    if begin in doc and end in doc:
        doc = doc[:doc.index(begin)] + block + doc[doc.index(end) + len(end):]
    else:
        doc = doc.rstrip("\n") + "\n\n" + block + "\n"
    with open(doc_path, "w", encoding="utf-8") as f:
        f.write(doc)
    print(f"wrote {doc_path}")


def run(cmd, log):
    with open(log, "w") as f:
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def campaign(args, name, spec):
    """Runs one campaign (spec: the campaign as a dict; JSON is YAML) and its report; returns report.json."""
    out = os.path.join(args.out, name)
    if not (args.reuse and os.path.exists(os.path.join(out, "chaos.json"))):
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
    path = os.path.join(out + ".yaml")
    with open(path, "w") as f:
        json.dump(spec, f, indent=1)
    chaos = os.path.join(args.build, "bin", "ev4wd-chaos")
    t0 = time.time()
    rc = 0
    if not (args.reuse and os.path.exists(os.path.join(out, "chaos.json"))):
        rc = run([chaos, "run", path, "--out", out, "--bin-dir", os.path.join(args.build, "bin")], out + ".log")
    run([chaos, "report", out], out + "-report.log")
    with open(os.path.join(out, "report.json")) as f:
        rep = json.load(f)
    rep["_dir"] = out
    rep["_rc"] = rc
    try:  # the services' deadline-miss rate over the run: how much the machine let them keep the period
        with open(os.path.join(out, "run", "summary.json")) as f:
            rep["_miss"] = 100.0 * json.load(f)["realtime"]["deadline_miss_rate"]
    except (OSError, KeyError, ValueError):
        rep["_miss"] = None
    print(f"{name}: rc {rc}, {time.time() - t0:.0f} s, {rep['wheel_faults_detected']}/{rep['wheel_faults']} detected, "
          f"{rep['rejoined']}/{rep['restarts_and_stops']} back, {rep['leftover_processes']} left, "
          f"{rep['crashes']} crashes", flush=True)
    return rep


def read_trace(path):
    with open(path) as f:
        r = csv.reader(f)
        names = next(r)
        cols = {n: [] for n in names}
        for row in r:
            if len(row) != len(names):
                continue
            for n, v in zip(names, row):
                cols[n].append(float(v))
    return cols


def window_peaks(tr, t0, t1, path_y=None):
    t = tr["t_s"]
    yaw = spd = 0.0
    for i, ti in enumerate(t):
        if t0 <= ti < t1:
            yaw = max(yaw, abs(tr["yaw_rate_rad_s"][i] - tr["yaw_rate_ref_rad_s"][i]))
            spd = max(spd, abs(tr["vx_ref_m_s"][i] - tr["vx_m_s"][i]) * 3.6)
    return yaw, spd


def mid_transition_s(args, scenario):
    """The moment the vehicle is half way through the first lane transition (ev4wd-sim, all wheels)."""
    out = os.path.join(args.out, "sim-" + scenario)
    subprocess.run([os.path.join(args.build, "bin", "ev4wd-sim"), "--scenario", scenario, "--strategy", args.strategy,
                    "--out", out, "--trace-every", "1"], check=True, stdout=subprocess.DEVNULL)
    tr = read_trace(os.path.join(out, "trace.csv"))
    y = tr["y_m"]
    # the first transition: y rises to its first plateau (the largest |y| of the run's first half)
    half = len(y) // 2
    peak = max(y[:half], key=abs)
    for i, v in enumerate(y):
        if abs(v) >= 0.5 * abs(peak):
            return round(tr["t_s"][i], 3)
    raise RuntimeError(scenario + ": no lane transition")


def baseline(args, scenario, duration=0):
    out = os.path.join(args.out, "baseline-" + scenario)
    if args.reuse and os.path.exists(os.path.join(out, "trace.csv")):
        return read_trace(os.path.join(out, "trace.csv"))
    shutil.rmtree(out, ignore_errors=True)
    cmd = [os.path.join(args.build, "bin", "ev4wd-launch"), "--mode", "realtime", "--scenario", scenario,
           "--strategy", args.strategy, "--out", out, "--trace-every", "1"]
    if duration:
        cmd += ["--duration", str(duration)]
    run(cmd, out + ".log")
    return read_trace(os.path.join(out, "trace.csv"))


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def excl(f):
    """The exclusion latency, or why there is none: the wheel was already out (a stall before the fault)."""
    if f.get("already_excluded") and f.get("exclusion_ms") is None:
        return "out before the fault"
    return f1(f.get("exclusion_ms"))


def f1(v, p=1):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{p}f}"


def pct(values, q):
    v = sorted(x for x in values if x is not None)
    if not v:
        return None
    k = max(0, min(len(v) - 1, math.ceil(q * len(v)) - 1))
    return v[k]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "faults"))
    ap.add_argument("--cycles", type=int, default=100)
    ap.add_argument("--strategy", default="static-qp")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "faults.md"))
    ap.add_argument("--reuse", action="store_true",
                    help="keep campaigns already run in --out (their records), rerun only the reports and the doc")
    args = ap.parse_args()
    args.build = os.path.abspath(args.build)
    args.out = os.path.abspath(args.out)
    os.makedirs(args.out, exist_ok=True)
    started = time.time()
    load0 = load_average()
    lines = []
    det_react = []  # (what, ms) for the ISO 26262 table

    # 1. Single wheel at mid-transition of the double lane change, both mu.
    single = {}
    for scen in ["dlc-80-high-mu", "dlc-80-low-mu"]:
        t_mid = mid_transition_s(args, scen)
        base = baseline(args, scen)
        for w in WHEELS:
            rep = campaign(args, f"dlc-{scen.replace('dlc-80-', '')}-{w}", {
                "name": f"{scen} {w} killed mid-transition",
                "system": {"scenario": scen, "strategy": args.strategy},
                "faults": [{"at": t_mid, "kind": "kill", "target": "wheel-" + w}]})
            f = rep["faults"][0] if rep["faults"] else {}
            by, bs = window_peaks(base, t_mid, t_mid + 3.0)
            single[(scen, w)] = (t_mid, f, by, bs, rep)
            if f.get("detection_reaction_ms") is not None:
                det_react.append(("single wheel killed, DLC", f["detection_reaction_ms"]))
    lines += ["### Every single wheel killed mid-transition of the double lane change at 80 km/h",
              "",
              f"ISO 3888-1 course at 80 km/h, {args.strategy}, real time; the wheel's process is killed (SIGKILL) "
              "when the vehicle is half way through the first lane transition (time from an ev4wd-sim run of the "
              "same scenario). Peaks over the 3 s after the fault; 'no fault' is a fault-free real-time run of the "
              "same scenario over the same window.",
              "",
              "| scenario | wheel | t s | excluded ms | liveliness ms | peak yaw-rate err rad/s (no fault) | "
              "peak lateral dev. m | peak speed err km/h (no fault) | peak Fx / Mz unalloc. N, N m | deadline misses % |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    worst_high = 0.0
    for (scen, w), (t_mid, f, by, bs, rep) in single.items():
        if scen.endswith("high-mu") and f.get("peak_yaw_rate_error_rad_s") is not None:
            worst_high = max(worst_high, f["peak_yaw_rate_error_rad_s"])
        lines.append(f"| {scen} | {w} | {t_mid:.3f} | {excl(f)} | {f1(f.get('liveliness_loss_ms'))} | "
                     f"{f1(f.get('peak_yaw_rate_error_rad_s'), 4)} ({by:.4f}) | "
                     f"{f1(f.get('peak_lateral_deviation_m'), 3)} | {f1(f.get('peak_speed_error_kmh'), 2)} ({bs:.2f}) | "
                     f"{f1(f.get('peak_fx_unallocated_n'), 0)} / {f1(f.get('peak_mz_unallocated_nm'), 0)} | "
                     f"{f1(rep.get('_miss'))} |")
    lines += ["", f"Largest yaw-rate error after a single-wheel loss at high mu: **{worst_high:.4f} rad/s** "
              f"(goal <= 0.05 rad/s).", ""]

    # 2. Two wheels at once (high mu).
    pairs = [("one side (left)", ["fl", "rl"]), ("one side (right)", ["fr", "rr"]), ("front axle", ["fl", "fr"]),
             ("rear axle", ["rl", "rr"]), ("diagonal fl+rr", ["fl", "rr"]), ("diagonal fr+rl", ["fr", "rl"])]
    scen = "dlc-80-high-mu"
    t_mid = single[(scen, "fl")][0]
    lines += ["### Two wheels killed at once (double lane change, high mu, mid-transition)", "",
              "| pair | wheels | excluded ms (each) | peak yaw-rate err rad/s | peak lateral dev. m | peak speed err km/h | "
              "peak Fx / Mz unalloc. N, N m | deadline misses % |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, ws in pairs:
        rep = campaign(args, "dlc-pair-" + "-".join(ws), {
            "name": f"{scen} {'+'.join(ws)} killed mid-transition",
            "system": {"scenario": scen, "strategy": args.strategy},
            "faults": [{"at": t_mid, "kind": "kill", "target": "wheel-" + w} for w in ws]})
        fs = rep["faults"]
        ex_each = " / ".join(excl(f) for f in fs)
        # both faults are sent within a millisecond: the window of the second holds the effects of both
        f = fs[-1] if fs else {}
        for x in fs:
            if x.get("detection_reaction_ms") is not None:
                det_react.append(("two wheels killed, DLC", x["detection_reaction_ms"]))
        lines.append(f"| {label} | {'+'.join(ws)} | {ex_each} | {f1(f.get('peak_yaw_rate_error_rad_s'), 4)} | "
                     f"{f1(f.get('peak_lateral_deviation_m'), 3)} | {f1(f.get('peak_speed_error_kmh'), 2)} | "
                     f"{f1(f.get('peak_fx_unallocated_n'), 0)} / {f1(f.get('peak_mz_unallocated_nm'), 0)} | "
                     f"{f1(rep.get('_miss'))} |")
    lines.append("")

    # 3. The degraded-mode policies: fl and rl killed on accel-lanechange-decel.
    lines += ["### Degraded-mode policies: fl and rl killed at 1.0 s on accel-lanechange-decel", "",
              f"{args.strategy}, real time, to the end of the run (19 s after the kill); means over that time. The "
              "motion controller's reference governor acts in every case (AllocatorStatus degraded and saturated).",
              "", "| policy | mean Fx unalloc. N | mean Mz unalloc. N m | mean speed lag km/h | peak yaw-rate err rad/s |"
              " peak lateral dev. m |", "| --- | --- | --- | --- | --- | --- |"]
    for policy in ["mz-first", "fx-first", "proportional"]:
        rep = campaign(args, "policy-" + policy, {
            "name": f"fl+rl killed, {policy}",
            "system": {"scenario": "accel-lanechange-decel", "strategy": args.strategy,
                       "args": ["--degraded-policy", policy]},
            "faults": [{"at": 1.0, "kind": "kill", "target": "wheel-fl"},
                       {"at": 1.0, "kind": "kill", "target": "wheel-rl"}]})
        tr = read_trace(os.path.join(rep["_dir"], "run", "trace.csv"))
        idx = [i for i, t in enumerate(tr["t_s"]) if t >= 1.1]
        n = max(1, len(idx))
        mfx = sum(abs(tr["fx_unallocated_n"][i]) for i in idx) / n
        mmz = sum(abs(tr["mz_unallocated_nm"][i]) for i in idx) / n
        lag = sum((tr["vx_ref_m_s"][i] - tr["vx_m_s"][i]) * 3.6 for i in idx) / n
        yaw = max((abs(tr["yaw_rate_rad_s"][i] - tr["yaw_rate_ref_rad_s"][i]) for i in idx), default=float("nan"))
        lat = rep["faults"][-1].get("peak_lateral_deviation_m") if rep["faults"] else None
        lines.append(f"| {policy} | {mfx:.0f} | {mmz:.0f} | {lag:.2f} | {yaw:.4f} | {f1(lat, 3)} (first 3 s) |")
    lines.append("")

    # 4. The long random kill/restart campaign.
    cycles = args.cycles
    duration = 3.0 + cycles * 1.5 + 5.0
    rep = campaign(args, f"random-{cycles}", {
        "name": f"{cycles} random wheel kill/restart cycles",
        "system": {"scenario": "wltc-class3b", "strategy": args.strategy, "duration": duration},
        "random": {"seed": 2026, "count": cycles, "kinds": ["restart"],
                   "targets": ["wheel-fl", "wheel-fr", "wheel-rl", "wheel-rr"], "start": 3.0, "end": duration - 3.0,
                   "min_spacing": 1.2, "max_spacing": 1.8, "restart_delay": 0.3, "settle": 1.0}})
    rj = [f.get("rejoin_ms") for f in rep["faults"]]
    ex = [f.get("exclusion_ms") for f in rep["faults"]]
    lv = [f.get("liveliness_loss_ms") for f in rep["faults"]]
    for x in ex:
        if x is not None:
            det_react.append(("random kill/restart", x + 1.0))
    over_1s = sum(1 for x in rj if x is None or x > 1000.0)
    d = rep["distributions"]
    big = [(p["service"], p["pid"], p["rss_growth_kb"], p["fd_growth"]) for p in
           json.load(open(os.path.join(rep["_dir"], "chaos.json")))["processes"] if p["growth_observed_s"] >= 1.0]
    worst = max(big, key=lambda x: x[2]) if big else ("-", 0, 0, 0)
    lines += [f"### {cycles} random wheel kill/restart cycles in one real-time run", "",
              f"wltc-class3b, first {duration:.0f} s, {args.strategy}; seed 2026: a wheel (drawn) is killed every "
              "1.2-1.8 s and started again 0.3 s later with its own command line and environment (as systemd "
              "would); a wheel is not struck again within 1.3 s of its restart.", "",
              "| quantity | value |", "| --- | --- |",
              f"| faults injected / planned | {rep['faults_injected']} / {rep['faults_planned']} |",
              f"| excluded from the allocation (detected) | {rep['wheel_faults_detected']} / {rep['wheel_faults']} |",
              f"| taken back after the restart | {rep['rejoined']} / {rep['restarts_and_stops']} "
              f"(over 1 s or never: {over_1s}) |",
              f"| restart -> taken back, ms: p50 / p99 / max | {f1(pct(rj, .5), 0)} / {f1(pct(rj, .99), 0)} / "
              f"{f1(pct(rj, 1.0), 0)} |",
              f"| fault -> excluded, ms: p50 / p99 / max | {f1(pct(ex, .5))} / {f1(pct(ex, .99))} / {f1(pct(ex, 1.0))} |",
              f"| fault -> liveliness lost, ms: p50 / p99 / max | {f1(pct(lv, .5))} / {f1(pct(lv, .99))} / "
              f"{f1(pct(lv, 1.0))} |",
              f"| peak yaw-rate error rad/s: p50 / max | {f1(d.get('peak_yaw_rate_error_rad_s', {}).get('p50'), 4)} / "
              f"{f1(d.get('peak_yaw_rate_error_rad_s', {}).get('max'), 4)} |",
              f"| processes left running | {rep['leftover_processes']} |",
              f"| crashes | {rep['crashes']} |",
              f"| incomplete records | {rep['incomplete_records']} (recorder complete: {rep['record_complete']}) |",
              f"| largest RSS growth of a process (from 5 s of the run and 2 s of its life, to its end) | {worst[2]} kB ({worst[0]}, "
              f"pid {worst[1]}) |",
              f"| largest descriptor growth | {rep['fd_growth_max']} |", ""]
    png = os.path.join(rep["_dir"], "report-trace.png")
    os.makedirs(os.path.join(ROOT, "docs", "img"), exist_ok=True)
    if os.path.exists(png):
        shutil.copy(png, os.path.join(ROOT, "docs", "img", "faults-random-trace.png"))
        shutil.copy(os.path.join(rep["_dir"], "report-latency.png"),
                    os.path.join(ROOT, "docs", "img", "faults-random-latency.png"))
        lines += ["![random campaign](img/faults-random-trace.png)", "",
                  "![random campaign latencies](img/faults-random-latency.png)", ""]
    long_rep = rep

    # 5. A seeded 20-fault campaign of every kind.
    rep = campaign(args, "mixed-20", {
        "name": "20 faults of every kind, seed 11",
        "system": {"scenario": "wltc-class3b", "strategy": args.strategy, "duration": 40},
        "random": {"seed": 11, "count": 20, "kinds": ["restart", "stop", "torque-lost", "torque-stuck", "derate"],
                   "start": 2.0, "end": 37.0, "min_spacing": 1.0, "max_spacing": 2.0, "restart_delay": 0.3,
                   "stop_duration": 0.1, "fault_duration": 0.5, "derate_fraction": 0.5, "settle": 1.0}})
    for f in rep["faults"]:
        if f.get("detection_reaction_ms") is not None:
            det_react.append((f"{f['fault']} (mixed campaign)", f["detection_reaction_ms"]))
    lines += ["### A seeded 20-fault campaign of every kind", "",
              "wltc-class3b, first 40 s; seed 11: restart, stop (0.1 s), torque lost, torque stuck, derating to 50 % "
              "(0.5 s each).", "",
              "| # | fault | target | t s | excluded ms | liveliness ms | reported ms | rejoin ms | peak yaw-rate err rad/s | "
              "peak speed err km/h | peak Fx unalloc. N |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for f in rep["faults"]:
        lines.append(f"| {f['index']} | {f['fault']} | {f['target']} | {f['run_s']:.3f} | {excl(f)} | "
                     f"{f1(f.get('liveliness_loss_ms'))} | {f1(f.get('reported_ms'))} | {f1(f.get('rejoin_ms'), 0)} | "
                     f"{f1(f.get('peak_yaw_rate_error_rad_s'), 4)} | {f1(f.get('peak_speed_error_kmh'), 2)} | "
                     f"{f1(f.get('peak_fx_unallocated_n'), 0)} |")
    lines += ["", f"Detected {rep['wheel_faults_detected']} of {rep['wheel_faults']}; taken back {rep['rejoined']} of "
              f"{rep['restarts_and_stops']}; left running {rep['leftover_processes']}; crashes {rep['crashes']}; "
              f"incomplete records {rep['incomplete_records']}.", ""]

    # 6. The allocator killed and hung.
    lines += ["### The allocator killed and hung", "",
              "accel-lanechange-decel, fault at 2.0 s. The wheels have no commands any more: each goes to its safe "
              "state after its command timeout (5 periods) and ramps to zero torque (\"The safe-state ramp\" below); "
              "the launcher ends "
              "the run with the reason.", "",
              "| fault | wheels at zero torque | last allocator status -> every wheel at zero torque, ms | run ended by |",
              "| --- | --- | --- | --- |"]
    for kind, extra in [("kill", {}), ("stop", {"duration": 2.0})]:
        fault = {"at": 2.0, "kind": kind, "target": "allocator"}
        fault.update(extra)
        rep = campaign(args, "allocator-" + kind, {
            "name": f"allocator {kind}", "system": {"scenario": "accel-lanechange-decel", "strategy": args.strategy,
                                                     "duration": 6}, "faults": [fault]})
        f = rep["faults"][0] if rep["faults"] else {}
        # the reason as the launcher gives it, without this machine's paths
        reason = (rep.get("run_fault") or "its end").replace(args.out + "/", "").replace(ROOT + "/", "")
        if f.get("zero_torque_after_last_command_ms") is not None:
            det_react.append((f"allocator {kind} (wheels to zero torque)", f["zero_torque_after_last_command_ms"]))
        lines.append(f"| {kind}{' 2 s (SIGSTOP)' if kind == 'stop' else ' (SIGKILL)'} | {f.get('wheels_at_zero_torque', '-')} "
                     f"| {f1(f.get('zero_torque_after_last_command_ms'))} | {reason} |")
    lines.append("")

    # 7. ISO 26262.
    groups = {}
    for what, v in det_react:
        groups.setdefault(what, []).append(v)
    lines += ["### Detection + reaction against the fault tolerant time interval", "",
              f"FTTI of a torque fault: of the order of {FTTI_MS:.0f} ms. Wheel faults: detection is the allocator "
              "leaving the wheel out, the reaction the next command without it (one period, 1 ms); a lost allocator: "
              "from its last command to every wheel at zero torque.", "",
              "| faults | n | p50 ms | p99 ms | max ms | margin to 100 ms at max |", "| --- | --- | --- | --- | --- | --- |"]
    for what, v in groups.items():
        mx = pct(v, 1.0)
        lines.append(f"| {what} | {len(v)} | {f1(pct(v, .5))} | {f1(pct(v, .99))} | {f1(mx)} | {f1(FTTI_MS - mx)} |")
    loads = []
    for d in os.listdir(args.out):
        cj = os.path.join(args.out, d, "chaos.json")
        if os.path.exists(cj):
            la = json.load(open(cj)).get("load_average") or {}
            loads += [v for v in (la.get("start"), la.get("end")) if v is not None]
    wall = "" if args.reuse else f"All campaigns: {time.time() - started:.0f} s wall on {os.cpu_count()} cores. "
    lines += ["", wall + f"The machine was shared with other work: the 1-minute load average at the campaigns' starts "
              f"and ends ranged from {min(loads, default=float('nan')):.1f} to {max(loads, default=float('nan')):.1f} "
              f"on {os.cpu_count()} cores (each campaign's report.md gives its own).", ""]

    block = "\n".join(lines)
    with open(args.doc) as f:
        text = f.read()
    a = text.index("<!-- results:faults -->") + len("<!-- results:faults -->")
    b = text.index("<!-- /results:faults -->")
    with open(args.doc, "w") as f:
        f.write(text[:a] + "\n" + block + "\n" + text[b:])
    print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
