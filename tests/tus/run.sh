#!/usr/bin/env bash
# ctest tus_client: resumable uploads by tus-js-client against the real server.
#   tests/tus/run.sh TOWERSCAN_BINARY WORK_DIR
# Installs tus-js-client from the committed lock (npm ci) into WORK_DIR, outside git, again
# only when the lock changed; then runs tus.test.mjs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
binary=$(realpath "$1")
work=$(realpath -m "$2")
source "$here/../support/npm_ci.sh"
npm_ci "$here" "$work" tus-js-client
exec node "$here/tus.test.mjs" "$binary" "$work/node_modules"
