#!/usr/bin/env bash
# The spy's cost on a lockstep run (docs/spy.md, "Cost to the run"): PAIRS pairs of the same NEDC lockstep run,
# one without and one with `ev4wd-spy top` (default topics and --subscribe always, --json --interval 1, started
# 2 s before the run), back to back; prints per run run_wall_s (summary.json's launcher block) and energy_kj.
#   tools/spy/cost.sh [PAIRS] [DOMAIN]      (defaults: 2 pairs, domain 177; build first: tools/dev build)
#   SPY_ARGS="--subscribe run" tools/spy/cost.sh 1     (other spy options, e.g. --topics status,run,allocator)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${EV4WD_BUILD_DIR:-$here/build}
pairs=${1:-2}
domain=${2:-177}
out=$(mktemp -d "${TMPDIR:-/tmp}/ev4wd-spy-cost.XXXXXX")
run() {  # $1: output folder
  EV4WD_BUILD_DIR="$build" "$here/deploy/ev4wd-up" --mode lockstep --scenario nedc --strategy mpc-motor \
    --domain "$domain" --no-trace --out "$1" >"$1.log" 2>&1
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["launcher"]["run_wall_s"], s["energy_kj"], s["steps"])' \
    "$1/summary.json"
}
echo "pair without_spy_wall_s with_spy_wall_s energy_without_kj energy_with_kj spy_vehicle_samples spy_first_step"
for p in $(seq 1 "$pairs"); do
  read -r w0 e0 _ < <(run "$out/without-$p")
  # shellcheck disable=SC2086
  "$build/bin/ev4wd-spy" top --domain "$domain" --json --interval 1 --output "$out/spy-$p.jsonl" ${SPY_ARGS:-} \
    --dds-config "$here/deploy/cyclonedds/single-host.xml" 2>"$out/spy-$p.log" &
  spy=$!
  sleep 2
  read -r w1 e1 _ < <(run "$out/with-$p")
  kill -TERM "$spy"
  wait "$spy" || true
  read -r n first < <(python3 -c 'import json,sys; t=[json.loads(x) for x in open(sys.argv[1]) if x.strip()][-1]["topics"]; l=t.get("VehicleState", {}); print(l.get("total_samples", "-"), l.get("first_step", "-"))' "$out/spy-$p.jsonl")
  echo "$p $w0 $w1 $e0 $e1 $n $first"
done
echo "(runs in $out)"
