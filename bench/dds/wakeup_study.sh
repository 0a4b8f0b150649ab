#!/usr/bin/env bash
# The wake-up study (docs/dds.md): every wake-up scheme, history depth and topology of ev4wd_dds_ring, repeated
# and interleaved (the machine is shared: interleaving spreads background load over all configurations), plus
# the DDS floor from ddsperf ping/pong, plus full-length 195,000-step lockstep runs.
#
# Usage: bench/dds/wakeup_study.sh [BUILD_DIR] [OUT_DIR]     (defaults: build, build/wakeup-study)
# Env:   REPS (3), STEPS (20000), FULL_STEPS (195000; 0 skips the full runs), DOMAIN_BASE (private, from PID)
# Every process is started here or by ev4wd_dds_ring and reaped by PID; nothing is killed by name.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${1:-$root/build}"
out="${2:-$build/wakeup-study}"
reps="${REPS:-3}"
steps="${STEPS:-20000}"
full_steps="${FULL_STEPS:-195000}"
domain="${DOMAIN_BASE:-$((200 + $$ % 25))}"
ring="$build/bin/ev4wd_dds_ring"
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds/single-host.xml"
mkdir -p "$out"
results="$out/results.txt"
: > "$results"
{ echo "# $(date -u +%FT%TZ) host=$(hostname) cpus=$(nproc) cyclonedds=$(dpkg-query -W -f='${Version}' cyclonedds-dev 2>/dev/null || echo ?)";
  echo "# load before: $(cut -d' ' -f1-3 /proc/loadavg)"; } >> "$results"

configs=(
  "ring4-waitset-kl1|--topology ring --nodes 4 --mode waitset --depth 1"
  "ring4-waitset-kl8|--topology ring --nodes 4 --mode waitset --depth 8"
  "ring4-listener-kl1|--topology ring --nodes 4 --mode listener --depth 1"
  "ring4-listener-kl8|--topology ring --nodes 4 --mode listener --depth 8"
  "ring4-poll-kl1|--topology ring --nodes 4 --mode poll --depth 1"
  "ring4-poll-kl8|--topology ring --nodes 4 --mode poll --depth 8"
  "ring2-listener-kl1|--topology ring --nodes 2 --mode listener --depth 1"
  "vehicle8-waitset-kl1|--topology vehicle --mode waitset --depth 1"
  "vehicle8-listener-kl1|--topology vehicle --mode listener --depth 1"
  "vehicle8-listener-kl8|--topology vehicle --mode listener --depth 8"
  "vehicle8-poll-kl1|--topology vehicle --mode poll --depth 1"
  "vehicle8-listener-besteffort|--topology vehicle --mode listener --depth 1 --best-effort"
  "vehicle8-listener-keyedcmd|--topology vehicle --mode listener --depth 1 --keyed-commands"
  "vehicle7-listener-kl1|--topology vehicle --mode listener --depth 1 --no-observer"
  "vehicle7-waitset-kl1|--topology vehicle --mode waitset --depth 1 --no-observer"
  "vehicle4sw-listener-kl1|--topology vehicle --mode listener --depth 1 --shared-wheels --no-observer"
  "vehicle4sw-waitset-kl1|--topology vehicle --mode waitset --depth 1 --shared-wheels --no-observer"
  "vehicle4sw-poll-kl1|--topology vehicle --mode poll --depth 1 --shared-wheels --no-observer"
  "vehicle5sw-listener-kl1|--topology vehicle --mode listener --depth 1 --shared-wheels"
  "vehicle4sw-listener-batch|--topology vehicle --mode listener --depth 1 --shared-wheels --no-observer|single-host-batch"
  "vehicle4sw-waitset-batch|--topology vehicle --mode waitset --depth 1 --shared-wheels --no-observer|single-host-batch"
  "vehicle8-listener-batch|--topology vehicle --mode listener --depth 1|single-host-batch"
)

# "label|args[|config]": config is a file in deploy/cyclonedds/ (default single-host).
run_ring() {  # $1 config line, $2 steps, $3 timeout
  local label="${1%%|*}" rest="${1#*|}" args xml
  args="${rest%%|*}"
  xml="single-host"
  [ "$rest" != "$args" ] && xml="${rest#*|}"
  # shellcheck disable=SC2086
  CYCLONEDDS_URI="file://$root/deploy/cyclonedds/$xml.xml" \
    "$ring" $args --steps "$2" --warmup 2000 --domain "$domain" --timeout "$3" --label "$label" \
    | grep '^RESULT' >> "$results" || echo "# $label failed" >> "$results"
}

run_ddsperf() {  # $1 label, $2 trigger mode (listener|waitset)
  local d=$((domain + 1)) pong_pid
  ddsperf -D 7 -i "$d" pong "$2" > "$out/ddsperf-pong-$1.txt" 2>&1 &
  pong_pid=$!
  ddsperf -D 5 -i "$d" ping "$2" > "$out/ddsperf-ping-$1.txt" 2>&1 || true
  kill -TERM "$pong_pid" 2>/dev/null || true
  wait "$pong_pid" 2>/dev/null || true
  # ddsperf prints per second: "... size 12 mean Xus min Xus 50% Xus 90% Xus 99% Xus max Xus cnt N" (one way).
  grep -E " 50% " "$out/ddsperf-ping-$1.txt" | tail -n 4 | sed "s/^/DDSPERF label=$1 /" >> "$results"
}

for rep in $(seq 1 "$reps"); do
  run_ddsperf "listener" listener
  run_ddsperf "waitset" waitset
  for c in "${configs[@]}"; do
    run_ring "$c" "$steps" 120
  done
done

if [ "$full_steps" -gt 0 ]; then
  for c in "full-vehicle8-listener|--topology vehicle --mode listener --depth 1" \
           "full-vehicle7-listener|--topology vehicle --mode listener --depth 1 --no-observer" \
           "full-vehicle4sw-listener|--topology vehicle --mode listener --depth 1 --shared-wheels --no-observer" \
           "full-vehicle4sw-waitset|--topology vehicle --mode waitset --depth 1 --shared-wheels --no-observer" \
           "full-vehicle4sw-listener-batch|--topology vehicle --mode listener --depth 1 --shared-wheels --no-observer|single-host-batch"; do
    label="${c%%|*}"
    start=$(date +%s.%N)
    run_ring "$c" "$full_steps" 300
    echo "WALL label=$label seconds=$(echo "$(date +%s.%N) - $start" | bc)" >> "$results"
  done
fi
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$results"
python3 "$here/summarize.py" "$results" | tee "$out/summary.md"
