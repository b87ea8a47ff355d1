#!/usr/bin/env bash
# ctest dashboard_browser: the dashboard in Debian's headless Chromium.
#   tests/dashboard/run.sh TOWERSCAN_BINARY WORK_DIR
# Installs playwright-core from the committed lock (npm ci) into WORK_DIR, outside git,
# again only when the lock changed; then runs dashboard.test.mjs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
binary=$(realpath "$1")
work=$(realpath -m "$2")
command -v /usr/bin/chromium >/dev/null || {
  echo "FAIL: /usr/bin/chromium is missing; run deploy/install-deps.sh (or make deps)" >&2
  exit 1
}
source "$here/../support/npm_ci.sh"
npm_ci "$here" "$work" playwright-core
exec node "$here/dashboard.test.mjs" "$binary" "$work/node_modules"
