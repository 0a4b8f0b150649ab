#!/usr/bin/env bash
# Benchmarks of the distributed system (not ctest): lockstep NEDC (195,000 steps) with four wheel processes and
# with hosted wheels, 60 s real time at 1 kHz (loop latency, deadline misses), and the DDS floor (ddsperf ping /
# pong) in the same run.
#   bench/services/run_bench.sh [BUILD_DIR] [OUT_DIR]      STRATEGY (default even), RT_S (default 60) override
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$build/bench-services}
strategy=${STRATEGY:-even}
rt_s=${RT_S:-60}
mkdir -p "$out"
export EV4WD_BUILD_DIR=$build
report=$out/report.txt
: > "$report"
echo "date $(date -u +%FT%TZ), $(nproc) CPUs, load before: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$report"

# 1. DDS floor: ddsperf ping/pong, listener triggering, private domain.
uri="file://$here/deploy/cyclonedds/single-host.xml"
dom=$((200 + $$ % 30))
CYCLONEDDS_URI=$uri ddsperf -D 12 -i $dom pong > "$out/ddsperf-pong.txt" 2>&1 &
pong=$!
sleep 0.5
CYCLONEDDS_URI=$uri ddsperf -D 10 -i $dom ping > "$out/ddsperf-ping.txt" 2>&1 || true
kill $pong 2>/dev/null || true
wait $pong 2>/dev/null || true
echo "ddsperf ping (one-way latency, last lines):" | tee -a "$report"
grep -E "size [0-9]+ mean" "$out/ddsperf-ping.txt" | tail -3 | tee -a "$report" || tail -5 "$out/ddsperf-ping.txt" | tee -a "$report"

# 2. ev4wd-sim reference and lockstep NEDC, both deployments.
/usr/bin/time -f "%e s wall" "$build/bin/ev4wd-sim" --scenario nedc --strategy "$strategy" --no-trace \
  --out "$out/sim-nedc" 2>&1 | tail -2 | tee -a "$report"
for dep in processes hosted hosted-one-writer; do
  extra=()
  [ "$dep" = hosted ] && extra=(--hosted-wheels)
  [ "$dep" = hosted-one-writer ] && extra=(--hosted-wheels --one-writer)
  start=$(date +%s.%N)
  "$here/deploy/ev4wd-up" --mode lockstep --scenario nedc --strategy "$strategy" --no-trace \
    --out "$out/lockstep-nedc-$dep" "${extra[@]}" > "$out/lockstep-nedc-$dep.log" 2>&1 || echo "FAILED ($dep)" | tee -a "$report"
  end=$(date +%s.%N)
  python3 - "$out/sim-nedc/summary.json" "$out/lockstep-nedc-$dep/summary.json" "$dep" "$start" "$end" <<'PY' | tee -a "$report"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
same = all(a[k] == b[k] for k in ("energy_kj", "steps")) and a["tracking_sse"] == b["tracking_sse"]
print(f"lockstep nedc {sys.argv[3]}: {b['steps']} steps, run {b['launcher']['run_wall_s']:.2f} s, whole launch "
      f"{float(sys.argv[5]) - float(sys.argv[4]):.2f} s, {1e6 * b['launcher']['run_wall_s'] / b['steps']:.1f} us/step; "
      f"equal to ev4wd-sim: {same}; record complete: {b['recorder']['complete']}")
PY
done

# Transport reference in the same conditions: the wake-up study's ring (bench/dds), wheels in one process.
CYCLONEDDS_URI="file://$here/deploy/cyclonedds/single-host-batch.xml" "$build/bin/ev4wd_dds_ring" --topology vehicle \
  --shared-wheels --no-observer --mode listener --steps 20000 2>&1 | grep RESULT | sed 's/^/ring reference: /' | tee -a "$report"

# 3. Real time, rt_s seconds of NEDC at 1 kHz, both deployments.
for dep in processes hosted; do
  extra=()
  [ "$dep" = hosted ] && extra=(--hosted-wheels)
  "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --duration "$rt_s" --strategy "$strategy" --no-trace \
    --rt-priority 50 --out "$out/realtime-$dep" "${extra[@]}" > "$out/realtime-$dep.log" 2>&1 || echo "FAILED ($dep)" | tee -a "$report"
  python3 - "$out/realtime-$dep/summary.json" "$dep" <<'PY' | tee -a "$report"
import json, sys
j = json.load(open(sys.argv[1]))["realtime"]
w = j["worst_wheel_latency_us"]
print(f"realtime {sys.argv[2]}: loop latency (worst wheel) p50 {w['p50']:.1f} us, p99 {w['p99']:.1f} us, max "
      f"{w['max']:.1f} us; deadline misses {j['deadline_misses']} ({100 * j['deadline_miss_rate']:.3f} %)")
for n, v in sorted(j["wheels"].items()):
    l = v["latency_us"]
    print(f"  {n}: p50 {l['p50']:.1f} p99 {l['p99']:.1f} p99.9 {l['p999']:.1f} max {l['max']:.1f} us, "
          f"misses {v['deadline_misses']} of {v['steps']}, stale {v['stale_steps']}")
PY
  grep -h "SCHED_FIFO" "$out/realtime-$dep/logs/"*.log | head -1 | tee -a "$report" || true
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$report"
