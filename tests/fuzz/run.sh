#!/usr/bin/env bash
# Runs each libFuzzer target of BUILD_DIR for SECONDS, one after the other, at nice 19 with
# one job (the machine is shared). New inputs go to WORK_DIR/<target>; crashes, hangs and
# out-of-memory inputs to WORK_DIR/artifacts. Exit 1 when any target found something.
# Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS] [TARGET...]
set -uo pipefail
build=$1
seconds=${2:-60}
shift $(($# < 2 ? $# : 2))
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "$build" && pwd)
work=${WORK_DIR:-$build/fuzz-work}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ply pcd text ptx las e57 check_body station_transform)
mkdir -p "$work/artifacts"
work=$(cd "$work" && pwd)
cd "$work"  # -jobs writes fuzz-<job>.log into the current folder
failed=()
for t in "${targets[@]}"; do
  mkdir -p "$work/$t"
  echo "fuzz: $t for ${seconds} s" >&2
  if ! nice -n 19 "$build/tests/fuzz/fuzz_$t" "$work/$t" "$here/corpus/$t" \
      -max_total_time="$seconds" -jobs=1 -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
      -artifact_prefix="$work/artifacts/$t-" -print_final_stats=1 >"$work/$t.run.log" 2>&1; then
    failed+=("$t")
    tail -n 40 fuzz-0.log >&2
  fi
  if compgen -G "$work/artifacts/$t-*" >/dev/null; then
    [[ " ${failed[*]} " == *" $t "* ]] || failed+=("$t")
  fi
  grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ +DONE)' fuzz-0.log >&2 || true
  mv -f fuzz-0.log "$t.log" 2>/dev/null
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]} (inputs in $work/artifacts)" >&2
  exit 1
fi
