#!/usr/bin/env bash
# Benchmarks of the distributed system (not ctest), udp against shm (Cyclone DDS over iceoryx), side by side in one
# run: per transport, the DDS floor (ddsperf ping/pong at 1 kHz: a sleeping process woken once per period, as in
# our loop), lockstep NEDC (195,000 steps) with four wheel processes and with hosted wheels, and RT_S seconds of
# NEDC in real time at 1 kHz (loop latency p50/p99/p99.9/max, deadline misses), for both deployments.
#   bench/services/run_bench.sh [BUILD_DIR] [OUT_DIR]
#   STRATEGY (default even), RT_S (default 20; the issue's bar is 60), FLOOR_S (default 10), TRANSPORTS ("udp shm"),
#   LS_S (lockstep seconds of NEDC, default 0: all 195 s),
#   PARTS (default "floor lockstep realtime"; "budget" adds the loop budget: BUDGET_S seconds (default RT_S) of
#   NEDC in real time, 8 processes, once per variant of BUDGET_VARIANTS, interleaved, BUDGET_REPS times (default
#   1): per hop p50 / p99 / max from summary.json realtime.loop_budget, beside the same run's floor),
#   BUDGET_VARIANTS (";"-separated NAME=ev4wd-up options; default: Cyclone's threads left SCHED_OTHER; only recv
#   and dq.user raised (what Cyclone's XML can name); only recvUC and dq.user; all at the services' priority (the
#   default); that with the allocator woken by the tick's WheelStates),
#   UPDATE_DOC=1 writes the tables into docs/services.md (between the bench:services markers; the loop budget
#   between the bench:loop-budget markers).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$build/bench-services}
strategy=${STRATEGY:-even}
rt_s=${RT_S:-20}
floor_s=${FLOOR_S:-10}
ls_s=${LS_S:-0}  # lockstep duration, s (0: the whole NEDC)
transports=${TRANSPORTS:-udp shm}
parts=${PARTS:-floor lockstep realtime}
budget_s=${BUDGET_S:-$rt_s}
budget_reps=${BUDGET_REPS:-1}
budget_variants=${BUDGET_VARIANTS:-"dds-threads-other=--dds-rt-priority 0;recv+dq.user=--dds-rt-threads recv,dq.user;recvUC+dq.user=--dds-rt-threads recvUC,dq.user;dds-threads-fifo=;dds-threads-fifo+wake-on-states=--allocator-wake states"}
has() { case " $parts " in *" $1 "*) return 0;; esac; return 1; }
mkdir -p "$out"
export EV4WD_BUILD_DIR=$build
report=$out/report.txt
results=$out/results.jsonl
: > "$report"
: > "$results"
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "date $(date -u +%FT%TZ), $(nproc) CPUs, cyclonedds $(dpkg-query -W -f='${Version}' cyclonedds-tools 2>/dev/null)," \
  "iceoryx $(dpkg-query -W -f='${Version}' iceoryx 2>/dev/null), strategy $strategy, real time ${rt_s} s," \
  "load before: $(load)" | tee -a "$report"

holder=""
cleanup() {
  if [ -n "$holder" ]; then kill "$holder" 2>/dev/null || true; wait "$holder" 2>/dev/null || true; fi
}
trap cleanup EXIT

# The reference: ev4wd-sim on the NEDC (every lockstep run is compared with it).
has lockstep && "$build/bin/ev4wd-sim" --scenario nedc --strategy "$strategy" --duration "$ls_s" --no-trace --out "$out/sim-nedc" \
  > "$out/sim-nedc.log" 2>&1

for tr in $transports; do
  base="file://$here/deploy/cyclonedds/single-host.xml"
  uri=$base
  if [ "$tr" = shm ]; then
    # One RouDi for the whole transport block (ddsperf and every run use it; the launcher finds it).
    "$build/bin/ev4wd-launch" --hold-roudi > "$out/roudi-holder.log" 2>&1 &
    holder=$!
    for _ in $(seq 100); do grep -q "holding until" "$out/roudi-holder.log" && break; sleep 0.1; done
    grep -h "hold-roudi" "$out/roudi-holder.log" | head -1 | tee -a "$report"
    uri="$base,<SharedMemory><Enable>true</Enable><LogLevel>warn</LogLevel></SharedMemory>"
  fi

  # 1. DDS floor, same transport: ddsperf ping/pong, 4-byte samples (-T OU), 1000 Hz, private domain. -L lets
  #    endpoints in the same process match (without it ddsperf's ping/pong readers ignore local writers, which
  #    Cyclone 0.10 never carries over shared memory), -k 1 makes the pong reader KEEP_LAST (shm-eligible); the
  #    ping process then also answers its own pings, and only the other process's pongs are counted.
  dom=$((200 + ($$ + ${#tr}) % 30))
  if has floor; then
  la=$(load)
  CYCLONEDDS_URI=$uri ddsperf -L -k 1 -T OU -D $((floor_s + 3)) -i $dom pong > "$out/ddsperf-pong-$tr.txt" 2>&1 &
  pong=$!
  sleep 1
  CYCLONEDDS_URI=$uri ddsperf -L -k 1 -T OU -D "$floor_s" -i $dom ping 1000Hz > "$out/ddsperf-ping-$tr.txt" 2>&1 || true
  kill $pong 2>/dev/null || true
  wait $pong 2>/dev/null || true
  python3 - "$out/ddsperf-ping-$tr.txt" "$pong" "$tr" "$la" "$(load)" <<'PY' | tee -a "$report" >> "$results"
import json, re, statistics, sys
path, pong, tr, la, lb = sys.argv[1:6]
rx = re.compile(r"\s(\S+):(\d+) size \d+ mean ([\d.]+)us min ([\d.]+)us 50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max ([\d.]+)us cnt (\d+)")
w = [m for m in map(rx.search, open(path)) if m and m.group(2) == pong]
if not w:
    print(json.dumps({"kind": "floor", "transport": tr, "error": "no ddsperf windows for pid " + pong}))
    sys.exit(0)
med = lambda i: statistics.median(float(m.group(i)) for m in w)
print(json.dumps({"kind": "floor", "transport": tr, "windows": len(w), "one_way_p50_us": med(5), "one_way_p99_us": med(7),
                  "one_way_max_us": max(float(m.group(8)) for m in w), "pings": sum(int(m.group(9)) for m in w),
                  "load_before": la, "load_after": lb}))
PY
  fi

  # 2. Lockstep NEDC, both deployments, compared with ev4wd-sim.
  for dep in processes hosted; do
    has lockstep || continue
    extra=()
    [ "$dep" = hosted ] && extra=(--hosted-wheels)
    la=$(load)
    "$here/deploy/ev4wd-up" --mode lockstep --scenario nedc --duration "$ls_s" --strategy "$strategy" --no-trace --transport "$tr" \
      --out "$out/lockstep-$tr-$dep" "${extra[@]}" > "$out/lockstep-$tr-$dep.log" 2>&1 || echo "FAILED (lockstep $tr $dep)" | tee -a "$report"
    python3 - "$out/sim-nedc/summary.json" "$out/lockstep-$tr-$dep/summary.json" "$tr" "$dep" "$la" "$(load)" <<'PY' | tee -a "$report" >> "$results"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
same = all(a[k] == b[k] for k in ("energy_kj", "steps")) and a["tracking_sse"] == b["tracking_sse"]
print(json.dumps({"kind": "lockstep", "transport": sys.argv[3], "used": b.get("transport", {}).get("used"),
                  "deployment": sys.argv[4], "steps": b["steps"], "run_wall_s": b["launcher"]["run_wall_s"],
                  "us_per_step": 1e6 * b["launcher"]["run_wall_s"] / b["steps"], "equal_to_sim": same,
                  "record_complete": b["recorder"]["complete"], "sim_wall_s": a["wall_s"],
                  "load_before": sys.argv[5], "load_after": sys.argv[6]}))
PY
  done

  # 3. Real time, rt_s seconds of NEDC at 1 kHz, both deployments.
  for dep in processes hosted; do
    has realtime || continue
    extra=()
    [ "$dep" = hosted ] && extra=(--hosted-wheels)
    la=$(load)
    "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --duration "$rt_s" --strategy "$strategy" --no-trace \
      --rt-priority 50 --transport "$tr" --out "$out/realtime-$tr-$dep" "${extra[@]}" > "$out/realtime-$tr-$dep.log" 2>&1 ||
      echo "FAILED (realtime $tr $dep)" | tee -a "$report"
    python3 - "$out/realtime-$tr-$dep/summary.json" "$tr" "$dep" "$la" "$(load)" <<'PY' | tee -a "$report" >> "$results"
import json, sys
s = json.load(open(sys.argv[1])); j = s["realtime"]
w = j["worst_wheel_latency_us"]
wheels = j["wheels"].values()
print(json.dumps({"kind": "realtime", "transport": sys.argv[2], "used": s.get("transport", {}).get("used"),
                  "deployment": sys.argv[3], "p50_us": w["p50"], "p99_us": w["p99"],
                  "p999_us": max(v["latency_us"]["p999"] for v in wheels), "max_us": w["max"],
                  "misses": j["deadline_misses"], "wheel_steps": sum(v["steps"] for v in wheels),
                  "miss_rate": j["deadline_miss_rate"], "load_before": sys.argv[4], "load_after": sys.argv[5]}))
PY
    grep -h "SCHED_FIFO" "$out/realtime-$tr-$dep/logs/"*.log | head -1 | tee -a "$report" || true
  done

  # 4. The loop budget: 8 processes, SCHED_FIFO 50, each variant in turn (interleaved repetitions).
  if has budget; then
    for rep in $(seq "$budget_reps"); do
      IFS=';' read -ra variants <<< "$budget_variants"
      for v in "${variants[@]}"; do
        name=${v%%=*}
        read -ra vopts <<< "${v#*=}"
        dir=$out/budget-$tr-$name-$rep
        la=$(load)
        "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --duration "$budget_s" --strategy "$strategy" --no-trace \
          --rt-priority 50 --transport "$tr" --out "$dir" "${vopts[@]}" > "$dir.log" 2>&1 ||
          echo "FAILED (budget $tr $name)" | tee -a "$report"
        python3 - "$dir/summary.json" "$tr" "$name" "$rep" "${v#*=}" "$la" "$(load)" <<'PY' | tee -a "$report" >> "$results"
import json, sys
s = json.load(open(sys.argv[1])); j = s["realtime"]; b = j["loop_budget"]
hops = {n: {k: b["hops"][n][k] for k in ("n", "p50", "p99", "max")} for n in b["order"]}
hops["allocator_wait"] = {k: b["allocator_wait"][k] for k in ("n", "p50", "p99", "max")}
res = j["resources"].values()
print(json.dumps({"kind": "budget", "transport": sys.argv[2], "used": s.get("transport", {}).get("used"),
                  "variant": sys.argv[3], "rep": int(sys.argv[4]), "options": sys.argv[5], "hops": hops,
                  "loop_p50_us": j["worst_wheel_latency_us"]["p50"], "loop_p99_us": j["worst_wheel_latency_us"]["p99"],
                  "misses": j["deadline_misses"], "miss_rate": j["deadline_miss_rate"],
                  "incomplete_ticks": b["counts"].get("allocator_incomplete_ticks"),
                  "loop_thread_minor_faults_max": max(r["loop_thread"]["minor_faults"] for r in res if r["loop_thread"]),
                  "major_faults": sum(r["loop"]["major_faults"] for r in res if r["loop"]),
                  "involuntary_switches": sum(r["loop"]["involuntary_context_switches"] for r in res if r["loop"]),
                  "load_before": sys.argv[6], "load_after": sys.argv[7]}))
PY
      done
    done
  fi
  cleanup
  holder=""
done
echo "load after: $(load)" | tee -a "$report"

# The tables (docs/services.md, "Measured: udp and shm"): generated from results.jsonl.
python3 - "$results" "$out/tables.md" "$(date -u +%F)" "$(nproc)" "$rt_s" "$strategy" "$here" <<'PY'
import json, os, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
day, cpus, rt_s, strategy, root = sys.argv[3:8]
raw = os.path.relpath(os.path.dirname(os.path.abspath(sys.argv[1])), root)
floor = {r["transport"]: r for r in rows if r["kind"] == "floor" and "error" not in r}
out = []
out.append(f"Measured {day} by `bench/services/run_bench.sh` (one run, {cpus} CPUs shared with other jobs; strategy "
           f"`{strategy}`; load average = 1/5/15 min before and after each item; raw: `{raw}/report.txt`, `results.jsonl`).\n")
out.append("DDS floor (ddsperf ping/pong, 4-byte samples, 1000 Hz, median of 1 s windows; round trip = 2 x one way):\n")
out.append("| transport | one way p50 | one way p99 | max | round trip p99 | load |")
out.append("|---|---|---|---|---|---|")
for t, f in floor.items():
    out.append(f"| {t} | {f['one_way_p50_us']:.1f} us | {f['one_way_p99_us']:.1f} us | {f['one_way_max_us']:.0f} us | "
               f"{2 * f['one_way_p99_us']:.1f} us | {f['load_before']} -> {f['load_after']} |")
steps = next((r["steps"] for r in rows if r["kind"] == "lockstep"), 0)
out.append(f"\nLockstep NEDC ({steps:,} steps), equal to ev4wd-sim:\n")
out.append("| transport | deployment | wall | per step | x real time | equal to ev4wd-sim | record complete | load |")
out.append("|---|---|---|---|---|---|---|---|")
ls = {(r["transport"], r["deployment"]): r for r in rows if r["kind"] == "lockstep"}
for (t, d), r in ls.items():
    out.append(f"| {t}{'' if r['used'] == t else ' (used ' + str(r['used']) + ')'} | {d} | {r['run_wall_s']:.1f} s | "
               f"{r['us_per_step']:.0f} us | {r['steps'] / 1000.0 / r['run_wall_s']:.1f} | {r['equal_to_sim']} | {r['record_complete']} | "
               f"{r['load_before']} -> {r['load_after']} |")
for d in ("processes", "hosted"):
    if ("udp", d) in ls and ("shm", d) in ls:
        out.append(f"\nRatio shm / udp, {d}: {ls[('shm', d)]['run_wall_s'] / ls[('udp', d)]['run_wall_s']:.2f}.")
out.append(f"\nReal time, {rt_s} s of NEDC at 1 kHz, SCHED_FIFO 50, loop latency = wheel state published -> command "
           "back at that wheel (two hops: a round trip), worst wheel; p99.9 and max: the worst wheel's:\n")
out.append("| transport | deployment | p50 | p99 | p99.9 | max | deadline misses | p99 / floor round trip p99 | load |")
out.append("|---|---|---|---|---|---|---|---|---|")
for r in (r for r in rows if r["kind"] == "realtime"):
    f = floor.get(r["transport"])
    ratio = f"{r['p99_us'] / (2 * f['one_way_p99_us']):.1f}" if f else "n/a"
    out.append(f"| {r['transport']}{'' if r['used'] == r['transport'] else ' (used ' + str(r['used']) + ')'} | "
               f"{r['deployment']} | {r['p50_us']:.0f} us | {r['p99_us']:.0f} us | {r['p999_us']:.0f} us | "
               f"{r['max_us'] / 1000:.1f} ms | {r['misses']} of {r['wheel_steps']} ({100 * r['miss_rate']:.2f} %) | "
               f"{ratio} | {r['load_before']} -> {r['load_after']} |")
open(sys.argv[2], "w").write("\n".join(out) + "\n")
print("\n".join(out))

# The loop budget (docs/services.md, "Loop budget"): per transport, hops down, variants across.
budget = [r for r in rows if r["kind"] == "budget"]
if budget:
    b = [f"Measured {day} by `bench/services/run_bench.sh` with `PARTS=\"floor budget\"` ({cpus} CPUs shared with "
         f"other jobs; strategy `{strategy}`; 8 processes, SCHED_FIFO 50; raw: `{raw}/report.txt`, `results.jsonl`). "
         "Per hop p50 / p99 / max in us, from summary.json `realtime.loop_budget` (one histogram over every process "
         "that measures the hop); load average = 1 min before each run.\n"]
    for t in dict.fromkeys(r["transport"] for r in budget):
        runs = [r for r in budget if r["transport"] == t]
        cols = [f"{r['variant']} #{r['rep']}" for r in runs]
        f = floor.get(t)
        b.append(f"**{t}**" + (f" (same-run floor, ddsperf one way: p50 {f['one_way_p50_us']:.0f} us, p99 "
                                f"{f['one_way_p99_us']:.0f} us, load {f['load_before']})" if f else "") + ":\n")
        b.append("| hop | " + " | ".join(cols) + " |")
        b.append("|---|" + "---|" * len(cols))
        for h in list(runs[0]["hops"]):
            b.append(f"| {h} | " + " | ".join(
                (f"{r['hops'][h]['p50']:.0f} / {r['hops'][h]['p99']:.0f} / {r['hops'][h]['max']:.0f}" if h in r["hops"] else "-")
                for r in runs) + " |")
        b.append("| loop latency, worst wheel p50 / p99 | " + " | ".join(f"{r['loop_p50_us']:.0f} / {r['loop_p99_us']:.0f}" for r in runs) + " |")
        b.append("| deadline misses | " + " | ".join(f"{100 * r['miss_rate']:.2f} %" for r in runs) + " |")
        b.append("| allocator ticks with states incomplete | " + " | ".join(str(r["incomplete_ticks"]) for r in runs) + " |")
        b.append("| loop-thread minor faults (worst service) / major faults (all) | " + " | ".join(
            f"{r['loop_thread_minor_faults_max']} / {r['major_faults']}" for r in runs) + " |")
        b.append("| involuntary context switches (all services) | " + " | ".join(str(r["involuntary_switches"]) for r in runs) + " |")
        b.append("| load before -> after | " + " | ".join(f"{r['load_before'].split()[0]} -> {r['load_after'].split()[0]}" for r in runs) + " |")
        variants = {r["variant"]: r["options"] for r in runs}
        b.append("\nVariants (ev4wd-up options): " + "; ".join(f"`{v}`: `{o or '(none)'}`" for v, o in variants.items()) + ".\n")
    open(sys.argv[2].replace("tables.md", "budget.md"), "w").write("\n".join(b) + "\n")
    print("\n".join(b))
PY
# Replaces docs/services.md's block between <!-- bench:NAME --> and <!-- /bench:NAME --> with FILE.
update_doc_block() {
  python3 - "$here/docs/services.md" "$2" "$1" <<'PY'
import sys
doc, tables, name = sys.argv[1], open(sys.argv[2]).read(), sys.argv[3]
text = open(doc).read()
a, b = f"<!-- bench:{name} -->", f"<!-- /bench:{name} -->"
i, j = text.index(a), text.index(b)
open(doc, "w").write(text[:i + len(a)] + "\n" + tables + text[j:])
PY
}
if [ "${UPDATE_DOC:-0}" = 1 ] && { has lockstep || has realtime; }; then
  update_doc_block services "$out/tables.md"
fi
if [ "${UPDATE_DOC:-0}" = 1 ] && has budget && [ -f "$out/budget.md" ]; then
  update_doc_block loop-budget "$out/budget.md"
  echo "docs/services.md updated"
fi
