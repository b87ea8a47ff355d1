#!/usr/bin/env bash
# Installs every Debian 12 package towerscan needs to build, test and serve.
# Idempotent: when everything is present it only runs dpkg-query and exits.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache git curl
  libeigen3-dev libnanoflann-dev libpcl-dev libopencv-core-dev libopencv-imgproc-dev
  libcgal-dev libgmp-dev libmpfr-dev
  libcpp-httplib-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libsqlite3-dev sqlite3 libssl-dev
  # PostgreSQL: libpq for --database postgresql://…, and the server the tests start
  # (tests/support/postgres.sh: initdb and pg_ctl in a temporary folder).
  libpq-dev postgresql-15
  libgtest-dev libgmock-dev libbenchmark-dev
  libcairo2-dev librsvg2-dev libglib2.0-dev fonts-dejavu-core poppler-utils
  # clients/python/towerscan.py and its tests (tests/clients/python).
  python3 python3-requests
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done
# The dashboard's browser test (tests/dashboard): Debian's Chromium, Node.js and npm.
# TOWERSCAN_BROWSER_TESTS=0 skips them (the Docker build runs no tests). A Node.js that
# has its own npm (NodeSource's, which conflicts with Debian's npm) is kept as it is.
if [ "${TOWERSCAN_BROWSER_TESTS:-1}" != 0 ]; then
  command -v chromium >/dev/null || missing+=(chromium)
  command -v node >/dev/null || missing+=(nodejs)
  command -v npm >/dev/null || missing+=(npm)
fi
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
