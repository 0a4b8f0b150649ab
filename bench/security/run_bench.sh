#!/usr/bin/env bash
# The cost of DDS Security (docs/security.md), measured in one run, plain against secured: the wheel topics signed
# (make-pki --protection sign, the default) and encrypted (--protection encrypt), every other topic signed in both.
#   - discovery: launch to every service READY (summary launcher.ready_s), REPS_DISCOVERY short lockstep launches
#     per configuration, interleaved; median and range;
#   - lockstep NEDC (195,000 steps, four wheel processes): run wall time (launcher.run_wall_s), REPS_LOCKSTEP per
#     configuration, interleaved, and whether each equals ev4wd-sim;
#   - real time, RT_S seconds of NEDC at 1 kHz: loop latency p50 / p99 (worst wheel) and deadline misses.
#   bench/security/run_bench.sh [BUILD_DIR] [OUT_DIR]   (STRATEGY, RT_S, REPS_LOCKSTEP, REPS_DISCOVERY override)
# Not a test: no pass / fail; the report (OUT_DIR/report.txt) holds the figures docs/security.md quotes.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$build/bench-security}
strategy=${STRATEGY:-even}
rt_s=${RT_S:-30}
reps_lockstep=${REPS_LOCKSTEP:-1}
reps_discovery=${REPS_DISCOVERY:-5}
mkdir -p "$out"
export EV4WD_BUILD_DIR=$build
report=$out/report.txt
: >"$report"
echo "date $(date -u +%FT%TZ), $(nproc) CPUs, load before: $(cut -d' ' -f1-3 /proc/loadavg), strategy $strategy" |
  tee -a "$report"

# The PKIs (fresh each run: make-pki refuses to overwrite).
rm -rf "$out/pki-sign" "$out/pki-encrypt"
"$here/deploy/security/make-pki" --protection sign "$out/pki-sign" >/dev/null
"$here/deploy/security/make-pki" --protection encrypt "$out/pki-encrypt" >/dev/null
configs=(plain sign encrypt)
secure_args() {
  case "$1" in
    plain) ;;
    sign) echo "--secure $out/pki-sign" ;;
    encrypt) echo "--secure $out/pki-encrypt" ;;
  esac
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
for c in "${configs[@]}"; do
  # shellcheck disable=SC2046
  "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --duration "$rt_s" --strategy "$strategy" --no-trace \
    --rt-priority 50 $(secure_args "$c") --out "$out/realtime-$c" >"$out/realtime-$c.log" 2>&1 ||
    echo "FAILED (realtime $c)" | tee -a "$report"
done

python3 - "$out" "$reps_discovery" "$reps_lockstep" <<'PY' | tee -a "$report"
import json, os, statistics, sys
out, nd, nl = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
configs = ["plain", "sign", "encrypt"]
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
    print(f"  {c:8s} {m:.3f} [{min(v):.3f}, {max(v):.3f}]  x{m / base:.2f}")
print("lockstep NEDC, four wheel processes: run wall time (s), median of", nl)
base = None
for c in configs:
    js = [j for i in range(1, nl + 1) if (j := load(f"{out}/lockstep-{c}-{i}/summary.json"))]
    if not js:
        print(f"  {c}: no run"); continue
    m = statistics.median(j["launcher"]["run_wall_s"] for j in js); base = base or m
    same = all(j["energy_kj"] == sim["energy_kj"] and j["tracking_sse"] == sim["tracking_sse"] for j in js)
    prot = js[0]["security"]["wheel_topic_protection"]
    print(f"  {c:8s} {m:7.2f} s  {1e6 * m / js[0]['steps']:6.1f} us/step  x{m / base:.3f}  wheel topics {prot}; "
          f"equal to ev4wd-sim: {same}")
print("real time, NEDC at 1 kHz: loop latency of the worst wheel (us) and deadline misses")
for c in configs:
    j = load(f"{out}/realtime-{c}/summary.json")
    if not j:
        print(f"  {c}: no run"); continue
    r = j["realtime"]; w = r["worst_wheel_latency_us"]
    print(f"  {c:8s} p50 {w['p50']:6.1f}  p99 {w['p99']:7.1f}  max {w['max']:8.1f}  misses {r['deadline_misses']} "
          f"({100 * r['deadline_miss_rate']:.3f} %)")
PY
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$report"
