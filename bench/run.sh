#!/usr/bin/env bash
# Runs every benchmark program in BUILD_DIR/bench/ in turn (called by `make bench`).
# The figures they print belong in docs/PERFORMANCE.md and docs/ACCURACY.md.
set -euo pipefail
build_dir="${1:-build}"
status=0
for program in "$build_dir"/bench/*; do
  [[ -f "$program" && -x "$program" ]] || continue
  echo "== $(basename "$program")"
  "$program" || { echo "$(basename "$program") failed" >&2; status=1; }
  echo
done
exit "$status"
