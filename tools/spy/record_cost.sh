#!/usr/bin/env bash
# What recording costs and what it makes (docs/recording.md, "Measured"): PAIRS pairs of the same real-time run
# (the first DURATION s of the NEDC, static-qp), one without and one with
# `ev4wd-spy record` of every topic (started 2 s before the run, SIGINT after it); prints per pair the deadline
# misses of both runs (summary.json realtime.deadline_misses), the recorder's CPU time over the recording (utime +
# stime from /proc, read just before SIGINT) as a share of one core over the recording's wall time, the file size
# and its size per minute of the run (steps at 1 kHz), the wall time of `ev4wd-spy info` on it (median of 5) and
# the messages it holds.
#   tools/spy/record_cost.sh [PAIRS] [DURATION_S] [DOMAIN]   (defaults: 1 pair, 60 s, domain 178; tools/dev build)
#   RECORD_PREFIX="nice -n 19" tools/spy/record_cost.sh 2     (the recorder started through a command, e.g. nice)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${EV4WD_BUILD_DIR:-$here/build}
pairs=${1:-1}
duration=${2:-60}
domain=${3:-178}
out=$(mktemp -d "${TMPDIR:-/tmp}/ev4wd-record-cost.XXXXXX")
run() {  # $1: output folder
  EV4WD_BUILD_DIR="$build" "$here/deploy/ev4wd-up" --mode realtime --scenario nedc \
    --strategy static-qp --duration "$duration" --domain "$domain" --no-trace --out "$1" >"$1.log" 2>&1
  # A run that failed (see its log) is shown as "failed" and the pair goes on.
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["realtime"]["deadline_misses"], s["steps"])' \
    "$1/summary.json" 2>/dev/null || echo "failed 0"
}
cpu_s() {  # $1: PID; utime + stime in seconds
  awk -v hz="$(getconf CLK_TCK)" '{ sub(/^.*\) /, ""); print ($12 + $13) / hz }' "/proc/$1/stat"
}
echo "pair misses_without misses_with steps recorder_cpu_s recording_s cpu_share_of_one_core file_bytes bytes_per_run_minute info_ms_median messages"
for p in $(seq 1 "$pairs"); do
  read -r m0 _ < <(run "$out/without-$p")
  # shellcheck disable=SC2086
  ${RECORD_PREFIX:-} "$build/bin/ev4wd-spy" record --domain "$domain" --out "$out/run-$p.mcap" \
    --dds-config "$here/deploy/cyclonedds/single-host.xml" 2>"$out/record-$p.log" &
  rec=$!
  t0=$(date +%s.%N)
  sleep 2
  read -r m1 steps < <(run "$out/with-$p")
  c=$(cpu_s "$rec")
  t1=$(date +%s.%N)
  kill -INT "$rec"
  wait "$rec"
  size=$(stat -c %s "$out/run-$p.mcap")
  times=()
  for _ in 1 2 3 4 5; do
    s=$(date +%s%N)
    "$build/bin/ev4wd-spy" info "$out/run-$p.mcap" >/dev/null
    times+=($(( ($(date +%s%N) - s) / 1000000 )))
  done
  median=$(printf '%s\n' "${times[@]}" | sort -n | sed -n 3p)
  messages=$("$build/bin/ev4wd-spy" info --json "$out/run-$p.mcap" | python3 -c 'import json,sys; print(json.load(sys.stdin)["messages"])')
  python3 -c 'import sys; c,t0,t1,size,k=map(float,sys.argv[1:6]); d=t1-t0; per=int(size*60/(k/1000)) if k else "-"; print(f"{c:.2f} {d:.1f} {100*c/d:.2f}% {int(size)} {per}")' \
    "$c" "$t0" "$t1" "$size" "$steps" | { read -r cs d share sz per; echo "$p $m0 $m1 $steps $cs $d $share $sz $per $median $messages"; }
done
echo "(runs in $out)"
