#!/usr/bin/env python3
"""A service's own stall: the allocator (and the plant, motion) stopped with SIGSTOP, then SIGCONT, on the live system.

Each run is the live real-time system (ev4wd-chaos, as tools/results/faults.py) on accel-lanechange-decel with
static-qp for 4.5 s, one service stopped at 3.0 s: the allocator for 150, 40 and 400 ms (400 ms is beyond the
launcher's 200 ms hang timeout), the plant and motion for 120 ms, and the allocator for 150 ms with wheel rl killed
50 ms into its stall. Per run, from ev4wd-chaos report and summary.json: the stall the stopped service measured itself
(realtime.own_stalls: the gap, its steps, how long it took to catch up the ticks it missed), the wheels in their safe
state, the healthy wheels excluded because of the stop (from the stop to 200 ms after SIGCONT), the liveliness losses
and readmissions the allocator declared in that window, the time from SIGCONT until every wheel was allocated and
commanded again, how the run ended, and the deadline-miss rate (how much the machine let the services keep the
period).

Writes docs/faults.md's block between <!-- results:own-stall --> and <!-- /results:own-stall -->.

usage: tools/results/own_stall.py [--build build] [--out out/own-stall] [--reps 10] [--cases a150,a40,...] [--reuse]
"""
import argparse
import json
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import faults  # noqa: E402  (its campaign runner and load average)

ROOT = faults.ROOT
BEGIN, END = "<!-- results:own-stall -->", "<!-- /results:own-stall -->"
AT_S = 3.0
DURATION_S = 4.5
# name: (target, stop s, also kill this wheel 50 ms into the stop)
CASES = {
    "a150": ("allocator", 0.15, None),
    "a40": ("allocator", 0.04, None),
    "a400": ("allocator", 0.40, None),
    "a150-kill-rl": ("allocator", 0.15, "wheel-rl"),
    "p120": ("plant", 0.12, None),
    "m120": ("motion", 0.12, None),
}


def losses_in(summary, first, last, skip=()):
    """Liveliness losses and readmissions the allocator declared with their step in [first, last]."""
    n = 0
    wheels = summary.get("realtime", {}).get("allocator_wheels", {}).get("wheels", {})
    for w, v in wheels.items():
        if w in skip:
            continue
        n += sum(1 for e in v.get("loss_events", []) if first <= e["step"] <= last)
        n += sum(1 for e in v.get("rejoins", []) if first <= e["excluded_step"] <= last)
    return n


def own_stall(summary, service, fault):
    steps = fault.get("own_stall_steps")
    for s in summary.get("realtime", {}).get("own_stalls", {}).get(service, {}).get("stalls", []):
        if steps and [s["step_before"], s["step_resumed"]] == steps:
            return s
    return None


def one(args, case, rep):
    target, stop_s, kill = CASES[case]
    spec = {"name": f"{case} rep {rep}",
            "system": {"scenario": "accel-lanechange-decel", "strategy": "static-qp", "duration": DURATION_S},
            "faults": [{"at": AT_S, "kind": "stop", "target": target, "duration": stop_s}]}
    if kill:
        spec["faults"].append({"at": AT_S + 0.05, "kind": "kill", "target": kill})
    for attempt in range(3):  # a run the launcher refused (its domain busy with another system) is run again
        r = faults.campaign(args, f"{case}-{rep:02d}", spec)
        path = os.path.join(r["_dir"], "run", "summary.json")
        if os.path.exists(path):
            break
        print(f"{case} {rep}: no summary (attempt {attempt + 1}), again", flush=True)
    else:
        raise RuntimeError(f"{case} {rep}: no run in 3 attempts")
    with open(path) as f:
        summary = json.load(f)
    with open(os.path.join(r["_dir"], "chaos.json")) as f:
        load = (json.load(f).get("load_average") or {})
    f = next((x for x in r["faults"] if x["target"] == target), {})
    st = own_stall(summary, target, f)
    row = {"case": case, "rep": rep, "own_ms": f.get("own_stall_ms"), "steps": f.get("own_stall_steps"),
           "catch_up_ms": st.get("catch_up_ms") if st else None, "safe": f.get("wheels_in_safe_state"),
           "excluded": f.get("healthy_wheels_excluded"), "full_ms": f.get("full_allocation_after_resume_ms"),
           "run_fault": r.get("run_fault"), "miss": r.get("_miss"), "losses": None, "killed_excluded": None,
           "load": [x for x in (load.get("start"), load.get("end")) if x is not None]}
    if st:
        skip = (kill.split("-")[1],) if kill else ()
        row["losses"] = losses_in(summary, st["step_before"], st["step_resumed"] + 200, skip)
    if kill:
        k = next((x for x in r["faults"] if x["target"] == kill), {})
        wk = summary.get("realtime", {}).get("allocator_wheels", {}).get("wheels", {}).get(kill.split("-")[1], {})
        row["killed_excluded"] = bool(k.get("detected")) and not wk.get("allocated_at_end", True)
    print(f"{case} {rep}: {row}", flush=True)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "own-stall"))
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--reuse", action="store_true", help="keep the runs already in --out")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "faults.md"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = [one(args, c, i) for c in args.cases.split(",") for i in range(args.reps)]

    loads = [x for r in rows for x in r["load"]] or [float("nan")]
    lines = [BEGIN, "",
             f"Generated by `tools/results/own_stall.py` ({args.reps} real-time runs per case, accel-lanechange-decel, "
             f"static-qp, {DURATION_S:g} s, the stop at {AT_S:g} s; the machine's 1-minute load average at the runs' "
             f"starts and ends {min(loads):g} to {max(loads):g} on {os.cpu_count()} cores, chaos.json). Per case: runs in which no healthy wheel was excluded (AllocatorStatus, "
             "from the stop to 200 ms after SIGCONT) and the allocator declared no liveliness loss and applied no "
             "readmission in that window; the stall the stopped service measured (realtime.own_stalls), its catch-up; "
             "the time from SIGCONT to every wheel allocated and commanded again; how the runs ended.", "",
             "| case | runs | no healthy wheel excluded | no loss / readmission declared | own stall ms p50 (min - max) "
             "| catch-up ms p50 (max) | full allocation after SIGCONT ms p50 (max) | within 10 ms | wheels in safe "
             "state (min - max) | ended by | deadline misses % p50 |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def med(xs):
        xs = [x for x in xs if x is not None]
        return statistics.median(xs) if xs else None

    for c in args.cases.split(","):
        rs = [r for r in rows if r["case"] == c]
        own = [r["own_ms"] for r in rs if r["own_ms"] is not None]
        cu = [r["catch_up_ms"] for r in rs if r["catch_up_ms"] is not None]
        full = [r["full_ms"] for r in rs if r["full_ms"] is not None]
        safe = [r["safe"] for r in rs if r["safe"] is not None]
        ended = sorted({"hang watchdog" if r["run_fault"] and "hung" in r["run_fault"] else
                        (r["run_fault"] or "its end") for r in rs})
        target, stop_s, kill = CASES[c]
        name = f"{target} stopped {stop_s * 1e3:.0f} ms" + (f", {kill} killed 50 ms into it" if kill else "")
        kill_note = ""
        if kill:
            kill_note = f"; {kill} excluded and lost in {sum(1 for r in rs if r['killed_excluded'])} of {len(rs)}"
        lines.append(
            f"| {name} | {len(rs)} | {sum(1 for r in rs if r['excluded'] == 0)} | "
            f"{sum(1 for r in rs if r['losses'] == 0)}{kill_note} | "
            f"{faults.f1(med(own))} ({faults.f1(min(own) if own else None)} - {faults.f1(max(own) if own else None)}) | "
            f"{faults.f1(med(cu))} ({faults.f1(max(cu) if cu else None)}) | "
            f"{faults.f1(med(full))} ({faults.f1(max(full) if full else None)}) | "
            f"{sum(1 for x in full if x <= 10.0)} of {len(rs)} | "
            f"{min(safe) if safe else '-'} - {max(safe) if safe else '-'} | {', '.join(ended)} | "
            f"{faults.f1(med([r['miss'] for r in rs]))} |")
    lines += ["", END]
    faults.replace_block(args.doc, BEGIN, END, lines)


if __name__ == "__main__":
    main()
