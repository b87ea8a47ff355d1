#!/usr/bin/env bash
# Jobs per minute of worker nodes (issue 17, docs/SCALING.md): one API node
# (`serve --workers 0`) and 1, then 2 `towerscan worker` processes (one job at a time each)
# on a fresh database of a throwaway PostgreSQL 15 (tests/support/postgres.sh), JOBS uploads
# of a synthetic scan each. Prints one markdown row per worker count: wall time, jobs per
# minute, the workers' CPU time (user+sys, their analysis processes included: /usr/bin/time)
# per job, and PostgreSQL's transactions per job (pg_stat_database; this script's status poll,
# once a second, included).
# Usage: bench/worker_bench.sh BUILD_DIR WORK_DIR [JOBS] [POINTS]   (default 12 jobs, 200000)
set -euo pipefail
build=${1:?usage: worker_bench.sh BUILD_DIR WORK_DIR [JOBS] [POINTS]}
work=${2:?usage: worker_bench.sh BUILD_DIR WORK_DIR [JOBS] [POINTS]}
jobs=${3:-12}
points=${4:-200000}
towerscan=$(realpath "$build/towerscan")
root=$(cd "$(dirname "$0")/.." && pwd)
psql=${TOWERSCAN_PG_BIN:-/usr/lib/postgresql/15/bin}/psql
mkdir -p "$work"
work=$(realpath "$work")
url_file="$work/postgres.url"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
  bash "$root/tests/support/postgres.sh" stop "$url_file"
}
trap cleanup EXIT
base_url=$(bash "$root/tests/support/postgres.sh" start "$url_file")
[ -f "$work/scan/upper.ply" ] || "$towerscan" synth "$work/scan" --points "$points" --seed 1 >/dev/null 2>&1

commits() {  # committed + rolled-back transactions of database $1 so far
  "$psql" "$base_url" -Atc "SELECT xact_commit + xact_rollback FROM pg_stat_database WHERE datname = '$1'"
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores, $jobs jobs of $points points"
echo "| worker processes | jobs | wall s | jobs/min | worker CPU s/job (user+sys) | PostgreSQL transactions/job |"
echo "|---:|---:|---:|---:|---:|---:|"
for n in 1 2; do
  db="bench_workers_$n"
  "$psql" "$base_url" -qc "DROP DATABASE IF EXISTS $db" -c "CREATE DATABASE $db" >/dev/null
  url="${base_url%/postgres}/$db"
  data="$work/data_$n"
  rm -rf "$data"
  pids=()
  "$towerscan" serve --workers 0 --database "$url" --data-dir "$data" --port 0 \
    >"$work/api_$n.out" 2>"$work/api_$n.err" &
  pids+=($!)
  until grep -q "listening on" "$work/api_$n.out" 2>/dev/null; do sleep 0.1; done
  port=$(sed -n 's/.*127.0.0.1:\([0-9]*\).*/\1/p' "$work/api_$n.out" | head -1)
  worker_pids=()
  for w in $(seq 1 "$n"); do
    /usr/bin/time -f "%U %S" -o "$work/time_${n}_$w.txt" "$towerscan" worker --database "$url" \
      --data-dir "$data" --workers 1 --threads-per-job 1 >/dev/null 2>"$work/worker_${n}_$w.err" &
    worker_pids+=($!)
  done
  before=$(commits "$db")
  start=$(date +%s.%N)
  for j in $(seq 1 "$jobs"); do
    curl -sf -X PUT --data-binary "@$work/scan/upper.ply" \
      "http://127.0.0.1:$port/api/v1/scans?tower=B&segment=S$j&units=mm" >/dev/null
  done
  until [ "$(curl -sf "http://127.0.0.1:$port/api/v1/jobs?state=succeeded&limit=1" |
    python3 -c 'import json,sys; print(json.load(sys.stdin)["total"])')" -ge "$jobs" ]; do
    sleep 1
  done
  end=$(date +%s.%N)
  after=$(commits "$db")
  # SIGTERM to each worker itself (its /usr/bin/time would die and leave it running).
  for pid in "${worker_pids[@]}"; do kill -TERM "$(pgrep -P "$pid")"; done
  wait "${worker_pids[@]}" 2>/dev/null || true
  kill -TERM "${pids[0]}"
  wait "${pids[0]}" 2>/dev/null || true
  python3 - "$n" "$jobs" "$start" "$end" "$before" "$after" "$work"/time_"$n"_*.txt <<'PY'
import sys
n, jobs, start, end, before, after = sys.argv[1:7]
jobs, wall = int(jobs), float(end) - float(start)
cpu = sum(float(x) for f in sys.argv[7:] for x in open(f).read().split()[-2:])
print(f"| {n} | {jobs} | {wall:.1f} | {jobs * 60 / wall:.1f} | {cpu / jobs:.2f} | "
      f"{(int(after) - int(before)) / jobs:.0f} |")
PY
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
