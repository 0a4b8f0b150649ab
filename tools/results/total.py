#!/usr/bin/env python3
"""Total-loss results: every allocation strategy on vehicle-a-inv (vehicle A with an automotive IGBT six-pack's
conduction and switching losses in every inverter) over the drive cycles and the lane changes, against the Ipopt
bound of the same total loss (motor + inverter + tire slip). Writes docs/results-total.md and the README block.
Every number in the doc comes from the ev4wd-sim, ev4wd-optref and bench_mpc_motor runs this script makes.

usage: tools/results/total.py [--build build] [--work DIR] [--jobs 2] [--reuse] [--no-bench]
                              [--scenarios ...] [--strategies ...]

--work keeps every run's output (summary.json, bound JSON, map); with --reuse, runs whose output is already there
are not repeated, so an interrupted matrix can be completed, and the doc written from whatever has finished (the
doc lists what is missing).
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VEHICLE = "vehicle-a-inv"
# Short maneuvers first, the 1800 s WLTC last: an interrupted run still covers most of the matrix.
SCENARIOS = ["accel-lanechange-decel", "slc-paper-high-mu", "slc-paper-low-mu", "dlc-80-high-mu", "nedc",
             "wltc-class3b"]
STRATEGIES = ["even", "static-qp", "mpc-motor", "twuo", "mpca-slip", "mpc-total", "map-opt",
              "mpc-total@mpc.friction_circle=0"]
# NAME@KEY=VALUE: strategy NAME with --option KEY=VALUE, a variant shown in the tables but not ranked.
# Ipopt bound block (s): 0.05 s as in docs/optref.md; 0.2 s on the 1800 s WLTC (its error estimate is reported).
BOUND_DT = {"wltc-class3b": 0.2}
# Strategies whose run is also bounded with its own closed-loop demand (ev4wd-optref bound --trace): the bound of
# the even run's demand bounds another strategy only as far as its demand equals even's (docs/optref.md).
OWN_BOUND = ["mpc-motor", "mpc-total"]
# The own-demand bounds use longer blocks on the long cycles (their error estimate is in each JSON).
OWN_BOUND_DT = {"wltc-class3b": 0.2}


def sh(cmd, log):
    t0 = time.time()
    with open(log, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    return r.returncode, time.time() - t0


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--work", default=os.path.join(ROOT, "out", "results-total"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reuse", action="store_true", help="keep finished runs found in --work")
    ap.add_argument("--no-run", action="store_true", help="write the doc from --work only")
    ap.add_argument("--no-bench", action="store_true")
    ap.add_argument("--scenarios", nargs="*", default=SCENARIOS)
    ap.add_argument("--strategies", nargs="*", default=STRATEGIES)
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "results-total.md"))
    ap.add_argument("--before-rev", default=None,
                    help="a git revision whose docs/results-total.md the doc compares against (a model change)")
    ap.add_argument("--before-what", default="the model before",
                    help="what changed since --before-rev, in a few words, for the section's title")
    args = ap.parse_args()
    sim = os.path.join(args.build, "bin", "ev4wd-sim")
    optref = os.path.join(args.build, "bin", "ev4wd-optref")
    bench = os.path.join(args.build, "bin", "bench_mpc_motor")
    work = args.work
    os.makedirs(work, exist_ok=True)
    map_path = os.path.join(work, f"{VEHICLE}-total.map")
    load_start = os.getloadavg()
    wall = {}

    def job_map():
        if args.reuse and os.path.exists(map_path):
            return "map", 0, 0.0
        rc, t = sh([optref, "--vehicle", VEHICLE, "--total-loss", "map", "--out", map_path, "--workers", "1"],
                   os.path.join(work, "map.log"))
        return "map", rc, t

    def job_bound(sc):
        out = os.path.join(work, "bound", f"{sc}.json")
        if args.reuse and load(out):
            return f"bound {sc}", 0, 0.0
        os.makedirs(os.path.dirname(out), exist_ok=True)
        rc, t = sh([optref, "--vehicle", VEHICLE, "--total-loss", "bound", "--scenario", sc, "--out", out,
                    "--sample-dt", str(BOUND_DT.get(sc, 0.05))], out + ".log")
        return f"bound {sc}", rc, t

    def job_sim(sc, st):
        out = os.path.join(work, sc, st)
        own = st in OWN_BOUND
        trace = os.path.join(out, "trace.csv")
        own_bound = os.path.join(out, "own-bound.json")
        if args.reuse and load(os.path.join(out, "summary.json")) and (not own or load(own_bound)):
            return f"{sc} {st}", 0, 0.0
        os.makedirs(out, exist_ok=True)
        name, _, opt = st.partition("@")
        extra = ["--map", map_path] if name == "map-opt" else []
        extra += ["--option", opt] if opt else []
        extra += ["--trace-every", "10"] if own else ["--no-trace"]
        rc, t = sh([sim, "--scenario", sc, "--strategy", name, "--vehicle", VEHICLE, "--out", out, "--log-level", "warn",
                    *extra], os.path.join(out, "run.log"))
        if own and rc == 0:
            rc, t2 = sh([optref, "--vehicle", VEHICLE, "--total-loss", "bound", "--scenario", sc, "--trace", trace,
                         "--out", own_bound, "--sample-dt", str(OWN_BOUND_DT.get(sc, 0.05))], own_bound + ".log")
            t += t2
        return f"{sc} {st}", rc, t

    if not args.no_run:
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futs = []
            need_map = "map-opt" in args.strategies
            map_fut = pool.submit(job_map) if need_map else None
            for sc in args.scenarios:
                futs.append(pool.submit(job_bound, sc))
                for st in args.strategies:
                    if st != "map-opt":
                        futs.append(pool.submit(job_sim, sc, st))
            if need_map:
                name, rc, t = map_fut.result()
                print(f"[{time.strftime('%H:%M:%S')}] {name}: rc {rc}, {t:.1f} s", flush=True)
                wall[name] = t
                for sc in args.scenarios:
                    futs.append(pool.submit(job_sim, sc, "map-opt"))
            for f in concurrent.futures.as_completed(futs):
                name, rc, t = f.result()
                wall[name] = t
                print(f"[{time.strftime('%H:%M:%S')}] {name}: rc {rc}, {t:.1f} s", flush=True)
    bench_rows = []
    if not args.no_bench and os.path.exists(bench):
        bj = os.path.join(work, "bench.json")
        subprocess.run([bench, "--benchmark_filter=BM_MpcTotalAgainstMotor", "--benchmark_min_time=2",
                        "--benchmark_format=json", f"--benchmark_out={bj}"], stdout=subprocess.DEVNULL, check=False)
        b = load(bj)
        if b:
            bench_rows = b["benchmarks"]
    elif os.path.exists(os.path.join(work, "bench.json")):
        bench_rows = load(os.path.join(work, "bench.json"))["benchmarks"]
    load_path = os.path.join(work, "load.json")
    if not args.no_run:
        with open(load_path, "w") as f:
            json.dump({"start": load_start[0], "end": os.getloadavg()[0]}, f)
    write_doc(args, work, bench_rows, load(load_path))


def tables_of(doc_text):
    """{scenario: {strategy: {column: cell}}} from a results-total.md: each "## scenario" section's strategy table."""
    out = {}
    scenario = None
    header = None
    for line in doc_text.splitlines():
        if line.startswith("## "):
            scenario, header = line[3:].strip(), None
            continue
        if scenario is None or not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] == "strategy":
            header = cells
        elif header and cells[0] and not cells[0].startswith("---") and len(cells) == len(header):
            out.setdefault(scenario, {})[cells[0]] = dict(zip(header, cells))
    return out


def against_before(args, results):
    """The change per scenario against the doc at args.before_rev: battery energy, the inverter's share, the bound."""
    try:
        old_text = subprocess.run(["git", "-C", ROOT, "show", f"{args.before_rev}:docs/results-total.md"],
                                  capture_output=True, text=True, check=True).stdout
    except subprocess.CalledProcessError as e:
        sys.exit(f"--before-rev {args.before_rev}: {e.stderr.strip()}")
    old = tables_of(old_text)
    bound_old = {}
    for line in old_text.splitlines():
        if line.startswith("## "):
            sc = line[3:].strip()
        elif line.startswith("Bound ") and " kJ" in line:
            bound_old[sc] = float(line.split()[1])
    L = [f"## Against {args.before_what} ({args.before_rev})", "",
         f"Battery energy and inverter loss of every run here against the same run in docs/results-total.md at "
         f"{args.before_rev} (`tools/results/total.py --before-rev {args.before_rev}`), kJ.", "",
         "| scenario | strategy | battery before | battery now | change | inverter before | inverter now |",
         "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    spans = {}
    for sc in args.scenarios:
        bound, rows = results[sc]
        if bound and sc in bound_old:
            b0, b1 = bound_old[sc], bound["bound_kj"]
            L.append(f"| {sc} | (bound) | {b0:.3f} | {b1:.3f} | {100.0 * (b1 - b0) / b0:+.2f} % | | |")
        for st, s in rows.items():
            o = old.get(sc, {}).get(st)
            if not o:
                continue
            try:
                e0, i0 = float(o["battery kJ"]), float(o["inverter"])
            except (KeyError, ValueError):
                continue
            e1, i1 = s["energy_kj"], s["losses_kj"]["inverter"]
            ch = 100.0 * (e1 - e0) / e0
            spans.setdefault(sc, []).append(ch)
            L.append(f"| {sc} | {st} | {e0:.3f} | {e1:.3f} | {ch:+.2f} % | {i0:.3f} | {i1:.3f} |")
    L.append("")
    if spans:
        L.append("- Per scenario, the battery energy moved by: " + "; ".join(
            f"{sc} {min(v):+.2f} % to {max(v):+.2f} %" for sc, v in spans.items()) + ".")
        L.append("")
    return L


def fmt(x, d=3):
    return "-" if x is None else f"{x:.{d}f}"


def write_doc(args, work, bench_rows, loadavg):
    L = ["# Total loss: motor, inverter and tire slip in one objective", "",
         "Generated by `tools/results/total.py` (rerun it to refresh every number here) from `ev4wd-sim`,",
         "`ev4wd-optref` and `bench_mpc_motor` runs on vehicle-a-inv: vehicle A (rear pair with 0.12 Ohm series",
         "resistors) whose four inverters lose what an automotive IGBT six-pack loses (conduction and switching,",
         "`common/model/inverter_loss.hpp`, parameters and sources in `deploy/params/vehicle-a-inv.yaml`). Every",
         "scenario is driven with vehicle-a-inv, also seed 001's lane changes (whose default vehicle is vehicle-b).",
         "The strategies: `even`, `static-qp`, `mpc-motor` (seed 000), `twuo`, `mpca-slip` (seed 001), `mpc-total`",
         "(`common/alloc/mpc_total.hpp`: mpc-motor's MPC whose power term is the predicted battery power, with seed",
         "001's friction circle) and `map-opt` on a map built with the same total-loss objective",
         "(`ev4wd-optref --vehicle vehicle-a-inv --total-loss map`).", "",
         "- battery: `energy_kj`, the integral of the drive input power from the DC bus (motor terminal power plus",
         "  inverter losses), regeneration negative.",
         "- bound: `ev4wd-optref --vehicle vehicle-a-inv --total-loss bound --scenario S` (docs/optref.md, \"Total",
         "  loss\"): the least steady-state battery power (motor input + inverter + longitudinal tire slip at the",
         "  linear tire) for the demand of an `even` run, integrated; gap = (battery - bound) / bound.",
         "- tracking: sums of squared speed and yaw-rate errors over the steps; workload: sqrt(Fx^2 + Fy^2) / (mu Fz)",
         "  over every wheel and step (mean / max).",
         "- solve: wall time of the allocator per step inside the simulation (mean / p99, us), on this 2-core machine",
         "  shared with other jobs" + (f" (load average {loadavg['start']:.1f} at the start of the last run of the "
                                       f"script, {loadavg['end']:.1f} at its end)" if loadavg else "") +
         f"; {args.jobs} runs at a time. Runs of several invocations with --reuse are not timed alike.", ""]
    missing = []
    results = {}
    for sc in args.scenarios:
        bound = load(os.path.join(work, "bound", f"{sc}.json"))
        if bound is None:
            missing.append(f"bound {sc}")
        rows = {}
        for st in args.strategies:
            s = load(os.path.join(work, sc, st, "summary.json"))
            if s is None:
                missing.append(f"{sc} {st}")
            else:
                rows[st] = s
        results[sc] = (bound, rows)
    summary = ["| scenario | bound kJ | mpc-total kJ | gap (own demand) | lowest battery energy | mpc-total rank | mpc-motor kJ | gap (own demand) |",
               "| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |"]
    for sc in args.scenarios:
        bound, rows = results[sc]
        bk = bound["bound_kj"] if bound else None
        L += [f"## {sc}", ""]
        if bound:
            L += [f"Bound {bound['bound_kj']:.3f} kJ (+- {bound['error_estimate_kj']:.3f} kJ integration, blocks of "
                  f"{bound['sample_dt_s']:.2f} s: {bound['solved']} solved, {bound['saturated']} saturated, "
                  f"{bound['infeasible']} infeasible, {bound['failed']} failed): mechanical {bound['mechanical_kj']:.3f} kJ, "
                  f"inverter {bound['inverter_kj']:.3f} kJ, tire slip {bound['tire_slip_kj']:.3f} kJ at the optimum; the "
                  f"equal split at i_dt = 0 costs {bound['equal_split_kj']:.3f} kJ.", ""]
        L += ["| strategy | battery kJ | gap | gap to own-demand bound | kinetic change kJ | copper | iron | series | inverter | slip long | slip lat | vx SSE | yaw SSE | max vx err km/h | workload mean / max | solve mean / p99 us | saturated / fallback steps | balance rel. err |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for st in args.strategies:
            if st not in rows:
                L.append(f"| {st} | not run | | | | | | | | | | | | | | | | |")
                continue
            s = rows[st]
            lo = s["losses_kj"]
            gap = None if bk is None else 100.0 * (s["energy_kj"] - bk) / bk
            st_t = s["solve_time_us"]
            solve = f"{st_t['mean']:.1f} / {st_t['p99']:.1f}" if st_t["solved_steps"] else "-"
            a = s["allocator_status_steps"]
            ob = load(os.path.join(work, sc, st, "own-bound.json"))
            own_gap = f"{100.0 * (s['energy_kj'] - ob['bound_kj']) / ob['bound_kj']:.3f} % ({ob['bound_kj']:.3f} kJ)" \
                if ob else "-"
            L.append(f"| {st} | {s['energy_kj']:.3f} | {fmt(gap, 3)} % | {own_gap} | "
                     f"{s['stored_change_kj']['kinetic']:.3f} | {lo['copper']:.3f} | {lo['iron']:.3f} | "
                     f"{lo['series_resistor']:.3f} | {lo['inverter']:.3f} | {lo['tire_slip_long']:.3f} | "
                     f"{lo['tire_slip_lat']:.3f} | {s['tracking_sse']['vx']:.4g} | {s['tracking_sse']['yaw_rate']:.4g} | "
                     f"{s['tracking_max_abs']['vx_kmh']:.3f} | {s['tire_workload_usage']['mean']:.3f} / "
                     f"{s['tire_workload_usage']['max']:.3f} | {solve} | {a['saturated']} / {a['fallback']} | "
                     f"{s['energy_balance_rel_error']:.1e} |")
        L.append("")
        if rows:
            ranked = sorted((k for k in rows if "@" not in k), key=lambda k: rows[k]["energy_kj"])
            best = ranked[0]
            t = rows.get("mpc-total")
            m = rows.get("mpc-motor")
            rank = (ranked.index("mpc-total") + 1) if t else None

            def gaps(st, s):
                if not s or bk is None:
                    return "-"
                ob = load(os.path.join(work, sc, st, "own-bound.json"))
                own = f" ({100.0 * (s['energy_kj'] - ob['bound_kj']) / ob['bound_kj']:.3f} %)" if ob else ""
                return f"{100.0 * (s['energy_kj'] - bk) / bk:.3f} %{own}"

            summary.append(
                f"| {sc} | {fmt(bk)} | {fmt(t['energy_kj'] if t else None)} | {gaps('mpc-total', t)} | {best} | "
                f"{rank if rank else '-'} of {len(ranked)} | {fmt(m['energy_kj'] if m else None)} | "
                f"{gaps('mpc-motor', m)} |")
            if t and best != "mpc-total":
                d = t["energy_kj"] - rows[best]["energy_kj"]
                L += [f"mpc-total is not the lowest here: {best} uses {d:.3f} kJ ({100.0 * d / t['energy_kj']:.3f} %) "
                      f"less; tracking (vx SSE {rows[best]['tracking_sse']['vx']:.4g} against "
                      f"{t['tracking_sse']['vx']:.4g}, yaw-rate SSE {rows[best]['tracking_sse']['yaw_rate']:.4g} against "
                      f"{t['tracking_sse']['yaw_rate']:.4g}) and the end speed decide part of it: see the discussion below.", ""]
    L[L.index("## " + args.scenarios[0]):L.index("## " + args.scenarios[0])] = (
        ["## Summary", ""] + summary + ["", "Rank 1 = lowest battery energy of the strategies run on the scenario.", ""])
    # Reading it: every number from the runs above.
    R = ["## Reading it", ""]
    diffs = []
    for sc in args.scenarios:
        bound, rows = results[sc]
        t, m = rows.get("mpc-total"), rows.get("mpc-motor")
        if t and m:
            diffs.append((sc, t["energy_kj"] - m["energy_kj"], 100.0 * t["losses_kj"]["inverter"] / t["energy_kj"]))
    if diffs:
        R += ["- mpc-total against mpc-motor (battery energy, kJ; inverter loss as a share of mpc-total's battery "
              "energy): " + "; ".join(f"{sc} {d:+.3f} ({share:.1f} %)" for sc, d, share in diffs) + ".",
              f"  The inverter costs {min(x[2] for x in diffs):.1f} to {max(x[2] for x in diffs):.1f} % of the battery "
              "energy (part of it, the switching energies' offsets, is lost",
              "  while the inverters modulate whatever the current: model/inverter_loss.hpp), but it hardly moves the",
              "  best split: the rest of its loss",
              "  is almost linear in the current amplitude (k1 I, conduction thresholds and switching), and for torques of",
              "  one sign the sum of the four amplitudes is fixed by the total torque, so every split between the wheels",
              "  pays about the same. What it can change is the d-axis current (a smaller amplitude against mpc-motor's",
              "  iron-loss-minimising field weakening) and, with the tire term, which axle pulls; both are small here, so",
              "  mpc-total and mpc-motor end close together and both close to the bound."]
    own = []
    for sc in args.scenarios:
        bound, rows = results[sc]
        for st in OWN_BOUND:
            ob = load(os.path.join(work, sc, st, "own-bound.json"))
            if ob and bound and st in rows:
                own.append((sc, st, 100.0 * (rows[st]["energy_kj"] - bound["bound_kj"]) / bound["bound_kj"],
                            100.0 * (rows[st]["energy_kj"] - ob["bound_kj"]) / ob["bound_kj"], ob))
    neg = [o for o in own if o[2] < 0.0]
    if neg:
        R += ["- Negative gaps to the bound of `even`'s demand (" +
              ", ".join(f"{sc} {st} {g:.3f} %" for sc, st, g, _, _ in neg) + ") are not energies below what physics",
              "  allows: the bound integrates the least battery power for the speed, Fx and Mz `even`'s closed loop asked",
              "  for, and a strategy that tracks differently is asked for another demand (in the saturated and low-mu",
              "  lane changes very differently: see the kinetic change and the tracking columns). Against the bound of",
              "  its own closed-loop demand (`ev4wd-optref bound --trace`) the gaps are " +
              ", ".join(f"{sc} {st} {go:.3f} %" for sc, st, _, go, _ in own) + "."]
    neg_own = [o for o in own if o[3] < 0.0]
    if neg_own:
        def within(sc, st, ob):
            e = results[sc][1][st]["energy_kj"]
            return "within" if ob["bound_kj"] - e <= ob["error_estimate_kj"] else "beyond"

        R += ["- Still below its own demand's bound: " +
              ", ".join(f"{sc} {st} {go:.3f} % (bound {ob['bound_kj']:.3f} kJ +- {ob['error_estimate_kj']:.3f} kJ with "
                        f"blocks of {ob['sample_dt_s']:.2f} s from the 10 ms trace, {within(sc, st, ob)} that integration error; "
                        f"{ob['saturated']} saturated and {ob['failed']} unsolved blocks)" for sc, st, _, go, ob in neg_own) +
              ". Three things make a run's energy fall below the bound of its own demand without beating physics: the",
              "  own-demand bound reads the demand off the 10 ms trace (every 10th step, docs/optref.md: from 10 ms",
              "  traces the bound moves by up to 0.09 % against the 1 ms demand), so a few hundredths of a per cent are",
              "  sampling; a run that does not deliver what it was asked (the friction-limited low-mu lane change: see",
              "  its tracking columns) spends less than the least energy of delivering it; and the bound is a steady",
              "  state one (transients, the magnetic energy change and the unsolved blocks, which count their mechanical",
              "  power only, are outside it; docs/optref.md, \"What it bounds\")."]
    for sc in args.scenarios:
        bound, rows = results[sc]
        t, v = rows.get("mpc-total"), rows.get("mpc-total@mpc.friction_circle=0")
        ranked = sorted((k for k in rows if "@" not in k), key=lambda k: rows[k]["energy_kj"])
        if t and v and ranked and ranked[0] != "mpc-total":
            b = rows[ranked[0]]
            R += [f"- {sc}: {ranked[0]} beats mpc-total by {t['energy_kj'] - b['energy_kj']:.3f} kJ. mpc-total keeps",
                  "  every tire inside seed 001's friction circle with its margin (|T| <= R sqrt(0.85 mu^2 Fz^2 - Fy^2)),",
                  f"  which {ranked[0]} does not: mpc-total's demand was beyond that box in "
                  f"{int(t.get('strategy_diagnostics', {}).get('friction_limited_steps', 0))} steps (cut, yaw moment first),",
                  f"  its yaw-rate error square sum is {t['tracking_sse']['yaw_rate']:.4g} against {b['tracking_sse']['yaw_rate']:.4g}"
                  f" and it ends with {t['stored_change_kj']['kinetic'] - b['stored_change_kj']['kinetic']:+.3f} kJ of kinetic energy",
                  "  against it (it turns less, so it loses less speed in the turn: kinetic energy the battery paid for).",
                  f"  The same MPC without the friction circle (`--option mpc.friction_circle=0`) uses {v['energy_kj']:.3f} kJ"
                  f" ({v['energy_kj'] - b['energy_kj']:+.3f} kJ against {ranked[0]}) and tracks like mpc-motor. The other",
                  "  friction-limited strategies (twuo, mpca-slip) show the same cost on this maneuver."]
    bars = []
    for sc in ("nedc", "wltc-class3b"):
        if sc not in results:
            continue
        bound, rows = results[sc]
        t = rows.get("mpc-total")
        others = [k for k in rows if "@" not in k and k != "mpc-total"]
        if t and bound and others:
            lowest = all(t["energy_kj"] <= rows[k]["energy_kj"] for k in others)
            gap = 100.0 * (t["energy_kj"] - bound["bound_kj"]) / bound["bound_kj"]
            bars.append(f"{sc}: mpc-total {'has' if lowest else 'does not have'} the lowest battery energy of the "
                        f"{len(others) + 1} strategies, gap to the bound {gap:.3f} % "
                        f"({'met' if lowest and gap <= 1.0 else 'not met'})")
    if bars:
        R += ["- The issue's bars (vehicle-a-inv, NEDC and WLTC: mpc-total's energy at most every other strategy's, "
              "gap to the total-loss bound at most 1 %): " + "; ".join(bars) + "."]
    L += R + [""]
    if bench_rows:
        L += ["## Solve time in isolation (bench/alloc)", "",
              "`build/bin/bench_mpc_motor --benchmark_filter=BM_MpcTotalAgainstMotor` (one allocate() per iteration,",
              "warm-started, the inputs of a closed-loop mpc-total run of accel-lanechange-decel with vehicle-a-inv, and",
              "of the WLTC's saturated stretches with vehicle-a; both strategies on vehicle-a-inv's parameters, in the",
              "same run). Goal of the issue: mean <= 20 us, p99 <= 50 us per 1 ms step.", "",
              "| inputs | strategy | mean us | median us | p99 us | max us | mean QP iterations |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
        by = {}
        for r in bench_rows:
            name = r["name"]
            strat = "mpc-total" if "total:1" in name else "mpc-motor"
            inputs = "WLTC saturated stretches" if "wltc:1" in name else "accel-lanechange-decel"
            by[(inputs, strat)] = r
            L.append(f"| {inputs} | {strat} | {r['mean_us']:.1f} | {r['median_us']:.1f} | {r['p99_us']:.1f} | "
                     f"{r['max_us']:.0f} | {r['mean_iterations']:.2f} |")
        L.append("")
        for inputs in ("accel-lanechange-decel", "WLTC saturated stretches"):
            if (inputs, "mpc-total") in by and (inputs, "mpc-motor") in by:
                t, m = by[(inputs, "mpc-total")], by[(inputs, "mpc-motor")]
                ok = t["mean_us"] <= 20.0 and t["p99_us"] <= 50.0
                L.append(f"- {inputs}: mpc-total / mpc-motor = {t['mean_us'] / m['mean_us']:.2f} (mean), "
                         f"{t['p99_us'] / m['p99_us']:.2f} (p99); the goal is {'met' if ok else 'not met'}.")
        L.append("")
    if args.before_rev:
        L += against_before(args, results)
    if missing:
        L += ["## Not run", "", "These runs had not finished when the doc was written: " + ", ".join(missing) + ".",
              ""]
    notes = os.path.join(ROOT, "docs", "results-total-notes.md")
    if os.path.exists(notes):
        with open(notes) as f:
            L += [f.read().rstrip(), ""]
    with open(args.doc, "w") as f:
        f.write("\n".join(L))
    print("\n".join(L))
    block = ["`tools/results/total.py` (vehicle-a-inv: inverter losses on; battery energy and gap to the total-loss "
             "Ipopt bound; docs/results-total.md):", ""] + summary
    readme = os.path.join(ROOT, "README.md")
    with open(readme) as f:
        text = f.read()
    tag, end_tag = "<!-- results:total -->", "<!-- /results:total -->"
    if tag not in text:
        anchor = "<!-- /results:seed000 -->"
        text = text.replace(anchor, anchor + "\n\n" + tag + "\n" + end_tag)
    start = text.index(tag) + len(tag)
    with open(readme, "w") as f:
        f.write(text[:start] + "\n" + "\n".join(block) + "\n" + text[text.index(end_tag):])


if __name__ == "__main__":
    sys.exit(main())
