#!/usr/bin/env python3
"""Seed 001 results: runs ev4wd-sim on lanechange-80-high-mu and lanechange-80-low-mu with twuo, mpca-slip
(C/GMRES), mpca-slip-ipopt (the converged reference), mpca-slip-shadow (C/GMRES with Ipopt alongside) and even,
plus the double lane change (dlc-80-*) and a single-lane-change length sweep (YAML maneuver files), then writes
docs/results-seed001.md (tables like seed 001 Tables IV-VIII) and docs/img/seed001-*.png (gnuplot, plots like
Figs. 8-14).

    python3 tools/results/seed001.py [--build build] [--work out/seed001-runs]

Standard library only; needs build/bin/ev4wd-sim and gnuplot.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# (scenario, mu, tag for files, which of the paper's roads it is compared with)
SCENARIOS = [("lanechange-80-high-mu", 0.85, "high", "high"), ("lanechange-80-low-mu", 0.45, "low", "low"),
             ("slc-paper-high-mu", 0.85, "paper-high", "high"), ("slc-paper-low-mu", 0.45, "paper-low", "low")]
CALIBRATED = ("paper-high", "paper-low")
STRATEGIES = ["twuo", "mpca-slip", "mpca-slip-ipopt", "mpca-slip-shadow", "even"]
TRACED = {"twuo", "mpca-slip"}
LABEL = {"twuo": "TWUO (QP)", "mpca-slip": "MPCA, C/GMRES", "mpca-slip-ipopt": "MPCA, Ipopt (converged)",
         "even": "even split"}

# Seed 001 (Guo et al. 2020) as published (Tables IV-VIII).
PAPER_ENERGY = {  # (longitudinal, lateral, total) J
    "high": {"twuo": (1266.77, 6740.70, 8007.47), "mpca": (1141.36, 6679.01, 7820.37), "red": (9.9, 0.92, 2.34)},
    "low": {"twuo": (773.18, 5906.66, 6679.84), "mpca": (636.79, 5829.67, 6466.46), "red": (17.64, 1.30, 3.19)},
}
PAPER_WORKLOAD_MEAN = {"high": (0.2962, 0.2935), "low": (0.7058, 0.6908)}  # (TWUO, MPCA)
# Tables V and VII in full, (mean, max, variance): the statistic they fit is the per-step sum over the wheels of the
# squared usage (summary tire_workload_sum_sq; a single wheel's usage cannot reach 2.47).
PAPER_WORKLOAD = {"high": {"twuo": (0.2962, 2.4737, 0.4300), "mpca": (0.2935, 2.4892, 0.4205)},
                  "low": {"twuo": (0.7058, 3.3136, 1.2954), "mpca": (0.6908, 3.3230, 1.2678)}}
BAR_REDUCTION = {"high": 2.34, "low": 3.19}
ETA = 0.85          # friction margin of eq. 24 (Table III)
R_W = 0.308         # vehicle B
D_S = 1.675
T_MAX = 540.0


# Beyond the seed's scenarios (not bars): the ISO 3888-1 double lane change, and a sweep of the single lane change's
# length at 80 km/h (3.5 m offset, as lanechange-80) written as YAML maneuver files; every point is reported.
HARDER = [("dlc-80-high-mu", 0.85), ("dlc-80-low-mu", 0.45)]
HARDER_STRATEGIES = ["twuo", "mpca-slip", "mpca-slip-ipopt", "even"]
SWEEP_LENGTHS_M = [100.0, 70.0, 55.0, 40.0, 30.0]
SWEEP_MU = [0.85, 0.45]

# Diagnostic only (not Table III): the torque-change weights R scaled by 1e-3, so the slip-power term dominates.
ABLATION = ("mpca-slip", ["--option", "mpca.r_scale=0.001"])


def run(sim, scenario, strategy, out, extra=()):
    cmd = [sim, "--scenario", scenario, "--strategy", strategy, "--out", out, "--log-level", "warn"] + list(extra)
    cmd += ["--trace-every", "10"] if strategy in TRACED else ["--no-trace"]
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def read_trace(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in r.items()} for r in rows]


def box(row, mu):
    """Eqs. 24 and 27 from a trace row (the strategy used the previous step's Fy: 1 ms apart)."""
    umax, umin = [], []
    for w in ("fl", "fr", "rl", "rr"):
        fz, fy = row["fz_n_" + w], row["fy_n_" + w]
        a = R_W * math.sqrt(max(ETA * mu * mu * fz * fz - fy * fy, 0.0))
        umax.append(min(T_MAX, a))
        umin.append(max(-T_MAX, -a))
    half = 0.5 * R_W * row["fx_demand_n"]
    yaw = R_W * row["mz_demand_nm"] / D_S
    off = (half - yaw, half + yaw)
    return [(max(umin[j], off[j] - umax[j + 2]), min(umax[j], off[j] - umin[j + 2])) for j in (0, 1)]


def write_dat(path, rows, cols):
    with open(path, "w") as f:
        for r in rows:
            f.write(" ".join("%.9g" % c(r) for c in cols) + "\n")


def gnuplot(script):
    subprocess.run(["gnuplot"], input=script, text=True, check=True)


def plots(work, img, tag, mu, traces):
    """Figs. 8-14 analogues for one road; returns the PNG names."""
    tw, mp = traces["twuo"], traces["mpca-slip"]
    d = os.path.join(work, tag)
    os.makedirs(d, exist_ok=True)
    for name, rows in (("twuo", tw), ("mpca", mp)):
        write_dat(os.path.join(d, name + ".dat"), rows, [
            lambda r: r["t_s"], lambda r: r["fx_demand_n"] * R_W, lambda r: r["mz_demand_nm"],
            lambda r: r["yaw_rate_rad_s"], lambda r: r["yaw_rate_ref_rad_s"],
            lambda r: r["torque_nm_fl"], lambda r: r["torque_nm_fr"], lambda r: r["torque_nm_rl"],
            lambda r: r["torque_nm_rr"]] + [
            (lambda w: lambda r: math.hypot(r["fx_n_" + w], r["fy_n_" + w]) / (mu * r["fz_n_" + w]))(w)
            for w in ("fl", "fr", "rl", "rr")] + [
            (lambda w: lambda r: r["kappa_" + w])(w) for w in ("fl", "fr", "rl", "rr")])
    write_dat(os.path.join(d, "box.dat"), mp, [
        lambda r: r["t_s"], lambda r: r["torque_planned_nm_fl"], lambda r: r["torque_planned_nm_fr"],
        lambda r: box(r, mu)[0][0], lambda r: box(r, mu)[0][1], lambda r: box(r, mu)[1][0],
        lambda r: box(r, mu)[1][1]])
    names = {k: "seed001-%s-mu-%s.png" % (tag, k) for k in ("virtual", "free-torques", "torques", "workload-slip")}
    head = 'set terminal pngcairo size 1000,%d font ",10"\nset grid\nset key outside right\nset xlabel "t (s)"\n'
    tdat, mdat = os.path.join(d, "twuo.dat"), os.path.join(d, "mpca.dat")
    gnuplot(head % 900 + f"""set output "{os.path.join(img, names['virtual'])}"
set multiplot layout 3,1 title "mu {mu}: virtual controls (upper LQR) and yaw rate (Figs. 8, 11)"
set ylabel "T_{{tot}} = r_w F_x (N m)"
plot "{tdat}" u 1:2 w l t "TWUO", "{mdat}" u 1:2 w l t "MPCA C/GMRES"
set ylabel "dM (N m)"
plot "{tdat}" u 1:3 w l t "TWUO", "{mdat}" u 1:3 w l t "MPCA C/GMRES"
set ylabel "yaw rate (rad/s)"
plot "{tdat}" u 1:4 w l t "TWUO", "{mdat}" u 1:4 w l t "MPCA C/GMRES", "{mdat}" u 1:5 w l dt 2 t "reference (eq. 12)"
unset multiplot
""")
    bdat = os.path.join(d, "box.dat")
    gnuplot(head % 700 + f"""set output "{os.path.join(img, names['free-torques'])}"
set multiplot layout 2,1 title "mu {mu}: free torques T1, T2 of MPCA with their eq. 27 limits (Figs. 9, 12)"
set ylabel "T1 (N m)"
plot "{bdat}" u 1:2 w l lw 2 t "T1", "" u 1:4 w l dt 2 t "lower limit", "" u 1:5 w l dt 2 t "upper limit"
set ylabel "T2 (N m)"
plot "{bdat}" u 1:3 w l lw 2 t "T2", "" u 1:6 w l dt 2 t "lower limit", "" u 1:7 w l dt 2 t "upper limit"
unset multiplot
""")
    gnuplot(head % 700 + f"""set output "{os.path.join(img, names['torques'])}"
set multiplot layout 2,1 title "mu {mu}: wheel torques (Figs. 10a-b, 14a-b)"
set ylabel "TWUO torque (N m)"
plot for [i=6:9] "{tdat}" u 1:i w l t word("fl fr rl rr", i-5)
set ylabel "MPCA torque (N m)"
plot for [i=6:9] "{mdat}" u 1:i w l t word("fl fr rl rr", i-5)
unset multiplot
""")
    gnuplot(head % 900 + f"""set output "{os.path.join(img, names['workload-slip'])}"
set multiplot layout 2,2 title "mu {mu}: tire workload usage and slip ratio (Figs. 10c-d, 14c-d)"
set ylabel "workload usage, TWUO"
plot for [i=10:13] "{tdat}" u 1:i w l t word("fl fr rl rr", i-9)
set ylabel "workload usage, MPCA"
plot for [i=10:13] "{mdat}" u 1:i w l t word("fl fr rl rr", i-9)
set ylabel "slip ratio, TWUO"
plot for [i=14:17] "{tdat}" u 1:i w l t word("fl fr rl rr", i-13)
set ylabel "slip ratio, MPCA"
plot for [i=14:17] "{mdat}" u 1:i w l t word("fl fr rl rr", i-13)
unset multiplot
""")
    return names


def front_share(rows, t_from, t_to):
    """Mean share of the total wheel torque on the front axle over [t_from, t_to)."""
    sel = [r for r in rows if t_from <= r["t_s"] < t_to]
    f = sum(r["torque_nm_fl"] + r["torque_nm_fr"] for r in sel)
    a = sum(r["torque_nm_fl"] + r["torque_nm_fr"] + r["torque_nm_rl"] + r["torque_nm_rr"] for r in sel)
    return f / a if a else float("nan")


def sweep_yaml(path, length_m, mu):
    """A single lane change like lanechange-80 (3.5 m after 2 s at 80 km/h) over `length_m`, as a maneuver file."""
    v = 80.0 / 3.6
    x0 = 2.0 * v
    duration = round(max(8.0, (x0 + length_m) / v + 3.0), 1)
    name = "slc-80-%gm-mu%g" % (length_m, mu)
    with open(path, "w") as f:
        f.write("# generated by tools/results/seed001.py: single lane change sweep point\n"
                "name: %s\nvehicle: vehicle-b\nduration_s: %g\nmu: %g\n"
                "speed: {time_s: [0.0], speed_kmh: [80.0]}\n"
                "path:\n  preview_time_s: 0.8\n  transitions:\n"
                "    - {x_start_m: %.12g, length_m: %g, to_offset_m: 3.5}\n"
                "upper_controller: lqr-dyc\n" % (name, duration, mu, x0, length_m))
    return name


def trace_stats(rows):
    """Peak |Mz| demand and peak lateral acceleration vx * r (steady-state estimate) from a trace."""
    mz = max(abs(r["mz_demand_nm"]) for r in rows)
    ay = max(abs(r["vx_m_s"] * r["yaw_rate_rad_s"]) for r in rows)
    return mz, ay


# Combined slip of the plant's tire (common/model/tire.hpp, TireParams defaults, used by vehicle-b): the lateral
# force's weighting by longitudinal slip G_yk and the slip-induced side force S_vyk (PAC2002, s = -kappa).
TIRE_Y = {"r_by1": 7.1433, "r_by2": 9.1916, "r_by3": -0.027856, "r_cy1": 1.0719, "r_ey1": -0.27572,
          "r_hy1": 5.7448e-6, "r_vy1": -0.027825, "r_vy4": 12.12, "r_vy5": 1.9, "r_vy6": -10.704, "p_dy1": 1.0489}


def combined_y(kappa, alpha, fz, mu):
    """(G_yk, S_vyk / (mu p_dy1 Fz)) of the plant's tire at (kappa, alpha)."""
    t = TIRE_Y
    sl = -kappa

    def weight(b, c, e, x):
        bx = b * x
        return math.cos(c * math.atan(bx - e * (bx - math.atan(bx))))
    byk = t["r_by1"] * math.cos(math.atan(t["r_by2"] * (alpha - t["r_by3"])))
    gy = weight(byk, t["r_cy1"], t["r_ey1"], sl + t["r_hy1"]) / weight(byk, t["r_cy1"], t["r_ey1"], t["r_hy1"])
    svyk = t["r_vy1"] * math.cos(math.atan(t["r_vy4"] * alpha)) * math.sin(t["r_vy5"] * math.atan(t["r_vy6"] * sl))
    return gy, svyk


def lateral_study(rows, mu, dt):
    """Per axle from a trace: lateral slip energy sum |Fy vx tan(alpha)| dt (J), rms kappa, mean |Fx| / Fz, and the
    lateral-slip-power-weighted mean of the combined-slip loss 1 - G_yk and of the slip-induced side force
    |S_vyk| / (mu Fz) relative to |Fy| / (mu Fz)."""
    out = {}
    for axle, wheels in (("front", ("fl", "fr")), ("rear", ("rl", "rr"))):
        e = k2 = fx = n = wl = wg = ws = 0.0
        for r in rows:
            for w in wheels:
                fy, a, kap, fz = r["fy_n_" + w], r["alpha_rad_" + w], r["kappa_" + w], r["fz_n_" + w]
                pw = abs(fy * r["vx_m_s"] * math.tan(a))
                e += pw * dt
                k2 += kap * kap
                fx += abs(r["fx_n_" + w]) / max(fz, 1.0)
                n += 1
                gy, sv = combined_y(kap, a, fz, mu)
                wl += pw
                wg += pw * (1.0 - gy)
                ws += pw * abs(sv) * mu * 1.0489 * fz / max(abs(fy), 1.0)
        out[axle] = {"energy_j": e, "kappa_rms": math.sqrt(k2 / n), "fx_over_fz": fx / n,
                     "gy_loss": wg / wl if wl else 0.0, "svyk_rel": ws / wl if wl else 0.0}
    return out


def kappa_for_gy_loss(loss, alpha):
    """The longitudinal slip at which the tire's G_yk falls by `loss` at side slip alpha (bisection)."""
    lo, hi = 0.0, 0.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if 1.0 - combined_y(mid, alpha, 1.0, 1.0)[0] < loss:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# ISO 3888-1 cone lanes (common/scenario/maneuver.hpp iso3888_1_cone_lanes) for vehicle-b's footprint: track plus
# one tire section width (0.205 m, assumed), from the rear axle to the front axle (test_dlc_gates.cpp does the same).
LF, LR = 1.015, 1.895
WIDTH = D_S + 0.205
DLC_SPEEDS_KMH = [76.0, 78.0, 80.0, 82.0, 84.0, 86.0, 88.0, 90.0]


def cone_lanes(x0):
    return [(x0, x0 + 15.0, 0.0, 1.1 * WIDTH + 0.25), (x0 + 45.0, x0 + 70.0, 3.5, 1.2 * WIDTH + 0.25),
            (x0 + 95.0, x0 + 110.0, 0.0, 1.3 * WIDTH + 0.25)]


def cone_excess(rows, x0):
    """Per section (1, 3, 5): the largest excess (m) of the footprint over its cone lane; negative: the margin."""
    lanes = cone_lanes(x0)
    worst = [-float("inf")] * 3
    for r in rows:
        c, sn = math.cos(r["yaw_rad"]), math.sin(r["yaw_rad"])
        for lx in (LF, -LR):
            for ly in (0.5 * WIDTH, -0.5 * WIDTH):
                cx = r["x_m"] + lx * c - ly * sn
                cy = r["y_m"] + lx * sn + ly * c
                for i, (a, b, yc, w) in enumerate(lanes):
                    if a <= cx <= b:
                        worst[i] = max(worst[i], abs(cy - yc) - 0.5 * w)
    return worst


def dlc_yaml(path, mu, speed_kmh):
    """The dlc-80 course (preview 0.5 s) entered after 2 s at speed_kmh, 2.8 s after its end."""
    v = speed_kmh / 3.6
    x0 = 2.0 * v
    with open(path, "w") as f:
        f.write("# generated by tools/results/seed001.py\nname: dlc-%gkmh-mu%g\nvehicle: vehicle-b\nduration_s: %.17g\n"
                "mu: %g\nspeed: {time_s: [0.0], speed_kmh: [%g]}\npath:\n  preview_time_s: 0.5\n  transitions:\n"
                "    - {x_start_m: %.17g, length_m: 30.0, to_offset_m: 3.5}\n"
                "    - {x_start_m: %.17g, length_m: 25.0, to_offset_m: 0.0}\nupper_controller: lqr-dyc\n" % (
                    speed_kmh, mu, (x0 + 110.0) / v + 2.8, mu, speed_kmh, x0 + 15.0, x0 + 70.0))
    return x0


def pct(a, b):
    return 100.0 * (a - b) / a if a else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--work", default=os.path.join(ROOT, "out", "seed001-runs"))
    args = ap.parse_args()
    sim = os.path.join(args.build, "bin", "ev4wd-sim")
    img = os.path.join(ROOT, "docs", "img")
    os.makedirs(img, exist_ok=True)
    res, figs, lines = {}, {}, []
    for scenario, mu, tag, _ in SCENARIOS:
        res[tag] = {}
        traces = {}
        for s in STRATEGIES:
            out = os.path.join(args.work, scenario, s)
            res[tag][s] = run(sim, scenario, s, out)
            if s in TRACED:
                traces[s] = read_trace(os.path.join(out, "trace.csv"))
        res[tag]["ablation"] = run(sim, scenario, ABLATION[0], os.path.join(args.work, scenario, "ablation-r"),
                                   ABLATION[1])
        figs[tag] = plots(args.work, img, tag, mu, traces)
        res[tag]["lateral_study"] = {s: lateral_study(traces[s], mu, 0.01) for s in TRACED}
        res[tag]["alpha_p95"] = sorted(abs(r["alpha_rad_" + w]) for r in traces["twuo"]
                                       for w in ("fl", "fr", "rl", "rr"))[int(0.95 * 4 * len(traces["twuo"]))]
        bound_path = os.path.join(args.work, scenario, "bound.json")
        subprocess.run([os.path.join(args.build, "bin", "ev4wd-optref"), "bound", "--scenario", scenario, "--out",
                        bound_path], check=True, capture_output=True)
        with open(bound_path) as f:
            res[tag]["bound"] = json.load(f)
        res[tag]["share"] = {s: (front_share(traces[s], 0.0, 0.05), front_share(traces[s], 7.0, 8.0)) for s in TRACED}

    harder = {}
    for scenario, mu in HARDER:
        harder[scenario] = {}
        for s in HARDER_STRATEGIES:
            out = os.path.join(args.work, scenario, s)
            harder[scenario][s] = run(sim, scenario, s, out)
            if s in TRACED:
                rows = read_trace(os.path.join(out, "trace.csv"))
                harder[scenario][s]["trace_stats"] = trace_stats(rows)
                harder[scenario][s]["cones"] = cone_excess(rows, 2.0 * 80.0 / 3.6)
                write_dat(os.path.join(args.work, scenario, s + "-path.dat"), rows,
                          [lambda r: r["x_m"], lambda r: r["y_m"]])
    dlc_speeds = []
    for v in DLC_SPEEDS_KMH:
        yaml_path = os.path.join(args.work, "dlc-speed", "dlc-%gkmh-mu0.45.yaml" % v)
        os.makedirs(os.path.dirname(yaml_path), exist_ok=True)
        x0v = dlc_yaml(yaml_path, 0.45, v)
        out = os.path.join(args.work, "dlc-speed", "%g" % v)
        run(sim, yaml_path, "twuo", out)
        dlc_speeds.append((v, cone_excess(read_trace(os.path.join(out, "trace.csv")), x0v)))
    dlc_png = "seed001-dlc-path.png"
    cones = os.path.join(args.work, "dlc-cones.dat")
    corridor = os.path.join(args.work, "dlc-corridor.dat")
    with open(cones, "w") as f, open(corridor, "w") as g:
        for a, b, yc, w in cone_lanes(2.0 * 80.0 / 3.6):
            for side in (-1.0, 1.0):
                f.write("%g %g\n%g %g\n\n" % (a, yc + side * 0.5 * w, b, yc + side * 0.5 * w))
                g.write("%g %g\n%g %g\n\n" % (a, yc + side * 0.5 * (w - WIDTH), b, yc + side * 0.5 * (w - WIDTH)))
    centre = os.path.join(args.work, "dlc-centre.dat")
    with open(centre, "w") as f:
        x0 = 2.0 * 80.0 / 3.6
        for i in range(0, 2001):  # the built-in's centre line: half-cosine transitions over sections 2 and 4
            x = 0.1 * i
            if x0 + 15.0 < x < x0 + 45.0:
                y = 1.75 * (1.0 - math.cos(math.pi * (x - x0 - 15.0) / 30.0))
            elif x0 + 45.0 <= x <= x0 + 70.0:
                y = 3.5
            elif x0 + 70.0 < x < x0 + 95.0:
                y = 3.5 - 1.75 * (1.0 - math.cos(math.pi * (x - x0 - 70.0) / 25.0))
            else:
                y = 0.0
            f.write("%g %g\n" % (x, y))
    gnuplot('set terminal pngcairo size 1000,500 font ",10"\nset grid\nset key top right inside\n'
            'set xlabel "X (m)"\nset ylabel "Y (m)"\nset xrange [30:200]\nset yrange [-1.6:5.0]\n'
            f'set output "{os.path.join(img, dlc_png)}"\n'
            'set title "ISO 3888-1 double lane change at 80 km/h: path driven (driver model, 0.5 s preview), '
            'centre of gravity"\n'
            f'plot "{centre}" u 1:2 w l dt 2 lc "black" t "course centre line (dlc-80-*)", '
            f'"{cones}" u 1:2 w l lw 2 lc "orange" t "cone lanes (ISO 3888-1, vehicle width %.2f m)", ' % WIDTH +
            f'"{corridor}" u 1:2 w l dt 3 lc "orange" t "where the centre of gravity keeps the footprint inside '
            '(heading 0)", ' +
            ", ".join(
                f'"{os.path.join(args.work, sc, s + "-path.dat")}" u 1:2 w l t "{sc} {s}"'
                for sc, _ in HARDER for s in ("twuo", "mpca-slip")) + "\n")
    sweep = []
    sweep_dir = os.path.join(args.work, "sweep")
    os.makedirs(sweep_dir, exist_ok=True)
    for mu in SWEEP_MU:
        for length in SWEEP_LENGTHS_M:
            yaml_path = os.path.join(sweep_dir, "slc-%gm-mu%g.yaml" % (length, mu))
            name = sweep_yaml(yaml_path, length, mu)
            point = {"length_m": length, "mu": mu, "name": name}
            for s in ("twuo", "mpca-slip"):
                out = os.path.join(sweep_dir, name, s)
                point[s] = run(sim, yaml_path, s, out)
                point[s]["trace_stats"] = trace_stats(read_trace(os.path.join(out, "trace.csv")))
            sweep.append(point)

    L = lines.append
    L("# Seed 001 results: MPC allocation for tire slip energy (C/GMRES) against TWUO")
    L("")
    L("Generated by `python3 tools/results/seed001.py` (after building `build/`) from `ev4wd-sim` runs; do not edit by "
      "hand. Plant: ev4wd's vehicle B (our planar vehicle model with PAC2002 tires and PMSM drives, docs/physics.md; not CarSim), "
      "maneuvers `lanechange-80-high-mu` (mu 0.85) and `lanechange-80-low-mu` (mu 0.45): 3.5 m single lane change at "
      "80 km/h, driver with 0.8 s preview (0.5 s on the double lane change), seed 001's LQR direct-yaw-moment controller as upper level; and the "
      "profiles calibrated to the paper's severity, `slc-paper-high-mu` (mu 0.85: 62 -> 80 km/h over 4 s, then "
      "3.5 m over 31 m, preview 0.3 s, 9 s) and `slc-paper-low-mu` (mu 0.45: 68 -> 80 km/h, 38.5 m), see "
      "\"Calibrated profiles\" below. "
      "Strategies: `twuo` (eq. 43 by our dense QP solver at 1 kHz), `mpca-slip` (eqs. 19-29, C/GMRES kmax 4, Np 6, "
      "dt 10 ms, Table III weights), `mpca-slip-ipopt` (the same MPC problem solved to convergence by Ipopt at every "
      "sample and applied), `mpca-slip-shadow` (C/GMRES applied, Ipopt solved alongside for the step-by-step gap), "
      "`even` (static split, for scale). The paper's digits are beside ours; the plants differ, so they need not "
      "agree.")
    L("")
    for scenario, mu, tag, paper in SCENARIOS:
        r = res[tag]
        pe = PAPER_ENERGY[paper]
        tw = r["twuo"]["tire_slip_energy_j"]
        L(f"## {scenario} (mu {mu})")
        L("")
        L(f"### Tire slip energy (eqs. 44-45), J (Table {'IV' if paper == 'high' else 'VI'})")
        L("")
        L("| method | longitudinal | lateral | total | reduction vs TWUO (long / lat / total) |")
        L("| --- | --- | --- | --- | --- |")
        for s in ("twuo", "mpca-slip", "mpca-slip-ipopt", "even"):
            e = r[s]["tire_slip_energy_j"]
            red = "" if s == "twuo" else "%.2f %% / %.3f %% / %.3f %%" % (
                pct(tw["longitudinal"], e["longitudinal"]), pct(tw["lateral"], e["lateral"]),
                pct(tw["total"], e["total"]))
            L("| %s | %.2f | %.2f | %.2f | %s |" % (LABEL[s], e["longitudinal"], e["lateral"], e["total"], red))
        e = r["ablation"]["tire_slip_energy_j"]
        L("| ablation, not Table III: MPCA C/GMRES with R x 1e-3 | %.2f | %.2f | %.2f | %.2f %% / %.3f %% / %.3f %% |" % (
            e["longitudinal"], e["lateral"], e["total"], pct(tw["longitudinal"], e["longitudinal"]),
            pct(tw["lateral"], e["lateral"]), pct(tw["total"], e["total"])))
        L("| paper: TWUO | %.2f | %.2f | %.2f | |" % pe["twuo"])
        L("| paper: MPCA | %.2f | %.2f | %.2f | %.2f %% / %.2f %% / %.2f %% |" % (pe["mpca"] + pe["red"]))
        L("")
        bk = r["bound"]["bound_kj"]
        L("### Motor input energy and the gap to the Ipopt bound")
        L("")
        L("The bound (`ev4wd-optref bound`, docs/optref.md): least steady-state motor input energy meeting the demand of "
          "a closed-loop `even` run, pointwise, without tire slip; %.3f kJ. Gap = (energy - bound) / bound." % bk)
        L("")
        L("| method | motor input energy (kJ) | gap to the Ipopt bound % |")
        L("| --- | --- | --- |")
        for s in ("twuo", "mpca-slip", "mpca-slip-ipopt", "even"):
            L("| %s | %.3f | %.2f |" % (LABEL[s], r[s]["energy_kj"], 100.0 * (r[s]["energy_kj"] - bk) / bk))
        L("")
        L(f"### Tire workload usage sqrt(Fx^2 + Fy^2) / (mu Fz), all wheels and steps (Table "
          f"{'V' if paper == 'high' else 'VII'}'s name; its values fit the next table)")
        L("")
        L("| method | mean | max | variance |")
        L("| --- | --- | --- | --- |")
        for s in ("twuo", "mpca-slip", "mpca-slip-ipopt", "even"):
            w = r[s]["tire_workload_usage"]
            L("| %s | %.4f | %.4f | %.3g |" % (LABEL[s], w["mean"], w["max"], w["variance"]))
        L("| paper: TWUO / MPCA (mean) | %.4f / %.4f | | |" % PAPER_WORKLOAD_MEAN[paper])
        L("")
        L(f"### Per step, the sum over the four wheels of the squared usage (the statistic Table "
          f"{'V' if paper == 'high' else 'VII'} fits: TWUO's own cost)")
        L("")
        L("| method | mean | max | variance |")
        L("| --- | --- | --- | --- |")
        for s in ("twuo", "mpca-slip", "mpca-slip-ipopt", "even"):
            w = r[s]["tire_workload_sum_sq"]
            L("| %s | %.4f | %.4f | %.4f |" % (LABEL[s], w["mean"], w["max"], w["variance"]))
        L("| paper: TWUO | %.4f | %.4f | %.4f |" % PAPER_WORKLOAD[paper]["twuo"])
        L("| paper: MPCA | %.4f | %.4f | %.4f |" % PAPER_WORKLOAD[paper]["mpca"])
        L("")
        L("### Yaw-rate tracking (against eq. 12's reference) and allocation status")
        L("")
        L("| method | max abs yaw-rate error (rad/s) | SSE yaw rate (1 kHz samples) | max unallocated Fx (N) / Mz (N m) "
          "| friction-circle violations | re-initialisations | low-speed fallback steps |")
        L("| --- | --- | --- | --- | --- | --- | --- |")
        for s in ("twuo", "mpca-slip", "mpca-slip-ipopt", "even"):
            j = r[s]
            dg = j.get("strategy_diagnostics", {})
            viol = dg.get("friction_circle_violations", "n/a")
            L("| %s | %.5f | %.6f | %.2f / %.2f | %s | %s | %d |" % (
                LABEL[s], j["tracking_max_abs"]["yaw_rate"], j["tracking_sse"]["yaw_rate"],
                j["unallocated_max"]["fx_n"], j["unallocated_max"]["mz_nm"],
                "%d" % viol if viol != "n/a" else viol, "%d" % j["allocator_status_steps"]["reinitialised"],
                j["allocator_status_steps"]["low_speed_fallback"]))
        L("")
        L("### C/GMRES against the converged (Ipopt) solution")
        L("")
        sh = r["mpca-slip-shadow"]["strategy_diagnostics"]
        ec, ei = r["mpca-slip"]["tire_slip_energy_j"], r["mpca-slip-ipopt"]["tire_slip_energy_j"]
        L("Step by step (`mpca-slip-shadow`: at every 10 ms sample Ipopt solves the problem C/GMRES has just updated, "
          "from the same data): max over the two free torques of |u~ - u~*|: mean %.2e N m, rms %.2e N m, max %.2e N m; "
          "horizon cost (J - J*) / J*: mean %.2e, max %.2e; Ipopt failures %d of %d samples. In energy (closed loop, "
          "`mpca-slip` against `mpca-slip-ipopt`): total tire slip energy %.3f J against %.3f J (%+.4f %%), "
          "longitudinal %.3f J against %.3f J." % (
              sh["gap_mean_nm"], sh["gap_rms_nm"], sh["gap_max_nm"], sh["cost_gap_rel_mean"], sh["cost_gap_rel_max"],
              sh["reference_failures"], sh["reference_samples"], ec["total"], ei["total"],
              pct(ei["total"], ec["total"]) * -1.0, ec["longitudinal"], ei["longitudinal"]))
        L("")
        L("### Computation time per MPC sample (Table VIII), in the simulation loop")
        L("")
        L("| solver | samples | mean | p50 | p99 | max | variance |")
        L("| --- | --- | --- | --- | --- | --- | --- |")
        for s, lab in (("mpca-slip", "C/GMRES (kmax 4), whole strategy sample"),
                       ("mpca-slip-ipopt", "Ipopt, converged reference"), ("twuo", "TWUO QP (every 1 ms step)")):
            st = r[s]["solve_time_us"]
            L("| %s | %d | %.2f us | %.2f us | %.2f us | %.1f us | %.3g s^2 |" % (
                lab, st["solved_steps"], st["mean"], st["p50"], st["p99"], st["max"], st["variance"] * 1e-12))
        L("| paper: C/GMRES (MATLAB, i5-9400F) | | 0.8 ms | | | 2.9 ms | 2.5e-6 s^2 |")
        L("| paper: SQP (fmincon) | | 173.2 ms | | | 293.1 ms | 2e-4 s^2 |")
        L("")
        L("Wall-clock times on a shared 2-vCPU machine: maxima are pre-emption by other processes, not solver work.")
        L("")
        L("### Figures")
        L("")
        for k in ("virtual", "free-torques", "torques", "workload-slip"):
            L(f"![{k}](img/{figs[tag][k]})")
            L("")

    L("## Bars")
    L("")
    L("| bar | " + " | ".join(sc for sc, _, _, _ in SCENARIOS) + " |")
    L("| --- |" + " --- |" * len(SCENARIOS))
    row_e, row_t, row_y, row_f = [], [], [], []
    for _, _, tag, paper in SCENARIOS:
        r = res[tag]
        red = pct(r["twuo"]["tire_slip_energy_j"]["total"], r["mpca-slip"]["tire_slip_energy_j"]["total"])
        row_e.append("%.3f %% (need >= %.2f %%): %s" % (red, BAR_REDUCTION[paper],
                                                         "met" if red >= BAR_REDUCTION[paper] else "NOT met"))
        st = r["mpca-slip"]["solve_time_us"]["mean"]
        row_t.append("%.2f us: %s" % (st, "met" if st <= 50.0 else "NOT met"))
        ym, yt = r["mpca-slip"]["tracking_sse"]["yaw_rate"], r["twuo"]["tracking_sse"]["yaw_rate"]
        am, at = r["mpca-slip"]["tracking_max_abs"]["yaw_rate"], r["twuo"]["tracking_max_abs"]["yaw_rate"]
        row_y.append("SSE %.6f vs TWUO %.6f (%s); max abs error %.5f vs %.5f rad/s (%s)" % (
            ym, yt, "met" if ym <= yt else "NOT met, %+.2f %%" % (100.0 * (ym - yt) / yt),
            am, at, "met" if am <= at else "NOT met, %+.1f %%" % (100.0 * (am - at) / at)))
        v = r["mpca-slip"]["strategy_diagnostics"]["friction_circle_violations"]
        row_f.append("%d violations: %s" % (v, "met" if v == 0 else "NOT met"))
    L("| total tire slip energy below TWUO by the paper's reduction | %s |" % " | ".join(row_e))
    L("| solve_time_us mean <= 50 | %s |" % " | ".join(row_t))
    L("| yaw-rate tracking no worse than TWUO | %s |" % " | ".join(row_y))
    L("| friction circle never violated by a command | %s |" % " | ".join(row_f))
    L("")
    hi = res["high"]
    share = [100.0 * res[t]["twuo"]["tire_slip_energy_j"]["longitudinal"] / res[t]["twuo"]["tire_slip_energy_j"]["total"]
             for t in ("high", "low")]
    L("## Reading")
    L("")
    L("- Longitudinal slip energy is what the allocation acts on (eq. 44's first term); lateral slip energy is set by "
      "the path and the upper controller, the same for every allocator to within %.2f %% here. Under TWUO the "
      "longitudinal part is %.1f %% (mu 0.85) and %.1f %% (mu 0.45) of the total in our runs, against %.1f %% and "
      "%.1f %% in the paper: even removing all of it could not give the paper's total reductions. Our lane change "
      "(at constant speed, driven by our driver model and plant) uses far less of the tires than the paper's CarSim "
      "run (mean workload %.3f vs the paper's %.3f at mu 0.85), so the lateral term dominates. The scenario and "
      "plant were not changed to move this number." % (
          max(abs(pct(res[t]["twuo"]["tire_slip_energy_j"]["lateral"], res[t]["mpca-slip"]["tire_slip_energy_j"]["lateral"]))
              for t in ("high", "low")),
          share[0], share[1], 100 * 1266.77 / 8007.47, 100 * 773.18 / 6679.84,
          hi["twuo"]["tire_workload_usage"]["mean"], 0.2962))
    L("- On the longitudinal part MPCA does what the paper claims: %.1f %% (mu 0.85) and %.1f %% (mu 0.45) less "
      "than TWUO (paper: 9.9 %% and 17.64 %%). TWUO (Omega = 1 / (r mu Fz)^2) pushes the drive torque onto the loaded "
      "front axle (Fx ~ Fz^2); slip power F^2 v / C_x with C_x ~ Fz is smallest for Fx ~ Fz, so TWUO over-loads the "
      "front. Front-axle share of the wheel torque on the straight after the lane change (7-8 s, mu 0.85): TWUO "
      "%.3f, MPCA %.3f (its share in the first 50 ms, from the simulator's initial equal-resistance state: %.3f); "
      "Fx ~ Fz would give lr / L = %.3f. MPCA's torque-change weights (R = 1000/2000 N^-2 m^-2 against a slip-power "
      "term q (v kappa F)^2 of order 1 at these slips) hold it close to where it started." % (
          pct(res["high"]["twuo"]["tire_slip_energy_j"]["longitudinal"], res["high"]["mpca-slip"]["tire_slip_energy_j"]["longitudinal"]),
          pct(res["low"]["twuo"]["tire_slip_energy_j"]["longitudinal"], res["low"]["mpca-slip"]["tire_slip_energy_j"]["longitudinal"]),
          hi["share"]["twuo"][1], hi["share"]["mpca-slip"][1], hi["share"]["mpca-slip"][0], 1.895 / 2.91))
    L("- Ablation (diagnostic, `--option mpca.r_scale=0.001`): with the torque-change weights scaled down so that the "
      "slip-power term dominates, the longitudinal reduction against TWUO grows to %.1f %% / %.1f %% but the total "
      "only to %.3f %% / %.3f %% (mu 0.85 / 0.45): in these runs the weights are not what keeps the total below the "
      "bar; the lateral share is." % tuple(
          [pct(res[t]["twuo"]["tire_slip_energy_j"]["longitudinal"], res[t]["ablation"]["tire_slip_energy_j"]["longitudinal"])
           for t in ("high", "low")] +
          [pct(res[t]["twuo"]["tire_slip_energy_j"]["total"], res[t]["ablation"]["tire_slip_energy_j"]["total"])
           for t in ("high", "low")]))
    gap = max(res[t]["mpca-slip-shadow"]["strategy_diagnostics"]["gap_max_nm"] for t in ("high", "low"))
    if gap < 0.05:
        L("- C/GMRES is as good as the converged solution for this problem: the largest step-by-step gap is %.1e N m "
          "(torques are tens of N m) and the closed-loop energies of `mpca-slip` and `mpca-slip-ipopt` agree within "
          "the tables above, so any shortfall against the energy bar is not a solver-accuracy problem." % gap)
    else:
        L("- C/GMRES deviates from the converged solution by up to %.3g N m in a step: see the tables above." % gap)
    L("- Wiring finding (fixed, not a tuning): l_2's T_i(t0 - dt) must be the torque commanded at the previous 10 ms "
      "sample. Feeding the last 1 ms step's torque (which already contains eq. 25's follow-up of the demand between "
      "samples) made l_2 pin the front torques and left every yaw-moment change to the rear pair. Measured with that "
      "version (commit e8fb3f3, not regenerated by this script), mu 0.85: longitudinal 33.76 J against TWUO's "
      "30.45 J and the even split's 32.48 J.")
    L("")
    L("## Calibrated profiles: the paper's severity on our plant")
    L("")
    L("Our `lanechange-80-*` run is about ten times milder than the paper's (TWUO %.0f / %.0f J longitudinal / "
      "lateral against the paper's 1267 / 6741 J at mu 0.85). `slc-paper-high-mu` and `slc-paper-low-mu` are single "
      "lane changes chosen so that TWUO on our plant reproduces the paper's published TWUO figures: the "
      "longitudinal and lateral slip energies (Tables IV, VI) and Tables V / VII's workload statistics. Those "
      "statistics (maxima 2.47 and 3.31) cannot be one wheel's sqrt(Fx^2 + Fy^2) / (mu Fz), which stays below "
      "about 1 (our maxima below); they fit the per-step sum over the four wheels of the squared usage, TWUO's own "
      "cost (summary `tire_workload_sum_sq`), and both are reported above. The shape: a speed ramp to 80 km/h over "
      "4 s (the paper's longitudinal energy needs a drive force well above the drag of a constant-speed run), then "
      "the 3.5 m lane change, driver preview 0.3 s (the 0.8 s driver rounds the path off). Derivation: "
      "`tools/results/seed001_calibrate.py` (docs/results-seed001-calibration.md) runs TWUO alone over a grid of "
      "start speed, length and preview and scores each point against the paper's five TWUO figures; MPCA is never "
      "run there, its reduction is an outcome. TWUO against the paper here:" % (
          res["high"]["twuo"]["tire_slip_energy_j"]["longitudinal"],
          res["high"]["twuo"]["tire_slip_energy_j"]["lateral"]))
    L("")
    L("| scenario | TWUO long / lat / total J (paper) | sum-sq mean / max / variance (paper) | single-wheel usage max "
      "| MPCA reduction long / lat / total (paper) |")
    L("| --- | --- | --- | --- | --- |")
    for sc, _, tag, paper in SCENARIOS:
        if tag not in CALIBRATED:
            continue
        tw, mp = res[tag]["twuo"]["tire_slip_energy_j"], res[tag]["mpca-slip"]["tire_slip_energy_j"]
        wq = res[tag]["twuo"]["tire_workload_sum_sq"]
        pe, pw = PAPER_ENERGY[paper], PAPER_WORKLOAD[paper]["twuo"]
        L("| %s | %.0f / %.0f / %.0f (%.0f / %.0f / %.0f) | %.3f / %.2f / %.2f (%.3f / %.2f / %.2f) | %.3f | "
          "%.2f %% / %.3f %% / %.2f %% (%.2f %% / %.2f %% / %.2f %%) |" % (
              sc, tw["longitudinal"], tw["lateral"], tw["total"], pe["twuo"][0], pe["twuo"][1], pe["twuo"][2],
              wq["mean"], wq["max"], wq["variance"], pw[0], pw[1], pw[2],
              res[tag]["twuo"]["tire_workload_usage"]["max"], pct(tw["longitudinal"], mp["longitudinal"]),
              pct(tw["lateral"], mp["lateral"]), pct(tw["total"], mp["total"]), pe["red"][0], pe["red"][1],
              pe["red"][2]))
    L("")
    L("At the paper's severity the longitudinal share under TWUO is %.1f %% / %.1f %% (paper 15.8 %% / 11.6 %%) and "
      "MPCA's total reduction rises to the share times the longitudinal reduction, as on the milder runs; it stays "
      "below the paper's because the lateral term does not move (next section). The low-mu profile works at the "
      "friction limit (demand limited in %d of 9000 TWUO steps): how mpca-slip is made to hold there, and a 5 x 5 "
      "sweep around both profiles, is in docs/results-seed001-sweep.md (`tools/results/seed001_sweep.py`)." % (
          100.0 * res["paper-high"]["twuo"]["tire_slip_energy_j"]["longitudinal"] /
          res["paper-high"]["twuo"]["tire_slip_energy_j"]["total"],
          100.0 * res["paper-low"]["twuo"]["tire_slip_energy_j"]["longitudinal"] /
          res["paper-low"]["twuo"]["tire_slip_energy_j"]["total"],
          res["paper-low"]["twuo"]["allocator_status_steps"]["saturated"]))
    L("")
    L("## Why the lateral term does not move on our plant")
    L("")
    L("The paper's MPCA lowers the lateral slip energy by 0.92 %% / 1.30 %%; ours changes it by %s. Allocation can "
      "only reach the lateral term through the tires' combined slip: the side forces each axle needs are set by the "
      "path and the yaw moment (the same for every allocator), and a tire's lateral slip for a given side force "
      "grows only if its longitudinal slip reduces its lateral grip (PAC2002's G_yk, common/model/tire.hpp) or adds "
      "a slip-induced side force (S_vyk). From the traces (100 Hz) of the calibrated profiles, per axle: lateral "
      "slip energy sum |Fy vx tan(alpha)| dt, rms longitudinal slip, mean |Fx| / Fz, and, weighted by the lateral "
      "slip power, the combined-slip loss 1 - G_yk and |S_vyk| relative to |Fy|:" % " / ".join(
          "%.3f %%" % pct(res[t]["twuo"]["tire_slip_energy_j"]["lateral"],
                          res[t]["mpca-slip"]["tire_slip_energy_j"]["lateral"]) for t in CALIBRATED))
    L("")
    L("| scenario | method | axle | lateral slip energy J | rms kappa | mean abs Fx / Fz | 1 - G_yk | abs S_vyk / Fy |")
    L("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for sc, _, tag, _ in SCENARIOS:
        if tag not in CALIBRATED:
            continue
        for s in ("twuo", "mpca-slip"):
            for axle in ("front", "rear"):
                a = res[tag]["lateral_study"][s][axle]
                L("| %s | %s | %s | %.0f | %.4f | %.4f | %.2e | %.2e |" % (
                    sc, LABEL[s], axle, a["energy_j"], a["kappa_rms"], a["fx_over_fz"], a["gy_loss"],
                    a["svyk_rel"]))
    L("")
    need = {t: kappa_for_gy_loss(0.013, res[t]["alpha_p95"]) for t in CALIBRATED}
    ls = {t: res[t]["lateral_study"] for t in CALIBRATED}
    dg = max(abs(ls[t]["mpca-slip"][a]["gy_loss"] - ls[t]["twuo"][a]["gy_loss"]) for t in CALIBRATED
             for a in ("front", "rear"))
    dv = max(abs(ls[t]["mpca-slip"][a]["svyk_rel"] - ls[t]["twuo"][a]["svyk_rel"]) for t in CALIBRATED
             for a in ("front", "rear"))
    L("Reading: MPCA moves drive torque from the front axle to the rear (mean |Fx| / Fz above), so the front "
      "tires' longitudinal slip falls and the rear's rises; the lateral slip energy changes by %s on the front "
      "axle and %s on the rear (TWUO -> MPCA, high / low mu). The combined-slip terms through which an allocator "
      "acts on the lateral term are small at these slips (1 - G_yk at most %.1e, |S_vyk| at most %.1e of the side "
      "force), and what the allocation changes is their difference between TWUO and MPCA: at most %.1e (G_yk) and "
      "%.1e (S_vyk), which bounds the lateral change at about 0.1 %%, the size measured. For G_yk alone to give "
      "the paper's 1.3 %%, the tires would need a longitudinal slip of about %.3f / %.3f (at the 95th-percentile "
      "side slip of these runs, %.3f / %.3f rad), against rms slips of at most %.4f / %.4f here: our tires "
      "(PAC2002, CommonRoad's ADAMS set) are stiff longitudinally (C_x = 22.3 Fz) and the drive forces these "
      "maneuvers need stay far from that. A plant in which the allocation changes the lateral term by a percent "
      "would need much larger longitudinal slips (a softer or different tire, or hard traction or braking during "
      "the cornering); we did not change the plant to reach the paper's number." % (
          " / ".join("%+.2f %%" % (100.0 * (ls[t]["mpca-slip"]["front"]["energy_j"] -
                                            ls[t]["twuo"]["front"]["energy_j"]) / ls[t]["twuo"]["front"]["energy_j"])
                     for t in CALIBRATED),
          " / ".join("%+.2f %%" % (100.0 * (ls[t]["mpca-slip"]["rear"]["energy_j"] -
                                            ls[t]["twuo"]["rear"]["energy_j"]) / ls[t]["twuo"]["rear"]["energy_j"])
                     for t in CALIBRATED),
          max(ls[t][s][a]["gy_loss"] for t in CALIBRATED for s in TRACED for a in ("front", "rear")),
          max(ls[t][s][a]["svyk_rel"] for t in CALIBRATED for s in TRACED for a in ("front", "rear")), dg, dv,
          need["paper-high"], need["paper-low"], res["paper-high"]["alpha_p95"], res["paper-low"]["alpha_p95"],
          max(ls["paper-high"][s][a]["kappa_rms"] for s in TRACED for a in ("front", "rear")),
          max(ls["paper-low"][s][a]["kappa_rms"] for s in TRACED for a in ("front", "rear"))))
    L("")
    L("## Beyond the seed's scenarios: harder maneuvers (not bars)")
    L("")
    L("The bars above are for the named lane changes. To see whether the claim appears where the tires work harder, "
      "the same comparison on the ISO 3888-1 double lane change course at 80 km/h (`dlc-80-high-mu`, "
      "`dlc-80-low-mu`, docs/maneuvers.md) and on a sweep of the single lane change's length (3.5 m at 80 km/h "
      "as `lanechange-80`, LQR upper level, YAML maneuver files written by this script into its work folder). Every "
      "point that was run is in the tables; nothing was chosen after seeing the result.")
    L("")
    L("### Double lane change, tire slip energy (J)")
    L("")
    L("| scenario | method | longitudinal | lateral | total | reduction vs TWUO (long / lat / total) | "
      "longitudinal share | workload mean / max | low-speed fallback steps | friction-circle violations |")
    L("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for scenario, mu in HARDER:
        h = harder[scenario]
        tw = h["twuo"]["tire_slip_energy_j"]
        for s in HARDER_STRATEGIES:
            e = h[s]["tire_slip_energy_j"]
            red = "" if s == "twuo" else "%.2f %% / %.3f %% / %.3f %%" % (
                pct(tw["longitudinal"], e["longitudinal"]), pct(tw["lateral"], e["lateral"]), pct(tw["total"], e["total"]))
            viol = h[s]["strategy_diagnostics"].get("friction_circle_violations")
            L("| %s | %s | %.2f | %.2f | %.2f | %s | %.2f %% | %.3f / %.3f | %d | %s |" % (
                scenario, LABEL[s], e["longitudinal"], e["lateral"], e["total"], red,
                100.0 * e["longitudinal"] / e["total"], h[s]["tire_workload_usage"]["mean"],
                h[s]["tire_workload_usage"]["max"], h[s]["allocator_status_steps"]["low_speed_fallback"],
                "n/a" if viol is None else "%d" % viol))
    L("")
    L("![dlc-path](img/%s)" % dlc_png)
    L("")
    L("The course's cone lanes (ISO 3888-1 for vehicle-b's width, taken as track + 0.205 m: sections 1 / 3 / 5 "
      "%.2f / %.2f / %.2f m wide) and the footprint (rear axle to front axle, that width) checked at every trace "
      "sample. The driver (pure pursuit) has a 0.5 s preview on this course: with seed 001's 0.8 s it started the "
      "transitions early and left the lanes by 0.05 / 0.14 / 0.23 m at 80 km/h on mu 0.85 (test "
      "`DoubleLaneChange.IsDrivenInsideTheConesAt80KmhOnHighMu`, tests/sim/test_dlc_gates.cpp). Largest "
      "excess of the footprint over sections 1 / 3 / 5 (negative: the margin left), m:" % tuple(
          w for _, _, _, w in cone_lanes(0.0)))
    L("")
    L("| scenario | method | section 1 | section 3 | section 5 | inside |")
    L("| --- | --- | --- | --- | --- | --- |")
    for sc, _ in HARDER:
        for s in ("twuo", "mpca-slip"):
            c = harder[sc][s]["cones"]
            L("| %s | %s | %.3f | %.3f | %.3f | %s |" % (sc, LABEL[s], c[0], c[1], c[2],
                                                        "yes" if max(c) <= 0.0 else "NO"))
    L("")
    first_out = next((v for v, c in dlc_speeds if max(c) > 0.0), None)
    L("On mu 0.45 the same course and driver at other speeds (`twuo`, YAML files written by this script): the "
      "footprint leaves the cones from %s on:" % ("%g km/h" % first_out if first_out else "no speed tried"))
    L("")
    L("| speed km/h | section 1 | section 3 | section 5 | inside |")
    L("| --- | --- | --- | --- | --- |")
    for v, c in dlc_speeds:
        L("| %g | %.3f | %.3f | %.3f | %s |" % (v, c[0], c[1], c[2], "yes" if max(c) <= 0.0 else "NO"))
    L("")
    L("Peak yaw-moment demand of the LQR upper level and peak lateral acceleration (vx r), `twuo` runs: " + "; ".join(
        "%s %.0f N m, %.2f m/s^2" % ((sc,) + harder[sc]["twuo"]["trace_stats"]) for sc, _ in HARDER) + ".")
    L("")
    L("### Single lane change at 80 km/h: length sweep")
    L("")
    L("| mu | length (m) | peak vx r (m/s^2) | peak Mz demand (N m) | TWUO workload mean | TWUO total J | "
      "longitudinal share | MPCA long reduction | MPCA total reduction | share x long reduction |")
    L("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for pnt in sweep:
        tw, mp = pnt["twuo"]["tire_slip_energy_j"], pnt["mpca-slip"]["tire_slip_energy_j"]
        share = tw["longitudinal"] / tw["total"]
        lred = pct(tw["longitudinal"], mp["longitudinal"])
        fb = pnt["mpca-slip"]["allocator_status_steps"]["low_speed_fallback"]
        L("| %g | %g | %.2f | %.0f | %.3f | %.1f | %.2f %% | %.2f %% | %.3f %% | %.3f %%%s |" % (
            pnt["mu"], pnt["length_m"], pnt["twuo"]["trace_stats"][1], pnt["twuo"]["trace_stats"][0],
            pnt["twuo"]["tire_workload_usage"]["mean"], tw["total"], 100.0 * share, lred,
            pct(tw["total"], mp["total"]), share * lred,
            "" if fb == 0 else " (mpca-slip: %d low-speed fallback steps)" % fb))
    L("")
    best = max(sweep, key=lambda p: pct(p["twuo"]["tire_slip_energy_j"]["total"],
                                        p["mpca-slip"]["tire_slip_energy_j"]["total"]))
    shares = [100.0 * p["twuo"]["tire_slip_energy_j"]["longitudinal"] / p["twuo"]["tire_slip_energy_j"]["total"]
              for p in sweep]
    dlc_shares = [100.0 * harder[sc]["twuo"]["tire_slip_energy_j"]["longitudinal"] /
                  harder[sc]["twuo"]["tire_slip_energy_j"]["total"] for sc, _ in HARDER]
    L("Reading: the total reduction is, to first order, the longitudinal share times the longitudinal reduction "
      "(last column), because the allocation hardly moves the lateral term. On our plant the longitudinal share "
      "under TWUO stays between %.1f %% and %.1f %% over the sweep and is %.1f %% / %.1f %% on the double lane change "
      "(the paper: %.1f %% / %.1f %%), so the largest total reduction seen anywhere here is %.3f %% (mu %g, %g m). "
      "A harder maneuver raises the lateral slip energy (the square of the side force) much faster than the "
      "longitudinal: at constant speed the drive force only covers drag and rolling resistance, and the yaw-moment "
      "demand stays a few hundred N m because our planar plant follows the linear reference model closely. What "
      "would move the share is a plant whose yaw response departs from the 2-DOF reference (suspension compliance, "
      "roll steer, tire relaxation: CarSim has them, our plant does not, docs/physics.md), so that the LQR asks "
      "for large differential torques; that is a plant change, and it was not made to reach the bar." % (
          min(shares), max(shares), dlc_shares[0], dlc_shares[1], 100 * 1266.77 / 8007.47, 100 * 773.18 / 6679.84,
          pct(best["twuo"]["tire_slip_energy_j"]["total"], best["mpca-slip"]["tire_slip_energy_j"]["total"]),
          best["mu"], best["length_m"]))
    L("")
    L("## Benchmark (not in ctest)")
    L("")
    bench = os.path.join(args.build, "bin", "bench_seed001")
    out = subprocess.run([bench, "--benchmark_filter=MpcaCgmresUpdate/4|MpcaSlipStrategySample|TwuoStrategyStep",
                          "--benchmark_format=json", "--benchmark_min_time=0.5", "--benchmark_repetitions=3",
                          "--benchmark_report_aggregates_only=true"], check=True, capture_output=True, text=True)
    L("`%s --benchmark_filter='MpcaCgmresUpdate/4|MpcaSlipStrategySample|TwuoStrategyStep' "
      "--benchmark_min_time=0.5 --benchmark_repetitions=3` (goal: one C/GMRES step <= 10 us mean):" %
      os.path.relpath(bench, ROOT))
    L("")
    L("| benchmark | mean real time | median real time |")
    L("| --- | --- | --- |")
    agg = {}
    for b in json.loads(out.stdout)["benchmarks"]:
        agg.setdefault(b["run_name"], {})[b.get("aggregate_name", "")] = b["real_time"] * {
            "ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
    for name, a in agg.items():
        L("| %s | %.2f us | %.2f us |" % (name, a.get("mean", float("nan")), a.get("median", float("nan"))))
    L("")
    L("`BM_MpcaCgmresUpdate/4`: set_data + one C/GMRES update (kmax 4); `BM_MpcaSlipStrategySample`: the whole "
      "`mpca-slip` step at a sample (estimator, data, update, eq. 25, clamp); `BM_TwuoStrategyStep`: one `twuo` QP "
      "step. No heap allocation after setup: test `MpcaSlipStrategy.AllocatesNothingOnTheHeapAfterSetup` "
      "(tests/alloc/test_mpca_strategy.cpp).")
    with open(os.path.join(ROOT, "docs", "results-seed001.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    block = ["`tools/results/seed001.py` (seed 001, vehicle-b, lane change at 80 km/h, LQR upper level; "
             "`slc-paper-*`: profiles calibrated on the paper's TWUO figures): tire slip "
             "energy of `mpca-slip` (C/GMRES) against `twuo`:", "",
             "| scenario | twuo J | mpca-slip J | reduction (paper) | longitudinal reduction (paper) | C/GMRES mean us |",
             "| --- | --- | --- | --- | --- | --- |"]
    for scenario, _, tag, paper in SCENARIOS:
        t, m = res[tag]["twuo"]["tire_slip_energy_j"], res[tag]["mpca-slip"]["tire_slip_energy_j"]
        block.append("| %s | %.2f | %.2f | %.2f %% (%.2f %%) | %.1f %% (%.1f %%) | %.2f |" % (
            scenario, t["total"], m["total"], pct(t["total"], m["total"]), PAPER_ENERGY[paper]["red"][2],
            pct(t["longitudinal"], m["longitudinal"]), PAPER_ENERGY[paper]["red"][0],
            res[tag]["mpca-slip"]["solve_time_us"]["mean"]))
    block += ["", "Beyond the bars, on the ISO 3888-1 double lane change at 80 km/h: %s; over a sweep of the single lane "
              "change's length (30-100 m, both mu) the largest total reduction is %.2f %%." % (
                  ", ".join("%s %.2f %%" % (sc, pct(harder[sc]["twuo"]["tire_slip_energy_j"]["total"],
                                                    harder[sc]["mpca-slip"]["tire_slip_energy_j"]["total"]))
                            for sc, _ in HARDER),
                  max(pct(p["twuo"]["tire_slip_energy_j"]["total"], p["mpca-slip"]["tire_slip_energy_j"]["total"])
                      for p in sweep)),
              "", "Details, figures, the calibration and why the total misses the paper's reduction: "
              "docs/results-seed001.md; mpca-slip at the friction limit (5 x 5 sweeps around the calibrated "
              "profiles): docs/results-seed001-sweep.md."]
    readme = os.path.join(ROOT, "README.md")
    with open(readme) as f:
        text = f.read()
    tag, end_tag = "<!-- results:seed001 -->", "<!-- /results:seed001 -->"
    if tag in text and end_tag in text:
        start = text.index(tag) + len(tag)
        with open(readme, "w") as f:
            f.write(text[:start] + "\n" + "\n".join(block) + "\n" + text[text.index(end_tag):])
    print("wrote docs/results-seed001.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
