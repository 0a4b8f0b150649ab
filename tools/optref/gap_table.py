#!/usr/bin/env python3
"""Runs ev4wd-sim and ev4wd-optref bound for scenarios x strategies and prints the "gap to the Ipopt bound %"
table (docs/optref.md). Every number comes from the runs' summary.json and bound JSON files, kept in --out.

    tools/optref/gap_table.py --build build --map vehicle-a.map --out out/optref/gap \
        --scenarios accel-lanechange-decel nedc --strategies even map-opt --d-axis zero loss-min

The bound of a scenario is `ev4wd-optref bound --scenario S` (demand of a closed-loop `even` run, default
--sample-dt 0.05 s). With --own-demand, each run's own demand (its trace.csv) is bounded too.
"""
import argparse
import json
import os
import subprocess
import sys


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout}{p.stderr}")


def load(path):
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--map", required=True, help="optref map for map-opt (built for the scenario's vehicle)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scenarios", nargs="+", default=["accel-lanechange-decel", "nedc"])
    ap.add_argument("--strategies", nargs="+", default=["even", "map-opt"])
    ap.add_argument("--d-axis", nargs="+", default=["zero"], choices=["zero", "loss-min"])
    ap.add_argument("--sample-dt", default="0.05")
    ap.add_argument("--own-demand", action="store_true", help="also bound each run's own demand (slower)")
    a = ap.parse_args()
    sim = os.path.join(a.build, "bin", "ev4wd-sim")
    optref = os.path.join(a.build, "bin", "ev4wd-optref")
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for sc in a.scenarios:
        bound_path = os.path.join(a.out, f"bound_{sc}.json")
        run([optref, "bound", "--scenario", sc, "--sample-dt", a.sample_dt, "--out", bound_path])
        bound = load(bound_path)
        for st in a.strategies:
            for dax in a.d_axis:
                d = os.path.join(a.out, f"{sc}_{st}_{dax}")
                run([sim, "--scenario", sc, "--strategy", st, "--map", a.map, "--d-axis", dax, "--trace-every",
                     "10", "--out", d])
                s = load(os.path.join(d, "summary.json"))
                own = None
                if a.own_demand:
                    own_path = os.path.join(d, "bound_own.json")
                    run([optref, "bound", "--scenario", sc, "--trace", os.path.join(d, "trace.csv"),
                         "--sample-dt", a.sample_dt, "--out", own_path])
                    own = load(own_path)
                rows.append((sc, st, dax, s, bound, own))
    print("| scenario | strategy | d-axis | energy kJ | Ipopt bound kJ | gap to the Ipopt bound % | "
          "bound of own demand kJ | gap to it % | fallback steps | max vx error km/h |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for sc, st, dax, s, b, own in rows:
        e = s["energy_kj"]
        bk = b["bound_kj"]
        own_k = f"{own['bound_kj']:.3f}" if own else "-"
        own_gap = f"{100.0 * (e - own['bound_kj']) / own['bound_kj']:.2f}" if own else "-"
        print(f"| {sc} | {st} | {dax} | {e:.3f} | {bk:.3f} | {100.0 * (e - bk) / bk:.2f} | {own_k} | {own_gap} | "
              f"{s['allocator_status_steps']['fallback']} | {s['tracking_max_abs']['vx_kmh']:.3f} |")
    print()
    for sc in a.scenarios:
        b = load(os.path.join(a.out, f"bound_{sc}.json"))
        print(f"- bound {sc}: {b['bound_kj']:.3f} kJ (integration error estimate {b['error_estimate_kj']:.4f} kJ, "
              f"{b['samples']} blocks of {b['sample_dt_s']} s, {b['solved']} solved, {b['infeasible']} infeasible, "
              f"{b['failed']} failed), mechanical {b['mechanical_kj']:.3f} kJ, motor losses "
              f"{b['motor_losses_kj']:.3f} kJ, equal split {b['equal_split_kj']:.3f} kJ, zero-yaw variant "
              f"{b['bound_zero_yaw_kj']:.3f} kJ, demand {b['demand_source']}, vehicle {b['vehicle']} "
              f"[{b['fingerprint']}]")


if __name__ == "__main__":
    main()
