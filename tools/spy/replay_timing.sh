#!/usr/bin/env bash
# How faithfully `ev4wd-spy replay --rate 1` reproduces a recording's timing (docs/recording.md, "Measured"): a
# real-time run (the first DURATION_S s of the NEDC, static-qp) is recorded on one domain, the recording is
# replayed onto a second domain where a second recorder records it, and for every channel whose message count is
# the same in both files the inter-message intervals are compared message by message: the replay's writes (the
# replayed samples' source timestamps against the recorded log times it reproduces) and end to end (the second
# recording's log times against the first's). Prints the number of intervals compared and the 50th / 99th
# percentile and the largest |interval error| in ms.
# Foxglove's reader reads both files: install it first (ctest -R SpyMcap.ReaderInstalled).
#   tools/spy/replay_timing.sh [DURATION_S] [DOMAIN]   (defaults: 10 s, domain 179 and the next one; tools/dev build)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${EV4WD_BUILD_DIR:-$here/build}
duration=${1:-10}
domain=${2:-179}
reader="$build/tests/tools/mcap-reader/read.js"
cfg="$here/deploy/cyclonedds/single-host.xml"
out=$(mktemp -d "${TMPDIR:-/tmp}/ev4wd-replay-timing.XXXXXX")
"$build/bin/ev4wd-spy" record --domain "$domain" --out "$out/src.mcap" --dds-config "$cfg" 2>"$out/src.log" &
rec=$!
sleep 2
EV4WD_BUILD_DIR="$build" "$here/deploy/ev4wd-up" --mode realtime --scenario nedc --strategy static-qp \
  --duration "$duration" --domain "$domain" --no-trace --out "$out/run" >"$out/run.log" 2>&1
kill -INT "$rec"
wait "$rec"
"$build/bin/ev4wd-spy" record --domain $((domain + 1)) --out "$out/dst.mcap" --dds-config "$cfg" 2>"$out/dst.log" &
rec=$!
sleep 1
"$build/bin/ev4wd-spy" replay "$out/src.mcap" --domain $((domain + 1)) --dds-config "$cfg" --rate 1 2>"$out/replay.log"
sleep 1
kill -INT "$rec"
wait "$rec"
node "$reader" "$out/src.mcap" >"$out/src.jsonl"
node "$reader" "$out/dst.mcap" >"$out/dst.jsonl"
python3 - "$out/src.jsonl" "$out/dst.jsonl" <<'PY'
import json, sys
def times(path, key):
    t = {}
    for line in open(path):
        m = json.loads(line)
        if m["kind"] == "message":
            t.setdefault(m["topic"], []).append(int(m[key]))
    return t
def compare(name, src, dst):
    errors, skipped = [], []
    for topic, a in src.items():
        b = dst.get(topic, [])
        if len(a) != len(b):
            skipped.append(f"{topic} ({len(a)} recorded, {len(b)} replayed)")
            continue
        errors += [abs((b[i] - b[i - 1]) - (a[i] - a[i - 1])) / 1e6 for i in range(1, len(a))]
    errors.sort()
    q = lambda p: errors[min(len(errors) - 1, int(p * len(errors)))]
    print(f"{name}: intervals {len(errors)} p50_ms {q(0.5):.3f} p99_ms {q(0.99):.3f} max_ms {errors[-1]:.3f}")
    for s in skipped:
        print("  not compared:", s)
src_log = times(sys.argv[1], "log_time")
# The replay's writes against its schedule: the replayed samples' source timestamps (when replay wrote them)
# against the recording's log times (what it was asked to reproduce).
compare("replay writes (replayed publish time vs recorded log time)", src_log, times(sys.argv[2], "publish_time"))
# End to end: also the second recorder's own take timing.
compare("end to end (second recording's log time vs first's)", src_log, times(sys.argv[2], "log_time"))
PY
echo "(files in $out)"
