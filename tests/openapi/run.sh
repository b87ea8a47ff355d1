#!/usr/bin/env bash
# ctest openapi_lint and openapi_responses:
#   tests/openapi/run.sh lint WORK_DIR
#   tests/openapi/run.sh responses WORK_DIR LOG_DIR
# Installs the pinned packages from the committed lock (npm ci) into WORK_DIR, outside git,
# again only when the lock changed. `lint` runs @redocly/cli on openapi.yaml with every
# recommended rule as an error (redocly.yaml), so one warning fails; `responses` validates
# the e2e tests' logged responses against openapi.yaml (validate_responses.mjs).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mode=$1
work=$(realpath -m "$2")
source "$here/../support/npm_ci.sh"
npm_ci "$here" "$work" @redocly/cli
case "$mode" in
  lint)
    exec "$work/node_modules/.bin/redocly" lint --config "$here/redocly.yaml" "$root/openapi.yaml"
    ;;
  responses)
    exec node "$here/validate_responses.mjs" "$root/openapi.yaml" "$root/docs/API.md" "$3" \
      "$work/node_modules"
    ;;
  *)
    echo "usage: run.sh lint|responses WORK_DIR [LOG_DIR]" >&2
    exit 2
    ;;
esac
