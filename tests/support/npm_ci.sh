# Sourced by the node-based ctests (tests/dashboard/run.sh, tests/openapi/run.sh):
#   npm_ci PACKAGE_DIR WORK_DIR PACKAGE
# Checks that node and npm are there, then installs PACKAGE_DIR's pinned packages from its
# committed lock (npm ci) into WORK_DIR, outside git, again only when the lock changed or
# PACKAGE is missing.
npm_ci() {
  local here=$1 work=$2 package=$3 tool
  for tool in node npm; do
    command -v "$tool" >/dev/null || {
      echo "FAIL: $tool is missing; run deploy/install-deps.sh (or make deps)" >&2
      exit 1
    }
  done
  mkdir -p "$work"
  if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" ||
    [ ! -f "$work/node_modules/$package/package.json" ]; then
    cp "$here/package.json" "$here/package-lock.json" "$work/"
    (cd "$work" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
  fi
}
