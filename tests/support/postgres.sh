#!/usr/bin/env bash
# A real PostgreSQL 15 for the tests (tests/support/PostgresServer.h).
#   postgres.sh start URL_FILE  initdb and pg_ctl start in a new /tmp folder on a free port;
#                               writes "URL FOLDER" to URL_FILE
#   postgres.sh stop URL_FILE   stops that server and removes its folder
# PostgreSQL refuses to run as root, so as root the folder belongs to `nobody` and the
# server runs as that user. TOWERSCAN_PG_BIN overrides the binaries' folder.
set -euo pipefail
bin=${TOWERSCAN_PG_BIN:-/usr/lib/postgresql/15/bin}
command=${1:?start or stop}
url_file=${2:?url file}

as_server_user() {
  if [ "$(id -u)" = 0 ]; then runuser -u nobody -- "$@"; else "$@"; fi
}

case $command in
start)
  if [ ! -x "$bin/initdb" ]; then
    echo "postgres.sh: no PostgreSQL 15 in $bin (deploy/install-deps.sh installs postgresql-15)" >&2
    exit 1
  fi
  dir=$(mktemp -d /tmp/towerscan-pg.XXXXXX)
  [ "$(id -u)" = 0 ] && chown nobody "$dir"
  cd "$dir"  # the server user may not see the caller's folder
  as_server_user "$bin/initdb" -D "$dir/data" -U postgres -A trust -E UTF8 --no-locale -N \
    >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
  # A port taken between the pick and the start fails pg_ctl: pick again.
  for _ in 1 2 3 4 5; do
    port=$((20000 + RANDOM % 40000))
    if as_server_user "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 -o \
      "-p $port -k $dir -c listen_addresses=127.0.0.1 -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=300" \
      start >/dev/null 2>&1; then
      echo "postgresql://postgres@127.0.0.1:$port/postgres $dir" >"$url_file"
      echo "postgresql://postgres@127.0.0.1:$port/postgres"
      exit 0
    fi
  done
  cat "$dir/server.log" >&2
  exit 1
  ;;
stop)
  [ -f "$url_file" ] || exit 0
  read -r _ dir <"$url_file"
  cd /
  as_server_user "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
  rm -rf "$dir" "$url_file"
  ;;
*)
  echo "postgres.sh: start or stop" >&2
  exit 2
  ;;
esac
