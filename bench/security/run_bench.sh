#!/usr/bin/env bash
# The cost of DDS Security (docs/security.md), measured in one run, plain against secured: sign (make-pki's
# default: every topic signed), encrypt (the wheel topics encrypted, the others signed) and sign-wheels (the wheel
# topics signed, the others access-controlled only: where the cost goes).
#   - discovery: launch to every service READY (summary launcher.ready_s), REPS_DISCOVERY short lockstep launches
#     per configuration, interleaved; median and range;
#   - lockstep NEDC (195,000 steps, four wheel processes): run wall time (launcher.run_wall_s), REPS_LOCKSTEP per
#     configuration, interleaved, and whether each equals ev4wd-sim;
#   - real time, RT_S seconds of NEDC at 1 kHz, REPS_REALTIME per configuration, interleaved: loop latency p50 /
#     p99 of the worst wheel and deadline misses (median over the repetitions).
#   bench/security/run_bench.sh [BUILD_DIR] [OUT_DIR]
#     (STRATEGY, RT_S, REPS_LOCKSTEP, REPS_DISCOVERY, REPS_REALTIME override)
# Not a test: no pass / fail; the report (OUT_DIR/report.txt) holds the figures docs/security.md quotes.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$build/bench-security}
strategy=${STRATEGY:-even}
rt_s=${RT_S:-30}
reps_lockstep=${REPS_LOCKSTEP:-1}
reps_discovery=${REPS_DISCOVERY:-5}
reps_realtime=${REPS_REALTIME:-2}
mkdir -p "$out"
export EV4WD_BUILD_DIR=$build
report=$out/report.txt
: >"$report"
echo "date $(date -u +%FT%TZ), $(nproc) CPUs, load before: $(cut -d' ' -f1-3 /proc/loadavg), strategy $strategy" |
  tee -a "$report"

# The PKIs (fresh each run: make-pki refuses to overwrite).
rm -rf "$out/pki-sign" "$out/pki-encrypt" "$out/pki-sign-wheels"
"$here/deploy/security/make-pki" --protection sign "$out/pki-sign" >/dev/null
"$here/deploy/security/make-pki" --protection encrypt "$out/pki-encrypt" >/dev/null
"$here/deploy/security/make-pki" --protection sign --other-topics none "$out/pki-sign-wheels" >/dev/null
configs=(plain sign encrypt sign-wheels)
secure_args() {
  [ "$1" = plain ] || echo "--secure $out/pki-$1"
}

"$build/bin/ev4wd-sim" --scenario nedc --strategy "$strategy" --no-trace --out "$out/sim-nedc" >/dev/null 2>&1

# 1. Discovery time to READY.
for i in $(seq 1 "$reps_discovery"); do
  for c in "${configs[@]}"; do
    # shellcheck disable=SC2046
    "$here/deploy/ev4wd-up" --mode lockstep --scenario nedc --duration 0.05 --strategy "$strategy" --no-trace \
      $(secure_args "$c") --out "$out/discovery-$c-$i" >"$out/discovery-$c-$i.log" 2>&1 ||
      echo "FAILED (discovery $c $i)" | tee -a "$report"
  done
done
# 2. Lockstep NEDC.
for i in $(seq 1 "$reps_lockstep"); do
  for c in "${configs[@]}"; do
    # shellcheck disable=SC2046
    "$here/deploy/ev4wd-up" --mode lockstep --scenario nedc --strategy "$strategy" --no-trace $(secure_args "$c") \
      --out "$out/lockstep-$c-$i" >"$out/lockstep-$c-$i.log" 2>&1 || echo "FAILED (lockstep $c $i)" | tee -a "$report"
  done
done
# 3. Real time.
for i in $(seq 1 "$reps_realtime"); do
  for c in "${configs[@]}"; do
    # shellcheck disable=SC2046
    "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --duration "$rt_s" --strategy "$strategy" --no-trace \
      --rt-priority 50 $(secure_args "$c") --out "$out/realtime-$c-$i" >"$out/realtime-$c-$i.log" 2>&1 ||
      echo "FAILED (realtime $c $i)" | tee -a "$report"
  done
done

python3 - "$out" "$reps_discovery" "$reps_lockstep" "$reps_realtime" <<'PY' | tee -a "$report"
import json, os, statistics, sys
out, nd, nl, nr = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
configs = ["plain", "sign", "encrypt", "sign-wheels"]
def load(p):
    return json.load(open(p)) if os.path.exists(p) else None
sim = load(f"{out}/sim-nedc/summary.json")
print("discovery, launch to every service READY (s), median [min, max] of", nd)
base = None
for c in configs:
    v = [j["launcher"]["ready_s"] for i in range(1, nd + 1) if (j := load(f"{out}/discovery-{c}-{i}/summary.json"))]
    if not v:
        print(f"  {c}: no run"); continue
    m = statistics.median(v); base = base or m
    print(f"  {c:11s} {m:.3f} [{min(v):.3f}, {max(v):.3f}]  x{m / base:.2f}")
print("lockstep NEDC, four wheel processes: run wall time (s), median of", nl)
base = None
for c in configs:
    js = [j for i in range(1, nl + 1) if (j := load(f"{out}/lockstep-{c}-{i}/summary.json"))]
    if not js:
        print(f"  {c}: no run"); continue
    m = statistics.median(j["launcher"]["run_wall_s"] for j in js); base = base or m
    same = all(j["energy_kj"] == sim["energy_kj"] and j["tracking_sse"] == sim["tracking_sse"] for j in js)
    prot = js[0]["security"]["wheel_topic_protection"]
    print(f"  {c:11s} {m:7.2f} s  {1e6 * m / js[0]['steps']:6.1f} us/step  x{m / base:.3f}  wheel topics {prot}; "
          f"equal to ev4wd-sim: {same}")
print("real time, NEDC at 1 kHz: loop latency of the worst wheel (us) and deadline misses, median of", nr,
      "(each run's figures in brackets)")
for c in configs:
    rs = [j["realtime"] for i in range(1, nr + 1) if (j := load(f"{out}/realtime-{c}-{i}/summary.json"))]
    if not rs:
        print(f"  {c}: no run"); continue
    med = lambda f: statistics.median(f(r) for r in rs)
    each = lambda f, fmt: "[" + ", ".join(fmt.format(f(r)) for r in rs) + "]"
    p50 = lambda r: r["worst_wheel_latency_us"]["p50"]
    p99 = lambda r: r["worst_wheel_latency_us"]["p99"]
    miss = lambda r: 100 * r["deadline_miss_rate"]
    print(f"  {c:11s} p50 {med(p50):6.1f} {each(p50, '{:.0f}')}  p99 {med(p99):6.1f} {each(p99, '{:.0f}')}  "
          f"misses {med(miss):.2f} % {each(miss, '{:.2f}')}")
PY
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$report"
