#!/usr/bin/env python3
"""Seed 000 results: mpc-motor against its static-qp benchmark on accel-lanechange-decel, nedc and wltc-class3b, the
horizon sweep H = 1..10, and PNG plots like the paper's Figs. 6-9 and 16. Writes docs/results-seed000.md and
docs/img/seed000-*.png. Every number in the doc comes from the ev4wd-sim and ev4wd-optref runs this script makes.

usage: tools/results/seed000.py [--build build] [--sweep-scenario accel-lanechange-decel] [--no-sweep]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plotting import gnuplot  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = ["accel-lanechange-decel", "nedc", "wltc-class3b"]
# Ipopt bound block length per scenario (s): 0.05 s as in docs/optref.md; 0.2 s on the 1800 s WLTC to keep the
# script's run time near ten minutes (its error estimate is reported beside it).
BOUND_DT = {"wltc-class3b": 0.2}
SCHEMES = ["static-qp", "mpc-motor"]
PAPER = {  # seed 000 as published (reference paper-results.md); None where the paper gives no number
    "accel-lanechange-decel": {
        "static-qp": {"sse_vx": 0.8858, "sse_r": 4.1228e-5, "fd": 67.95, "fr": 47.44, "rd": 67.95, "rr": 47.44},
        "mpc-motor": {"sse_vx": 0.8798, "sse_r": 3.1622e-5, "fd": 88.83, "fr": 59.57, "rd": 45.4, "rr": 33.56,
                      "max_red_kw": 0.24, "max_ratio": 4.77},
    },
    "nedc": {
        "static-qp": {"fd": 79.88, "fr": 87.65, "rd": 79.88, "rr": 87.65},
        "mpc-motor": {"fd": 98.37, "fr": 100.0, "rd": 61.39, "rr": 73.51, "max_red_kw": 0.14},
    },
    "wltc-class3b": {"static-qp": {}, "mpc-motor": {}},  # not in the paper
}


def run(sim, scenario, strategy, out, extra=()):
    subprocess.run([sim, "--scenario", scenario, "--strategy", strategy, "--out", out, "--log-level", "warn",
                    "--trace-every", "10", *extra], check=True)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def read_trace(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}


def power_reduction(bench, mpc, window=1, min_power_w=1000.0):
    """Largest reduction of the summed motor input power (kW) and largest reduction ratio (%) where the
    benchmark draws at least min_power_w, over the common time grid of the two traces, with both powers averaged
    over `window` trace samples (1 = instantaneous)."""
    n = min(len(bench["t_s"]), len(mpc["t_s"]))
    total = lambda tr, i: sum(tr[f"p_in_w_{w}"][i] for w in ("fl", "fr", "rl", "rr"))
    best_kw, best_kw_t, best_ratio, best_ratio_t = 0.0, 0.0, 0.0, 0.0
    for i in range(n - window + 1):
        pb = sum(total(bench, k) for k in range(i, i + window)) / window
        pm = sum(total(mpc, k) for k in range(i, i + window)) / window
        red = pb - pm
        if red / 1e3 > best_kw:
            best_kw, best_kw_t = red / 1e3, bench["t_s"][i]
        if pb >= min_power_w and 100.0 * red / pb > best_ratio:
            best_ratio, best_ratio_t = 100.0 * red / pb, bench["t_s"][i]
    return best_kw, best_kw_t, best_ratio, best_ratio_t


def plot_maneuver(tmp, scenario, img_dir):
    b = os.path.join(tmp, scenario, "static-qp", "trace.csv")
    m = os.path.join(tmp, scenario, "mpc-motor", "trace.csv")
    pre = os.path.join(img_dir, f"seed000-{scenario}")
    common = "set terminal pngcairo size 1000,700\nset datafile separator ','\nset key outside below\nset grid\n"
    col = {}
    with open(b) as f:
        for i, name in enumerate(f.readline().strip().split(",")):
            col[name] = i + 1
    c = lambda n: col[n]
    ok = gnuplot(common + f"""set output '{pre}-tracking.png'
set multiplot layout 2,1 title '{scenario}: tracking (cf. seed 000 Fig. 6 / 11)'
set ylabel 'vx (km/h)'
plot '{b}' every ::1 using 1:(${c('vx_ref_m_s')}*3.6) with lines lw 2 title 'reference', \\
     '{b}' every ::1 using 1:(${c('vx_m_s')}*3.6) with lines title 'static-qp', \\
     '{m}' every ::1 using 1:(${c('vx_m_s')}*3.6) with lines dt 2 title 'mpc-motor'
set ylabel 'yaw rate (rad/s)'
set xlabel 't (s)'
plot '{b}' every ::1 using 1:{c('yaw_rate_ref_rad_s')} with lines lw 2 title 'reference', \\
     '{b}' every ::1 using 1:{c('yaw_rate_rad_s')} with lines title 'static-qp', \\
     '{m}' every ::1 using 1:{c('yaw_rate_rad_s')} with lines dt 2 title 'mpc-motor'
unset multiplot
""")
    tq = lambda path: ", ".join(
        f"'{path}' every ::1 using 1:{c('torque_nm_' + w)} with lines title '{w}'" for w in ("fl", "fr", "rl", "rr"))
    ok = ok and gnuplot(common + f"""set output '{pre}-torques.png'
set multiplot layout 2,1 title '{scenario}: torque distribution (cf. seed 000 Fig. 7 / 12)'
set ylabel 'static-qp torque (N m)'
plot {tq(b)}
set ylabel 'mpc-motor torque (N m)'
set xlabel 't (s)'
plot {tq(m)}
unset multiplot
""")
    ok = ok and gnuplot(common + f"""set output '{pre}-power.png'
set multiplot layout 2,1 title '{scenario}: motor input power and its reduction (cf. seed 000 Figs. 8-9 / 13-14)'
set ylabel 'summed input power (kW)'
p(a,b,cc,d) = (a+b+cc+d)/1000.0
plot '{b}' every ::1 using 1:(p(${c('p_in_w_fl')},${c('p_in_w_fr')},${c('p_in_w_rl')},${c('p_in_w_rr')})) with lines title 'static-qp', \\
     '{m}' every ::1 using 1:(p(${c('p_in_w_fl')},${c('p_in_w_fr')},${c('p_in_w_rl')},${c('p_in_w_rr')})) with lines title 'mpc-motor'
set ylabel 'reduction (kW)'
set xlabel 't (s)'
plot '< paste -d, {b} {m}' every ::1 using 1:(p(${c('p_in_w_fl')},${c('p_in_w_fr')},${c('p_in_w_rl')},${c('p_in_w_rr')}) - p(${c('p_in_w_fl') + len(col)},${c('p_in_w_fr') + len(col)},${c('p_in_w_rl') + len(col)},${c('p_in_w_rr') + len(col)})) with lines title 'static-qp minus mpc-motor'
unset multiplot
""")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--sweep-scenario", default="accel-lanechange-decel")
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "results-seed000.md"))
    args = ap.parse_args()
    sim = os.path.join(args.build, "bin", "ev4wd-sim")
    img_dir = os.path.join(os.path.dirname(args.doc), "img")
    os.makedirs(img_dir, exist_ok=True)
    res = {}
    lines = ["# Seed 000 on our plant: mpc-motor against the static-qp benchmark", "",
             "Generated by `tools/results/seed000.py` from `ev4wd-sim` runs (vehicle-a: rear pair with 0.12 Ohm series",
             "resistors; H = 6, Ts = 1 ms, a = 0.5). Rerun the script to refresh every number and plot here. The plant is",
             "ours, not CarSim: compare direction and size of the effects, not the digits. Paper figures from",
             "reference paper-results.md; '-' where the paper gives none. The paper does not say how it measured its",
             "power reductions; instantaneous differences are dominated by current transients at demand steps, so the",
             "table gives them over 0.5 s means (50 trace samples) and, separately, instantaneous.",
             "The Ipopt bound (docs/optref.md) is the least steady-state motor input energy that meets the demand of a",
             "closed-loop `even` run of the maneuver, pointwise, without tire slip or current transients; the gap is",
             "(energy - bound) / bound.", ""]
    with tempfile.TemporaryDirectory() as tmp:
        for sc in SCENARIOS:
            res[sc] = {}
            for st in SCHEMES:
                res[sc][st] = run(sim, sc, st, os.path.join(tmp, sc, st))
            tb = read_trace(os.path.join(tmp, sc, "static-qp", "trace.csv"))
            tm = read_trace(os.path.join(tmp, sc, "mpc-motor", "trace.csv"))
            red_kw, red_t, ratio, ratio_t = power_reduction(tb, tm, window=50)
            ired_kw, ired_t, iratio, iratio_t = power_reduction(tb, tm, window=1)
            b, m = res[sc]["static-qp"], res[sc]["mpc-motor"]
            bound_path = os.path.join(tmp, sc, "bound.json")
            subprocess.run([os.path.join(args.build, "bin", "ev4wd-optref"), "bound", "--scenario", sc, "--out",
                            bound_path, "--sample-dt", str(BOUND_DT.get(sc, 0.05))], check=True, capture_output=True)
            with open(bound_path) as f:
                bound = json.load(f)
            res[sc]["bound"] = bound
            gap = lambda e: 100.0 * (e - bound["bound_kj"]) / bound["bound_kj"]
            pb, pm = PAPER[sc]["static-qp"], PAPER[sc]["mpc-motor"]
            fmt = lambda d, k, f="{:.4g}": f.format(d[k]) if k in d else "-"
            lines += [f"## {sc}", "",
                      "| quantity | static-qp (ours) | mpc-motor (ours) | static-qp (paper) | mpc-motor (paper) |",
                      "| --- | --- | --- | --- | --- |",
                      f"| energy (kJ) | {b['energy_kj']:.3f} | {m['energy_kj']:.3f} | - | - |",
                      f"| energy reduction | | {100 * (b['energy_kj'] - m['energy_kj']) / b['energy_kj']:.2f} % | | \"significantly lower\" |",
                      f"| Ipopt lower bound (kJ, `ev4wd-optref bound`, {bound['sample_dt_s']:g} s blocks, +- {bound['error_estimate_kj']:.3f} kJ) | {bound['bound_kj']:.3f} | {bound['bound_kj']:.3f} | | |",
                      f"| bound blocks beyond the drives (cut to what they give, Mz first) | {bound.get('saturated', 0)} of {bound['samples']} | | | |",
                      f"| gap to the Ipopt bound % | {gap(b['energy_kj']):.2f} | {gap(m['energy_kj']):.2f} | | |",
                      f"| copper / series resistor / iron loss (kJ) | {b['losses_kj']['copper']:.3f} / {b['losses_kj']['series_resistor']:.3f} / {b['losses_kj']['iron']:.3f} | {m['losses_kj']['copper']:.3f} / {m['losses_kj']['series_resistor']:.3f} / {m['losses_kj']['iron']:.3f} | - | - |",
                      f"| tire slip long / lat (kJ) | {b['losses_kj']['tire_slip_long']:.4f} / {b['losses_kj']['tire_slip_lat']:.4f} | {m['losses_kj']['tire_slip_long']:.4f} / {m['losses_kj']['tire_slip_lat']:.4f} | - | - |",
                      f"| square-sum tracking error vx ((m/s)^2, 1 kHz) | {b['tracking_sse']['vx']:.5g} | {m['tracking_sse']['vx']:.5g} | {fmt(pb, 'sse_vx')} | {fmt(pm, 'sse_vx')} |",
                      f"| ratio mpc / benchmark, vx | | {m['tracking_sse']['vx'] / b['tracking_sse']['vx']:.3f} | | {pm['sse_vx'] / pb['sse_vx']:.3f} |" if 'sse_vx' in pb else f"| ratio mpc / benchmark, vx | | {m['tracking_sse']['vx'] / b['tracking_sse']['vx']:.3f} | | - |",
                      f"| square-sum tracking error yaw rate ((rad/s)^2) | {b['tracking_sse']['yaw_rate']:.5g} | {m['tracking_sse']['yaw_rate']:.5g} | {fmt(pb, 'sse_r')} | {fmt(pm, 'sse_r')} |",
                      f"| max driving torque, front (N m) | {b['torque_max_nm']['front_drive']:.2f} | {m['torque_max_nm']['front_drive']:.2f} | {fmt(pb, 'fd')} | {fmt(pm, 'fd')} |",
                      f"| max regenerative torque, front (N m) | {b['torque_max_nm']['front_regen']:.2f} | {m['torque_max_nm']['front_regen']:.2f} | {fmt(pb, 'fr')} | {fmt(pm, 'fr')} |",
                      f"| max driving / regen torque, rear (N m) | {b['torque_max_nm']['rear_drive']:.2f} / {b['torque_max_nm']['rear_regen']:.2f} | {m['torque_max_nm']['rear_drive']:.2f} / {m['torque_max_nm']['rear_regen']:.2f} | {fmt(pb, 'rd')} / {fmt(pb, 'rr')} | {fmt(pm, 'rd')} / {fmt(pm, 'rr')} |",
                      f"| max front-rear difference, driving / braking (N m) | {b['torque_max_nm']['front_rear_diff_drive']:.2f} / {b['torque_max_nm']['front_rear_diff_regen']:.2f} | {m['torque_max_nm']['front_rear_diff_drive']:.2f} / {m['torque_max_nm']['front_rear_diff_regen']:.2f} | {'0 / 0' if sc != 'wltc-class3b' else '-'} | {'43.43 / 26.01' if sc == 'accel-lanechange-decel' else '-'} |",
                      f"| max power reduction, 0.5 s mean power (kW) | | {red_kw:.3f} (t = {red_t:.2f} s) | | {fmt(pm, 'max_red_kw')} |",
                      f"| max power reduction / power, 0.5 s mean, benchmark >= 1 kW | | {ratio:.2f} % (t = {ratio_t:.2f} s) | | {fmt(pm, 'max_ratio')} {'%' if 'max_ratio' in pm else ''} |",
                      f"| the same, instantaneous (10 ms trace samples) | | {ired_kw:.3f} kW (t = {ired_t:.2f} s), {iratio:.1f} % (t = {iratio_t:.2f} s) | | |",
                      f"| solve time per step mean / p99 / max (us) | {b['solve_time_us']['mean']:.1f} / {b['solve_time_us']['p99']:.1f} / {b['solve_time_us']['max']:.0f} | {m['solve_time_us']['mean']:.1f} / {m['solve_time_us']['p99']:.1f} / {m['solve_time_us']['max']:.0f} | - | - |",
                      f"| QP iterations per step mean / p99 / max | {b['solve_iterations']['mean']:.2f} / {b['solve_iterations']['p99']:.0f} / {b['solve_iterations']['max']:.0f} | {m['solve_iterations']['mean']:.2f} / {m['solve_iterations']['p99']:.0f} / {m['solve_iterations']['max']:.0f} | - | - |",
                      f"| steps flagged saturated (demand beyond the drives) | {b['allocator_status_steps']['saturated']} | {m['allocator_status_steps']['saturated']} | | |",
                      f"| max unallocated Fx (N) / Mz (N m) | {b['unallocated_max']['fx_n']:.0f} / {b['unallocated_max']['mz_nm']:.2f} | {m['unallocated_max']['fx_n']:.0f} / {m['unallocated_max']['mz_nm']:.2f} | | |",
                      f"| max vx error (km/h) | {b['tracking_max_abs']['vx_kmh']:.2f} | {m['tracking_max_abs']['vx_kmh']:.2f} | | |",
                      f"| wheel-steps over the current limit / commands the inverter had to cut for current | {b['wheel_health_wheel_steps']['over_current']} / {b['wheel_health_wheel_steps']['current_limited']} | {m['wheel_health_wheel_steps']['over_current']} / {m['wheel_health_wheel_steps']['current_limited']} | | |",
                      f"| QP fallbacks (steps) | {b['allocator_status_steps']['fallback']} | {m['allocator_status_steps']['fallback']} | | |",
                      f"| QP failures / shifted plans applied / iteration caps (mpc-motor) | | {m['strategy_diagnostics'].get('qp_failures', 0):.0f} / {m['strategy_diagnostics'].get('shifted_plans_applied', 0):.0f} / {m['strategy_diagnostics'].get('qp_iteration_caps', 0):.0f} | | |",
                      f"| energy balance rel. error | {b['energy_balance_rel_error']:.1e} | {m['energy_balance_rel_error']:.1e} | | |",
                      "",
                      f"![tracking](img/seed000-{sc}-tracking.png)", f"![torques](img/seed000-{sc}-torques.png)",
                      f"![power](img/seed000-{sc}-power.png)", ""]
            plot_maneuver(tmp, sc, img_dir)
            if sc == "wltc-class3b":
                sd = m["strategy_diagnostics"]
                sb = run(sim, sc, "mpc-motor", os.path.join(tmp, sc, "mpc-motor-boxes"),
                         ["--option", "mpc.current_polygon_sides=0", "--option", "mpc.drive_torque_limits=0", "--no-trace"])
                lines += ["### Saturation on the WLTC", "",
                          f"vehicle-a cannot follow the WLTC class 3b everywhere: in its hardest accelerations and brakings the",
                          f"demand is beyond what the four drives give ({m['allocator_status_steps']['saturated']} of {m['steps']} steps with mpc-motor,",
                          f"{b['allocator_status_steps']['saturated']} with static-qp; max vx error {m['tracking_max_abs']['vx_kmh']:.2f} / {b['tracking_max_abs']['vx_kmh']:.2f} km/h). Both strategies",
                          "flag such steps the same way (the shared guard: the demand is cut to the attainable set, Mz first,",
                          "docs/architecture.md) and report the rest as unallocated. mpc-motor plans every current inside the",
                          "drive's circle (an inscribed octagon with a vertex on eq. 12's most-torque-per-ampere direction) and every",
                          f"torque inside the drive's limits: {m['wheel_health_wheel_steps']['over_current']} wheel-steps over the current limit; the inverter cut",
                          f"{m['wheel_health_wheel_steps']['current_limited']} of its {4 * m['steps']} commands for current (the MPC's simplified eq. 12 model",
                          "against the exact circuit, near the limit). Seed 000's eq. 17 boxes without the torque rows",
                          "(`--option mpc.current_polygon_sides=0 --option mpc.drive_torque_limits=0`, the same run otherwise) allow",
                          "sqrt 2 i_max in their corners: behind the shared guard's cut of the demand they gave",
                          f"{sb['energy_kj']:.1f} kJ with {sb['wheel_health_wheel_steps']['over_current']} wheel-steps over the current limit and",
                          f"{sb['wheel_health_wheel_steps']['current_limited']} commands the inverter cut for current; only the polygon keeps the plan inside",
                          "the circle whatever the demand (test `MpcMotor.NoPlannedCurrentLeavesTheDrivesCircleUnderSaturation`).",
                          f"The QP failed in {sd.get('qp_failures', 0):.0f} steps (iteration cap reached {sd.get('qp_iteration_caps', 0):.0f} times, most iterations in a step",
                          f"{sd.get('qp_max_iterations_seen', 0):.0f} of the budget of 200); a failed QP is answered by the previous plan shifted when it meets",
                          f"every constraint ({sd.get('shifted_plans_applied', 0):.0f} steps), else by static-qp + FOC ({sd.get('static_fallbacks', 0):.0f} steps).",
                          f"The bound's {bound.get('saturated', 0)} saturated blocks are solved at the cut demand (docs/optref.md), so the",
                          "gap compares both strategies with the least energy of giving what the drives can give.", ""]
        # Every other built-in scenario (vehicle-b, seed 001's maneuvers): mpc-motor against static-qp on energy.
        listed = subprocess.run([sim, "--list"], check=True, capture_output=True, text=True).stdout
        others = [s for line in listed.splitlines() if line.startswith("scenarios:")
                  for s in line.split(":", 1)[1].split() if s not in SCENARIOS]
        lines += ["## Every other built-in scenario", "",
                  "mpc-motor against static-qp on the remaining built-ins (their default vehicles, `--no-trace`):", "",
                  "| scenario | static-qp kJ | mpc-motor kJ | reduction | saturated steps (static-qp / mpc-motor) | QP fallbacks | max vx error km/h (static-qp / mpc-motor) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for sc in others:
            b = run(sim, sc, "static-qp", os.path.join(tmp, "other", sc, "static-qp"), ["--no-trace"])
            m = run(sim, sc, "mpc-motor", os.path.join(tmp, "other", sc, "mpc-motor"), ["--no-trace"])
            lines.append(f"| {sc} | {b['energy_kj']:.3f} | {m['energy_kj']:.3f} | {100 * (b['energy_kj'] - m['energy_kj']) / b['energy_kj']:.2f} % "
                         f"| {b['allocator_status_steps']['saturated']} / {m['allocator_status_steps']['saturated']} | {m['allocator_status_steps']['fallback']} "
                         f"| {b['tracking_max_abs']['vx_kmh']:.3f} / {m['tracking_max_abs']['vx_kmh']:.3f} |")
        lines.append("")
        if not args.no_sweep:
            lines += [f"## Horizon sweep on {args.sweep_scenario} (cf. seed 000 Fig. 16)", "",
                      "| H | energy (kJ) | vx SSE | yaw-rate SSE | solve mean (us) | p99 (us) | max (us) | fallbacks |",
                      "| --- | --- | --- | --- | --- | --- | --- | --- |"]
            sweep = []
            for h in range(1, 11):
                s = run(sim, args.sweep_scenario, "mpc-motor", os.path.join(tmp, f"sweep-{h}"),
                        ["--option", f"mpc.horizon={h}", "--no-trace"])
                sweep.append((h, s))
                t = s["solve_time_us"]
                lines.append(f"| {h} | {s['energy_kj']:.3f} | {s['tracking_sse']['vx']:.5g} | {s['tracking_sse']['yaw_rate']:.5g} "
                             f"| {t['mean']:.1f} | {t['p99']:.1f} | {t['max']:.0f} | {s['allocator_status_steps']['fallback']} |")
            data = os.path.join(tmp, "sweep.dat")
            with open(data, "w") as f:
                for h, s in sweep:
                    f.write(f"{h} {s['energy_kj']} {s['solve_time_us']['mean']} {s['solve_time_us']['p99']}\n")
            gnuplot(f"""set terminal pngcairo size 900,500
set output '{os.path.join(img_dir, 'seed000-horizon-sweep.png')}'
set xlabel 'prediction horizon H'
set ylabel 'energy (kJ)'
set y2label 'solve time (us)'
set y2tics
set ytics nomirror
set key top center
set grid
plot '{data}' using 1:2 with linespoints axes x1y1 title 'energy', \\
     '{data}' using 1:3 with linespoints axes x1y2 title 'solve mean', \\
     '{data}' using 1:4 with linespoints axes x1y2 title 'solve p99'
""")
            lines += ["", "![horizon sweep](img/seed000-horizon-sweep.png)", "",
                      "Solve times are wall-clock per control step inside the simulation on this shared 2-core machine;",
                      "max values include preemption by other processes. bench/alloc (`build/bin/bench_mpc_motor`) measures",
                      "the step in isolation.", ""]
    with open(args.doc, "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))
    block = ["`tools/results/seed000.py` (seed 000, vehicle-a, H = 6): energy of `mpc-motor` against the `static-qp` benchmark:", ""]
    block += ["| scenario | static-qp kJ | mpc-motor kJ | reduction | gap to the Ipopt bound (static-qp / mpc-motor) | vx SSE ratio | mpc solve mean / p99 us |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for sc in SCENARIOS:
        b, m = res[sc]["static-qp"], res[sc]["mpc-motor"]
        bk = res[sc]["bound"]["bound_kj"]
        block.append(f"| {sc} | {b['energy_kj']:.2f} | {m['energy_kj']:.2f} | {100 * (b['energy_kj'] - m['energy_kj']) / b['energy_kj']:.2f} % "
                     f"| {100 * (b['energy_kj'] - bk) / bk:.2f} % / {100 * (m['energy_kj'] - bk) / bk:.2f} % "
                     f"| {m['tracking_sse']['vx'] / b['tracking_sse']['vx']:.3f} | {m['solve_time_us']['mean']:.1f} / {m['solve_time_us']['p99']:.1f} |")
    readme = os.path.join(ROOT, "README.md")
    with open(readme) as f:
        text = f.read()
    tag, end_tag = "<!-- results:seed000 -->", "<!-- /results:seed000 -->"
    start = text.index(tag) + len(tag)
    with open(readme, "w") as f:
        f.write(text[:start] + "\n" + "\n".join(block) + "\n" + text[text.index(end_tag):])


if __name__ == "__main__":
    sys.exit(main())
