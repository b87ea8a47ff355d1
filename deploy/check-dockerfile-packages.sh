#!/usr/bin/env bash
# Checks deploy/Dockerfile without Docker (none runs here): its structure, and that the
# runtime stage's package list neither drifts from deploy/install-deps.sh nor from what
# the binary links.
#   deploy/check-dockerfile-packages.sh [path/to/towerscan]
# Without a binary the link check is skipped (said so). Uses `dockerfile-utils lint`
# (npm: dockerfile-utils) when it is on PATH; hadolint is in neither Debian 12 nor npm.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=deploy/check-helpers.sh
source "$here/check-helpers.sh"
dockerfile="$here/Dockerfile"
deps="$here/install-deps.sh"
binary="${1:-}"
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }
# expect MESSAGE REGEX TEXT: ok when TEXT has a line matching REGEX.
expect() {
  if grep -qE -- "$2" <<<"$3"; then ok "$1"; else fail "$1"; fi
}

# --- structure -------------------------------------------------------------------------
# Instructions with continuation lines joined, comments dropped.
instructions=$(sed -e '/^[[:space:]]*#/d' "$dockerfile" | sed -e ':a' -e '/\\$/N; s/\\\n//; ta')
froms=$(grep -cE '^FROM debian:bookworm-slim( AS [a-z]+)?$' <<<"$instructions" || true)
if [ "$(grep -c '^FROM ' <<<"$instructions")" -eq 2 ] && [ "$froms" -eq 2 ]; then
  ok "two stages, both FROM debian:bookworm-slim"
else
  fail "expected exactly two stages, both FROM debian:bookworm-slim"
fi
runtime=$(awk '/^FROM /{n++} n==2' <<<"$instructions")
last_user=$(grep '^USER ' <<<"$runtime" | tail -n 1 | awk '{print $2}')
case "${last_user%%:*}" in
  "" | root | 0) fail "the runtime stage must end as a non-root USER (got '${last_user}')" ;;
  *) ok "runtime runs as $last_user" ;;
esac
expect "data volume /var/lib/towerscan" '^VOLUME \["/var/lib/towerscan"\]$' "$runtime"
expect "EXPOSE 8080" '^EXPOSE 8080$' "$runtime"
expect "HEALTHCHECK on /healthz" '^HEALTHCHECK .*CMD .*/healthz' "$runtime"
expect "runtime copies the binary from the build stage" '^COPY --from=build ' "$runtime"
expect "build stage runs deploy/install-deps.sh (the one package list)" 'bash deploy/install-deps.sh' "$instructions"
if grep -qiE 'TOWERSCAN_TOKEN(_FILE)?=' <<<"$instructions"; then
  fail "a token must come from the environment at run time, not from the image"
else
  ok "no token baked into the image"
fi
if command -v dockerfile-utils >/dev/null; then
  if dockerfile-utils lint "$dockerfile"; then ok "dockerfile-utils lint"; else fail "dockerfile-utils lint"; fi
else
  echo "skip: dockerfile-utils not on PATH (npm install -g dockerfile-utils), structure checked above"
fi

# --- package lists ---------------------------------------------------------------------
mapfile -t build_packages < <(sed -n '/^packages=(/,/^)/p' "$deps" | sed '1d;$d;s/#.*//' | tr ' ' '\n' | sed '/^$/d')
mapfile -t runtime_packages < <(sed -n '/runtime-packages:begin/,/runtime-packages:end/p' "$dockerfile" |
  grep -E '^[[:space:]]+[a-z0-9][a-z0-9.+-]+ \\$' | awk '{print $1}')
[ ${#build_packages[@]} -gt 0 ] || fail "no package list found in $deps"
[ ${#runtime_packages[@]} -gt 0 ] || fail "no runtime-packages block found in $dockerfile"
# Tools installed on purpose beside the libraries (sqlite3: `.backup` inside the container;
# fonts-dejavu-core: the PDF reports' and their pictures' text).
tools=(sqlite3 fonts-dejavu-core)

source_of() {
  local s
  s=$(dpkg-query -W -f='${source:Package}' "$1" 2>/dev/null) ||
    s=$(apt-cache show --no-all-versions "$1" 2>/dev/null | awk '/^Source:/{print $2; f=1} END{if(!f) exit 1}') ||
    s=$(apt-cache show --no-all-versions "$1" 2>/dev/null | awk '/^Package:/{print $2; exit}')
  echo "$s"
}
declare -A allowed_sources=()
for p in "${build_packages[@]}"; do
  s=$(source_of "$p")
  [ -n "$s" ] && allowed_sources[$s]=1
done
# build-essential's compiler and C library: their runtime parts (libstdc++6, libgomp1, libc6).
compiler_dev=$(dpkg -S "$(readlink -f "$(c++ -print-file-name=libstdc++.so)")" 2>/dev/null | cut -d: -f1 || true)
for p in $compiler_dev libc6-dev; do
  s=$(source_of "$p")
  [ -n "$s" ] && allowed_sources[$s]=1
done
for p in "${runtime_packages[@]}"; do
  s=$(source_of "$p")
  if [ -z "$s" ]; then
    fail "runtime package $p is unknown to dpkg and apt"
  elif [ -z "${allowed_sources[$s]:-}" ]; then
    fail "runtime package $p (source $s) comes from no package in deploy/install-deps.sh"
  fi
done
for t in "${tools[@]}"; do
  in_list "$t" "${build_packages[@]}" || fail "runtime tool $t is not in deploy/install-deps.sh"
done
[ "$failures" -eq 0 ] && ok "${#runtime_packages[@]} runtime packages all built from install-deps.sh's sources"

if [ -n "$binary" ] && [ -x "$binary" ]; then
  declare -A needed=()
  # ldd once, and one dpkg -S for all the libraries: each call reads dpkg's whole file list,
  # which took minutes a library on a loaded machine.
  resolved=$(ldd "$binary")
  declare -A path_of=()
  while read -r lib; do
    path=$(awk -v n="$lib" '$1 == n {print $3}' <<<"$resolved")
    [ -n "$path" ] || { fail "$binary needs $lib, which ldd cannot find"; continue; }
    path_of[$lib]=$path
  done < <(objdump -p "$binary" | awk '/NEEDED/ {print $2}')
  declare -A owner=()
  if [ ${#path_of[@]} -gt 0 ]; then
    queries=()
    for lib in "${!path_of[@]}"; do queries+=("$(readlink -f "${path_of[$lib]}")" "${path_of[$lib]}"); done
    # "pkg[:arch]: /path" a line; a path no package owns is only missing from the answer.
    while IFS= read -r line; do
      owner[${line#*: }]=${line%%: *}
    done < <(dpkg -S "${queries[@]}" 2>/dev/null || true)
  fi
  for lib in "${!path_of[@]}"; do
    path=${path_of[$lib]}
    pkg=${owner[$(readlink -f "$path")]:-${owner[$path]:-}}
    pkg=${pkg%%:*}
    [ -n "$pkg" ] || { fail "$lib ($path) belongs to no Debian package"; continue; }
    needed[$pkg]=1
  done
  declare -A listed=()
  for p in "${runtime_packages[@]}"; do listed[$p]=1; done
  for p in "${!needed[@]}"; do
    [ -n "${listed[$p]:-}" ] || fail "the binary links $p, missing from the Dockerfile's runtime packages"
  done
  for p in "${runtime_packages[@]}"; do
    in_list "$p" "${tools[@]}" && continue
    [ -n "${needed[$p]:-}" ] || fail "runtime package $p is not linked by the binary (drop it or list it as a tool)"
  done
  [ "$failures" -eq 0 ] && ok "runtime libraries = the binary's NEEDED libraries' packages (${#needed[@]})"
else
  echo "skip: no built towerscan given, the runtime list was not compared with the binary's links"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
