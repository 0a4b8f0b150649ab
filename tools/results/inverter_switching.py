#!/usr/bin/env python3
"""The inverter's switching energies as functions of current: the least-squares fit of the model's
E(I) = a + b I + c I^2 (common/model/inverter_loss.hpp) to datasheet-class points, over the drive's current range.

Reads deploy/params/igbt-650v-400a-switching.csv (E_on, E_off, E_rec per pulse at 300 V, 150 C), fits the IGBT's
E_on + E_off and the diode's E_rec separately (relative least squares: every point's error counts in per cent,
so the low currents where the drives run are not outweighed by the large energies at the rating), prints the
coefficients in the vehicle yaml's units, the fit's largest error over the drive's range, and writes
docs/img/inverter-switching-fit.png and docs/physics.md's block between <!-- results:inverter-switching --> and
<!-- /results:inverter-switching -->.

usage: tools/results/inverter_switching.py [--lo 10] [--hi 80] [--no-doc]
"""
import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plotting import gnuplot  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
POINTS = os.path.join(ROOT, "deploy", "params", "igbt-650v-400a-switching.csv")
LINEAR = {"ts": 16.0 / 400.0, "rec": 6.5 / 400.0}  # the linear model it replaces: mJ per A through zero


def read_points(path):
    rows = []
    with open(path) as f:
        header = None
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            cells = line.split(",")
            if header is None:
                header = cells
                continue
            if len(cells) != len(header):
                sys.exit(f"{path}:{n}: {len(cells)} fields, expected {len(header)}")
            try:
                rows.append({k: float(v) for k, v in zip(header, cells)})
            except ValueError:
                sys.exit(f"{path}:{n}: not a number")
    return rows


def solve3(a, y):
    """Gaussian elimination with partial pivoting for a 3 x 3 system."""
    m = [row[:] + [v] for row, v in zip(a, y)]
    for c in range(3):
        p = max(range(c, 3), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(c + 1, 3):
            f = m[r][c] / m[c][c]
            for k in range(c, 4):
                m[r][k] -= f * m[c][k]
    x = [0.0, 0.0, 0.0]
    for r in (2, 1, 0):
        x[r] = (m[r][3] - sum(m[r][k] * x[k] for k in range(r + 1, 3))) / m[r][r]
    return x


def fit(currents, energies, rated):
    """min sum ((a + b I + c I^2 - E) / E)^2 subject to E(I) non-decreasing up to the rating (c >= -b / (2 rated)):
    the model takes E(I) >= 0 and rising over [0, rated] (params_io checks it), which a concave E_rec fitted over
    low currents alone can break. Returns (a, b, c) and whether the constraint was active."""
    ata = [[0.0] * 3 for _ in range(3)]
    aty = [0.0] * 3
    for i, e in zip(currents, energies):
        w = 1.0 / (e * e)
        basis = (1.0, i, i * i)
        for r in range(3):
            aty[r] += w * basis[r] * e
            for c in range(3):
                ata[r][c] += w * basis[r] * basis[c]
    k = solve3(ata, aty)
    if k[2] >= -k[1] / (2.0 * rated):
        return k, False
    # On the constraint's boundary: E = a + b (I - I^2 / (2 rated)), two unknowns.
    s = [[0.0, 0.0], [0.0, 0.0]]
    y = [0.0, 0.0]
    for i, e in zip(currents, energies):
        w = 1.0 / (e * e)
        f = (1.0, i - i * i / (2.0 * rated))
        for r in range(2):
            y[r] += w * f[r] * e
            for c in range(2):
                s[r][c] += w * f[r] * f[c]
    det = s[0][0] * s[1][1] - s[0][1] * s[1][0]
    a = (y[0] * s[1][1] - s[0][1] * y[1]) / det
    b = (s[0][0] * y[1] - s[1][0] * y[0]) / det
    return [a, b, -b / (2.0 * rated)], True


def poly(k, i):
    return k[0] + k[1] * i + k[2] * i * i


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lo", type=float, default=10.0, help="lowest current of the fit, A")
    ap.add_argument("--hi", type=float, default=80.0, help="highest current of the fit, A")
    ap.add_argument("--rated", type=float, default=400.0, help="the module's rated current (I_C nom), A")
    ap.add_argument("--f-sw", type=float, default=10000.0, help="switching frequency, Hz (vehicle-a-inv's f_sw_hz)")
    ap.add_argument("--no-doc", action="store_true", help="print only; leave docs/ alone")
    args = ap.parse_args()
    rows = read_points(POINTS)
    inside = [r for r in rows if args.lo <= r["current_a"] <= args.hi]
    if len(inside) < 4:
        sys.exit(f"{POINTS}: {len(inside)} points in [{args.lo}, {args.hi}] A, need at least 4")
    cur = [r["current_a"] for r in inside]
    fits = {
        "ts": fit(cur, [r["e_on_mj"] + r["e_off_mj"] for r in inside], args.rated),
        "rec": fit(cur, [r["e_rec_mj"] for r in inside], args.rated),
    }
    bound = {name: active for name, (_, active) in fits.items()}
    fits = {name: k for name, (k, _) in fits.items()}
    energy = {"ts": lambda r: r["e_on_mj"] + r["e_off_mj"], "rec": lambda r: r["e_rec_mj"]}
    lines = []
    for name, k in fits.items():
        errs = [(poly(k, r["current_a"]) - energy[name](r)) / energy[name](r) for r in inside]
        lin = [(LINEAR[name] * r["current_a"] - energy[name](r)) / energy[name](r) for r in inside]
        lines.append((name, k, max(errs, key=abs), max(lin, key=abs)))
    # yaml units: J, J/A, J/A^2, six significant digits; a curve held on the constraint keeps it after rounding
    # (c moved towards zero by one unit of its last digit if rounding broke b + 2 c rated >= 0).
    print("inverter yaml (per pulse at ref_voltage_v = 300 V):")
    for name, k, _, _ in lines:
        a, b, c = (float(f"{x * 1e-3:.6g}") for x in k)
        if b + 2.0 * c * args.rated < 0.0:
            exp = int(f"{c:.5e}".split("e")[1])
            c = float(f"{c + 10.0 ** (exp - 5):.6g}")
        print(f"  e_{name}_a_j: {a:.6g}")
        print(f"  e_{name}_b_j_per_a: {b:.6g}")
        print(f"  e_{name}_c_j_per_a2: {c:.6g}")
    for name, k, err, lin in lines:
        print(f"{name}: largest error over {args.lo:g}-{args.hi:g} A {100 * err:+.2f} % (the linear model "
              f"{100 * lin:+.1f} %){'; held non-decreasing up to the rating' if bound[name] else ''}")
    if args.no_doc:
        return
    img = os.path.join(ROOT, "docs", "img", "inverter-switching-fit.png")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "points.dat")
        with open(data, "w") as f:
            for r in rows:
                f.write(f"{r['current_a']} {r['e_on_mj'] + r['e_off_mj']} {r['e_rec_mj']}\n")
        kt, kr = fits["ts"], fits["rec"]

        def curves(points, before):
            return (f"plot '{data}' using 1:2 with points pt 7 title 'E_on + E_off{points}', \\\n"
                    f"     {kt[0]} + {kt[1]}*x + {kt[2]}*x*x with lines lw 2 title 'IGBT fit', \\\n"
                    f"     {LINEAR['ts']}*x with lines dt 2 title 'linear model{before}', \\\n"
                    f"     '{data}' using 1:3 with points pt 5 title 'E_rec{points}', \\\n"
                    f"     {kr[0]} + {kr[1]}*x + {kr[2]}*x*x with lines lw 2 title 'diode fit', \\\n"
                    f"     {LINEAR['rec']}*x with lines dt 2 title 'linear model{before}'")
        gnuplot(f"""set terminal pngcairo size 1000,450 noenhanced
set output '{img}'
set multiplot layout 1,2 title 'Switching energy per pulse, 300 V, 150 C: datasheet-class points and the model (grey: the fit range)'
set grid
set key top left
set xlabel 'current (A)'
set ylabel 'energy per pulse (mJ)'
set object 1 rect from {args.lo},graph 0 to {args.hi},graph 1 back fc rgb '#eeeeee' fs solid noborder
set xrange [0:420]
{curves(" (points)", " (before)")}
set xrange [0:{args.hi * 1.25}]
set yrange [0:*]
{curves("", " (before)")}
unset multiplot
""")
    block = ["Fit (`tools/results/inverter_switching.py`; points: `deploy/params/igbt-650v-400a-switching.csv`, "
             f"fit over {args.lo:g}-{args.hi:g} A, relative least squares), per pulse at 300 V, 150 C:", "",
             "| device | a (mJ) | b (mJ/A) | c (mJ/A^2) | largest error over the fit range | the linear model's "
             "| held rising up to the rating |",
             "| --- | ---: | ---: | ---: | ---: | ---: | --- |"]
    label = {"ts": "IGBT, E_on + E_off", "rec": "diode, E_rec"}
    for name, k, err, lin in lines:
        block.append(f"| {label[name]} | {k[0]:.4f} | {k[1]:.5f} | {k[2]:.3e} | {100 * err:+.2f} % | "
                     f"{100 * lin:+.1f} % | {'yes' if bound[name] else 'no (free fit)'} |")
    idle_w = 3.0 * args.f_sw * (fits["ts"][0] + fits["rec"][0]) * 1e-3
    block += ["", f"The offsets are lost at every pulse: an inverter modulating at {args.f_sw / 1e3:g} kHz, 300 V "
              f"loses 3 f_sw (a_T + a_D) = {idle_w:.1f} W at any current, also at zero.", "",
              "![switching energy fit](img/inverter-switching-fit.png)"]
    doc = os.path.join(ROOT, "docs", "physics.md")
    with open(doc) as f:
        text = f.read()
    start, end = "<!-- results:inverter-switching -->", "<!-- /results:inverter-switching -->"
    if start not in text or end not in text:
        sys.exit(f"{doc}: markers {start} ... {end} not found")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    with open(doc, "w") as f:
        f.write(head + start + "\n" + "\n".join(block) + "\n" + end + tail)
    print(f"wrote {doc} and {img}")


if __name__ == "__main__":
    main()
