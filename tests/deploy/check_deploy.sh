#!/usr/bin/env bash
# ctest deploy_files: the deploy/ files hold together without Docker, systemd or nginx running.
#   tests/deploy/check_deploy.sh [path/to/towerscan]
# With a built binary it also starts `towerscan serve --config deploy/towerscan.conf.example`
# and runs the Dockerfile's HEALTHCHECK command against it.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
deploy="$root/deploy"
# shellcheck source=deploy/check-helpers.sh
source "$deploy/check-helpers.sh"
binary="${1:-}"
if [ -n "$binary" ]; then
  if [ -x "$binary" ]; then binary=$(readlink -f "$binary"); else echo "skip: $binary is not built"; binary=""; fi
fi
# The image ships a Release build: a sanitizer build's links (libasan, and gcc's
# --no-as-needed around it keeps every library) say nothing about its runtime list.
link_binary=$binary
[ "${TOWERSCAN_SANITIZED_BUILD:-0}" = 1 ] && link_binary=""
work=$(mktemp -d)
server_pid=""
cleanup() {
  [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }
has() { grep -qE -- "$1" "$2"; }
expect() {
  if has "$2" "$3"; then ok "$1"; else fail "$1"; fi
}
# refuses MESSAGE COMMAND…: ok when COMMAND fails.
refuses() {
  local message=$1
  shift
  if "$@" >/dev/null 2>&1; then fail "not refused: $message"; else ok "refused: $message"; fi
}

# --- Dockerfile: structure and package lists, and the check can fail ---------------------
# The linter, dockerfile-utils (npm; hadolint is in neither Debian 12 nor npm), comes from
# the committed lock, installed once beside the binary's build dir.
if [ -n "$binary" ]; then
  command -v npm >/dev/null || { echo "FAIL: npm is missing; run deploy/install-deps.sh" >&2; exit 1; }
  lint_dir="$(dirname "$binary")/deploy-lint"
  if ! cmp -s "$root/tests/deploy/package-lock.json" "$lint_dir/package-lock.json" ||
    [ ! -x "$lint_dir/node_modules/.bin/dockerfile-utils" ]; then
    mkdir -p "$lint_dir"
    cp "$root/tests/deploy/package.json" "$root/tests/deploy/package-lock.json" "$lint_dir/"
    (cd "$lint_dir" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
  fi
  PATH="$lint_dir/node_modules/.bin:$PATH"
fi
if bash "$deploy/check-dockerfile-packages.sh" "$link_binary"; then ok "Dockerfile"; else fail "Dockerfile"; fi
mutant="$work/deploy"
cp -r "$deploy" "$mutant"
sed -i 's/^USER .*/USER root/' "$mutant/Dockerfile"
refuses "a Dockerfile running as root" bash "$mutant/check-dockerfile-packages.sh"
cp "$deploy/Dockerfile" "$mutant/Dockerfile"
sed -i 's/^\(       sqlite3 \\\)$/\1\n       libboost-dev \\/' "$mutant/Dockerfile"
refuses "a runtime package from outside install-deps.sh" bash "$mutant/check-dockerfile-packages.sh"
if [ -n "$binary" ]; then
  cp "$deploy/Dockerfile" "$mutant/Dockerfile"
  sed -i 's/^HEALTHCHECK /HEALTHCHECK --bogus=1 /' "$mutant/Dockerfile"
  refuses "a Dockerfile the linter rejects" bash "$mutant/check-dockerfile-packages.sh"
fi
if [ -n "$link_binary" ]; then
  cp "$deploy/Dockerfile" "$mutant/Dockerfile"
  sed -i '/^       libsqlite3-0 \\$/d' "$mutant/Dockerfile"
  refuses "a runtime list without a linked library" bash "$mutant/check-dockerfile-packages.sh" "$link_binary"
fi

# --- Makefile: `make serve` builds the server binary only, not the tests and benches -------
serve_builds() { make -s -n -C "$1" serve BUILD_DIR="$work/b" | grep -E '^cmake --build ' || true; }
builds_only_towerscan() {
  local lines
  lines=$(serve_builds "$1")
  [ -n "$lines" ] && ! grep -vqE -- '--target towerscan$' <<<"$lines"
}
if builds_only_towerscan "$root"; then ok "make serve builds only --target towerscan"; else fail "make serve builds more than towerscan: $(serve_builds "$root")"; fi
mkdir -p "$work/make"
sed 's/^serve: configure$/serve: build/' "$root/Makefile" >"$work/make/Makefile"
refuses "a make serve that builds every target" builds_only_towerscan "$work/make"

# --- settings: the example config documents every key, and nothing else ------------------
if [ -n "$binary" ]; then
  mapfile -t keys < <("$binary" serve --help | grep -oE '^  --[a-z-]+' | sed 's/^  --//; s/-/_/g' | grep -vxE 'help|config')
else
  mapfile -t keys < <(sed -n '/settingDescriptions()/,/return keys/p' "$root/server/workers/Config.cpp" |
    grep -oE '^ +\{"[a-z_]+"' | grep -oE '[a-z_]+')
fi
[ ${#keys[@]} -ge 10 ] || fail "found only ${#keys[@]} setting keys"
conf="$deploy/towerscan.conf.example"
for k in "${keys[@]}"; do
  has "^(# )?$k = " "$conf" || fail "towerscan.conf.example does not document $k"
done
while read -r k; do
  in_list "$k" "${keys[@]}" || fail "towerscan.conf.example sets unknown key $k"
done < <(grep -oE '^(# )?[a-z_]+ = ' "$conf" | sed 's/^# //; s/ = $//')
while read -r k; do
  in_list "$k" "${keys[@]}" || fail "towerscan.env.example sets unknown TOWERSCAN_${k^^}"
done < <(grep -oE '^(# )?TOWERSCAN_[A-Z_]+=' "$deploy/towerscan.env.example" | sed 's/^# //; s/^TOWERSCAN_//; s/=$//' | tr '[:upper:]' '[:lower:]')
expect "towerscan.env.example sets TOWERSCAN_TOKEN" '^TOWERSCAN_TOKEN=' "$deploy/towerscan.env.example"
[ "$failures" -eq 0 ] && ok "towerscan.conf.example documents all ${#keys[@]} settings"

# --- compose ------------------------------------------------------------------------------
compose="$deploy/compose.yaml"
if python3 -c 'import yaml' 2>/dev/null; then
  if python3 - "$compose" "$deploy" <<'PY'; then ok "compose.yaml: build, env_file, data volume"; else fail "compose.yaml"; fi
import os, sys, yaml
path, deploy = sys.argv[1], sys.argv[2]
doc = yaml.safe_load(open(path))
svc = doc["services"]["towerscan"]
base = os.path.dirname(path)
assert os.path.isfile(os.path.join(base, svc["build"]["context"], svc["build"]["dockerfile"])), "build.dockerfile"
assert svc["env_file"] == ["towerscan.env"], "env_file"
assert os.path.isfile(os.path.join(deploy, "towerscan.env.example")), "towerscan.env.example"
volume, target = svc["volumes"][0].split(":")
assert target == "/var/lib/towerscan" and volume in doc["volumes"], "data volume"
assert all(not str(k).startswith("TOWERSCAN_TOKEN") for k in (svc.get("environment") or {})), "token inline"
PY
else
  echo "skip: python3 yaml missing, compose.yaml checked by grep only"
  expect "compose.yaml mounts the data volume" 'towerscan-data:/var/lib/towerscan' "$compose"
fi

# --- compose.nodes.yaml: postgres, an API node, scalable workers, one shared data dir ------
nodes="$deploy/compose.nodes.yaml"
if python3 -c 'import yaml' 2>/dev/null; then
  if python3 "$root/tests/deploy/check_compose_nodes.py" "$nodes"; then ok "compose.nodes.yaml"; else fail "compose.nodes.yaml"; fi
  sed 's/^    # The image.s HEALTHCHECK asks/    ports: ["8081:8080"]\n&/' "$nodes" >"$mutant/compose.nodes.yaml"
  refuses "a worker service that publishes a port (no --scale)" python3 "$root/tests/deploy/check_compose_nodes.py" "$mutant/compose.nodes.yaml"
  sed 's#"--data-dir", "/srv/towerscan"\]#"--data-dir", "/var/lib/towerscan"]#' "$nodes" >"$mutant/compose.nodes.yaml"
  refuses "nodes on different data dirs" python3 "$root/tests/deploy/check_compose_nodes.py" "$mutant/compose.nodes.yaml"
else
  echo "skip: python3 yaml missing, compose.nodes.yaml checked by grep only"
  expect "compose.nodes.yaml runs a pure API node" '"serve", "--workers", "0"' "$nodes"
  expect "compose.nodes.yaml mounts the shared data dir" 'towerscan-shared:/srv/towerscan' "$nodes"
fi
has 'install -d -o towerscan -g towerscan -m 0750 /var/lib/towerscan /srv/towerscan$' "$deploy/Dockerfile" ||
  fail "the image does not create /srv/towerscan for the towerscan user (compose.nodes.yaml's data dir)"

# --- systemd ------------------------------------------------------------------------------
unit="$deploy/towerscan.service"
for key in '^User=towerscan$' '^ProtectSystem=strict$' '^ReadWritePaths=/var/lib/towerscan$' \
  '^NoNewPrivileges=yes$' '^PrivateTmp=yes$' '^ProtectHome=yes$' '^CapabilityBoundingSet=$' \
  '^ExecStart=/usr/local/bin/towerscan serve --config /etc/towerscan/towerscan.conf$'; do
  has "$key" "$unit" || fail "towerscan.service lacks ${key//[\^\$]/}"
done
has '^data_dir = /var/lib/towerscan$' "$conf" || fail "the example config's data_dir is not the unit's ReadWritePaths"
# verify_unit UNIT: systemd-analyze verify, which checks that ExecStart exists: pointed at
# a real executable.
verify_unit() {
  command -v systemd-analyze >/dev/null || return 0
  local copy
  copy="$work/$(basename "$1")"
  sed "s#^ExecStart=/usr/local/bin/towerscan #ExecStart=${binary:-/bin/true} #" "$1" >"$copy"
  if out=$(systemd-analyze verify "$copy" 2>&1) && [ -z "$out" ]; then
    ok "systemd-analyze verify $(basename "$1")"
  else
    fail "systemd-analyze verify $(basename "$1"): $out"
  fi
}
command -v systemd-analyze >/dev/null || echo "skip: systemd-analyze not installed; the units' keys were checked by grep"
verify_unit "$unit"
# The nodes' units: hardened as towerscan.service, on the shared mount, the URL from a file.
for node in api worker; do
  nunit="$deploy/systemd/towerscan-$node.service"
  for key in '^User=towerscan$' '^ProtectSystem=strict$' '^ReadWritePaths=/srv/towerscan$' \
    '^RequiresMountsFor=/srv/towerscan$' '^NoNewPrivileges=yes$' '^CapabilityBoundingSet=$' \
    '^EnvironmentFile=/etc/towerscan/nodes.env$' '^KillSignal=SIGTERM$' \
    '^ExecStart=/usr/local/bin/towerscan .*--data-dir /srv/towerscan( |$)'; do
    has "$key" "$nunit" || fail "towerscan-$node.service lacks ${key//[\^\$]/}"
  done
  verify_unit "$nunit"
done
has '^ExecStart=/usr/local/bin/towerscan serve .*--workers 0' "$deploy/systemd/towerscan-api.service" ||
  fail "towerscan-api.service is not a pure API node (--workers 0)"
has '^ExecStart=/usr/local/bin/towerscan worker ' "$deploy/systemd/towerscan-worker.service" ||
  fail "towerscan-worker.service does not run towerscan worker"
expect "nodes.env.example sets TOWERSCAN_DATABASE_URL" '^TOWERSCAN_DATABASE_URL=postgresql://' "$deploy/systemd/nodes.env.example"
# The flags the nodes' units and compose file pass exist (once the binary has the command).
flags_of() {
  grep -hE "^ExecStart=/usr/local/bin/towerscan $1 " "$deploy/systemd/"*.service | grep -oE -- ' --[a-z-]+' | sed 's/^ //'
  python3 -c 'import sys, yaml
for s in yaml.safe_load(open(sys.argv[1]))["services"].values():
    c = [str(a) for a in s.get("command") or []]
    if c[:1] == [sys.argv[2]]: print("\n".join(a for a in c if a.startswith("--")))' "$nodes" "$1" 2>/dev/null
}
if [ -n "$binary" ]; then
  for command in serve worker; do
    # An unknown command prints the main help instead of its own.
    if help=$("$binary" "$command" --help 2>/dev/null) && grep -q "^Usage: towerscan $command " <<<"$help"; then
      while read -r f; do
        grep -qE -- "(^|[ ,])$f([ ,]|$)" <<<"$help" || fail "towerscan $command has no $f (used in deploy/)"
      done < <(flags_of "$command" | sort -u)
      ok "the flags deploy/ passes to towerscan $command exist: $(flags_of "$command" | sort -u | tr '\n' ' ')"
    else
      echo "skip: this towerscan has no \`$command\` command; its flags in deploy/ were not checked"
    fi
  done
fi

# --- nginx --------------------------------------------------------------------------------
nginx="$deploy/nginx-towerscan.conf"
for key in 'client_max_body_size 8g;' 'proxy_request_buffering off;' 'proxy_read_timeout [0-9]+s;' \
  'proxy_send_timeout [0-9]+s;' 'ssl_certificate ' 'server 127\.0\.0\.1:8080;' 'proxy_pass http://towerscan;'; do
  has "$key" "$nginx" || fail "nginx-towerscan.conf lacks $key"
done
if command -v nginx >/dev/null && command -v openssl >/dev/null; then
  # nginx -t (which binds no port) on the example in a throw-away prefix, self-signed certificate.
  nx="$work/nginx"
  mkdir -p "$nx/logs"
  openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=towerscan.example.org \
    -keyout "$nx/key.pem" -out "$nx/cert.pem" 2>/dev/null
  sed -e "s#/etc/letsencrypt/live/towerscan.example.org/fullchain.pem#$nx/cert.pem#" \
    -e "s#/etc/letsencrypt/live/towerscan.example.org/privkey.pem#$nx/key.pem#" \
    "$nginx" >"$nx/site.conf"
  cat >"$nx/nginx.conf" <<NGINX
pid $nx/nginx.pid;
error_log $nx/logs/error.log;
events {}
http {
  access_log off;
  client_body_temp_path $nx/body;
  proxy_temp_path $nx/proxy;
  include $nx/site.conf;
}
NGINX
  if out=$(nginx -t -q -p "$nx" -e "$nx/logs/error.log" -c "$nx/nginx.conf" 2>&1); then
    ok "nginx -t accepts nginx-towerscan.conf"
  else
    fail "nginx -t: $out"
  fi
else
  echo "skip: nginx or openssl not installed; the nginx example was checked by grep only"
fi

# --- the example config and the HEALTHCHECK against a real server ------------------------
if [ -n "$binary" ]; then
  healthcheck=$(sed -e ':a' -e '/\\$/N; s/\\\n//; ta' "$deploy/Dockerfile" | grep '^HEALTHCHECK ' |
    sed 's/.* CMD //')
  run_healthcheck() {
    python3 -c 'import json, os, subprocess, sys
sys.exit(subprocess.run(json.loads(sys.argv[1]), timeout=5).returncode)' "$healthcheck"
  }
  mkfifo "$work/out"
  # The config example plus the env example (its token set), as systemd runs it; loopback.
  (
    set -a
    # shellcheck source=/dev/null
    . "$deploy/towerscan.env.example"
    set +a
    exec "$binary" serve --config "$conf" --data-dir "$work/data" --port 0
  ) >"$work/out" 2>"$work/err" &
  server_pid=$!
  if read -r -t 30 line <"$work/out" && [[ "$line" =~ :([0-9]+)$ ]]; then
    export TOWERSCAN_PORT="${BASH_REMATCH[1]}"
    ok "towerscan serve starts with towerscan.conf.example and towerscan.env.example (port $TOWERSCAN_PORT)"
    if run_healthcheck; then ok "HEALTHCHECK passes on a live server with a token"; else fail "HEALTHCHECK on a live server"; fi
    exec 3<>"/dev/tcp/127.0.0.1/$TOWERSCAN_PORT"
    printf 'GET /api/v1/towers HTTP/1.0\r\nHost: localhost\r\n\r\n' >&3
    status=$(head -n 1 <&3)
    exec 3<&-
    if [[ "$status" == *" 401 "* ]]; then ok "the env example's token is required"; else fail "no token: $status"; fi
    kill -TERM "$server_pid"
    if wait "$server_pid"; then ok "SIGTERM stops the server with 0"; else fail "server exit after SIGTERM"; fi
    server_pid=""
    if run_healthcheck 2>/dev/null; then fail "HEALTHCHECK passes with no server"; else ok "HEALTHCHECK fails with no server"; fi
  else
    fail "towerscan serve --config towerscan.conf.example did not start: $(cat "$work/err")"
  fi
  # The image's ENV without a token must not start: it would listen on 0.0.0.0 unprotected.
  mapfile -t image_env < <(sed -e ':a' -e '/\\$/N; s/\\\n//; ta' "$deploy/Dockerfile" | grep '^ENV ' |
    grep -oE 'TOWERSCAN_[A-Z_]+=[^ ]+')
  code=0
  env -i PATH="$PATH" "${image_env[@]}" TOWERSCAN_DATA_DIR="$work/image-data" TOWERSCAN_PORT=0 \
    timeout 10 "$binary" serve >/dev/null 2>"$work/image-err" || code=$?
  if [ "$code" -eq 2 ] && grep -q 'set a token' "$work/image-err"; then
    ok "the image's environment (${image_env[*]}) refuses to start without a token"
  else
    fail "the image's environment without a token exited with $code: $(cat "$work/image-err")"
  fi
else
  echo "skip: no built towerscan given; the example config and HEALTHCHECK were not run"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "all deploy checks passed"
