#!/usr/bin/env python3
"""Summarises bench/dds/wakeup_study.sh results: per configuration the median over repetitions of each
statistic, the DDS floor from ddsperf, and the ratio of each configuration to that floor (same hop count)."""
import re
import statistics
import sys
from collections import defaultdict

runs = defaultdict(list)
ddsperf = defaultdict(list)
walls = {}
for line in open(sys.argv[1]):
    if line.startswith("RESULT"):
        kv = dict(re.findall(r"(\w+)=(\S+)", line))
        runs[kv["label"]].append(kv)
    elif line.startswith("DDSPERF"):
        label = re.search(r"label=(\S+)", line).group(1)
        m = re.search(r" 50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us", line)
        if m:
            ddsperf[label].append(tuple(float(x) for x in m.groups()))
    elif line.startswith("WALL"):
        kv = dict(re.findall(r"(\w+)=(\S+)", line))
        walls[kv["label"]] = float(kv["seconds"])

floor = {}
print("## DDS floor: ddsperf ping/pong, one-way latency (us), median over the last seconds of every repetition\n")
print("| trigger | median | p90 | p99 |")
print("|---|---|---|---|")
for label, vals in sorted(ddsperf.items()):
    med = [statistics.median(v[i] for v in vals) for i in range(3)]
    floor[label] = med[0]
    print(f"| {label} | {med[0]:.1f} | {med[1]:.1f} | {med[2]:.1f} |")

print("\n## Lockstep chains: round trip per step (us), median over repetitions\n")
print("| configuration | processes | hops | median | p90 | p99 | p99.9 | mean | per hop (median) "
      "| ratio to ddsperf floor (hops x one-way) | 195k steps would take (s, from mean) | reps |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
f = floor.get("listener")
for label, rs in runs.items():
    def med(key):
        return statistics.median(float(r[key]) for r in rs)
    hops = int(rs[0]["hops"])
    ratio = f"{med('median_us') / (hops * f):.1f}x" if f else "-"
    print(f"| {label} | {rs[0]['processes']} | {hops} | {med('median_us'):.1f} | {med('p90_us'):.1f} "
          f"| {med('p99_us'):.1f} | {med('p999_us'):.1f} | {med('mean_us'):.1f} | {med('per_hop_median_us'):.1f} "
          f"| {ratio} | {med('wall_per_step_us') * 195000 / 1e6:.1f} | {len(rs)} |")
if walls:
    print("\n## Full-length lockstep runs (wall clock of the whole run incl. start-up and 2000 warm-up steps)\n")
    print("| run | wall (s) |")
    print("|---|---|")
    for label, s in walls.items():
        print(f"| {label} | {s:.1f} |")
