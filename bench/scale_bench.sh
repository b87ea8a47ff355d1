#!/usr/bin/env bash
# Scaling table for docs/PERFORMANCE.md (issue 6): `towerscan analyze` on synth scans of
# segment N (upper.ply) at several sizes, one process each, so that each peak RSS is that
# size's own. Prints one markdown row per stage: wall and process CPU time, the process's
# peak RSS at the stage's end (engine StageTiming), points in and out; then the whole run
# (reading included) from /usr/bin/time.
# Usage: bench/scale_bench.sh BUILD_DIR WORK_DIR [POINTS...]   (default 1M 5M 20M 50M 100M)
set -euo pipefail
build=${1:?usage: scale_bench.sh BUILD_DIR WORK_DIR [POINTS...]}
work=${2:?usage: scale_bench.sh BUILD_DIR WORK_DIR [POINTS...]}
shift 2
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1000000 5000000 20000000 50000000 100000000)
towerscan="$build/towerscan"
mkdir -p "$work"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| points | stage | in → out | wall ms | CPU ms | peak RSS MiB |"
echo "|---:|---|---|---:|---:|---:|"
for n in "${sizes[@]}"; do
  dir="$work/scale_$n"
  [ -f "$dir/upper.ply" ] || "$towerscan" synth "$dir" --points "$n" --seed 1 >/dev/null 2>&1
  /usr/bin/time -f "%e %U %S %M" -o "$dir/time.txt" \
    "$towerscan" analyze "$dir/upper.ply" --json --threads 2 >"$dir/analysis.json" 2>/dev/null
  python3 - "$n" "$dir/analysis.json" "$dir/time.txt" <<'PY'
import json, sys
n, analysis, timing = sys.argv[1], json.load(open(sys.argv[2])), open(sys.argv[3]).read().split()
for s in analysis["stages"]:
    print(f"| {int(n):,} | {s['stage']} | {s['points_in']:,} → {s['points_out']:,} | "
          f"{s['elapsed_ms']:.0f} | {s['cpu_ms']:.0f} | {s['peak_rss_mib']:.0f} |")
wall, user, sys_s, rss_kb = float(timing[0]), float(timing[1]), float(timing[2]), int(timing[3])
print(f"| {int(n):,} | whole run (read included, leaf {analysis['denoise_leaf_mm']:.0f} mm) | | "
      f"{wall * 1000:.0f} | {(user + sys_s) * 1000:.0f} | {rss_kb / 1024:.0f} |")
PY
done
