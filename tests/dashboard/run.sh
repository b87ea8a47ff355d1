#!/usr/bin/env bash
# ctest dashboard_browser: the dashboard in Debian's headless Chromium.
#   tests/dashboard/run.sh TOWERSCAN_BINARY WORK_DIR
# Installs playwright-core from the committed lock (npm ci) into WORK_DIR, outside git,
# again only when the lock changed; then runs dashboard.test.mjs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
binary=$(realpath "$1")
work=$(realpath -m "$2")
for tool in /usr/bin/chromium node npm; do
  command -v "$tool" >/dev/null || {
    echo "FAIL: $tool is missing; run deploy/install-deps.sh (or make deps)" >&2
    exit 1
  }
done
mkdir -p "$work"
if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" ||
  [ ! -f "$work/node_modules/playwright-core/package.json" ]; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  (cd "$work" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
fi
exec node "$here/dashboard.test.mjs" "$binary" "$work/node_modules"
