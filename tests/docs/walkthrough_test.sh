#!/usr/bin/env bash
# ctest docs_walkthrough: runs the commands of docs/WALKTHROUGH.md against a real server,
# so the walk-through cannot rot.
#   tests/docs/walkthrough_test.sh TOWERSCAN_BINARY [WALKTHROUGH.md]
#
# Rules:
# - Every ```sh block is run, in order, as one bash script (set -eu, no pipefail: the
#   commands are meant for a plain interactive shell) in a fresh temporary folder, except
#   a block right after a line starting "<!-- walkthrough-test: skip" (the token section:
#   it starts a second server on 0.0.0.0 and names a placeholder HOST).
# - A line starting "make serve" is dropped: this test has already started
#   `towerscan serve --port 0 --data-dir TMP/var` (make serve would build in the checkout
#   and serve on 8080).
# - "build/towerscan" becomes the binary under test, "127.0.0.1:8080" the test server's
#   address, and "curl " becomes "curl --fail-with-body ", so an HTTP error fails the step.
# - Expected outputs: each `…_mm` number and `within_tolerance` shown in a block's
#   comment lines ("# {…}") must appear in that block's output, numbers within 0.1 mm (a
#   hair's change in the analysis does not fail the docs; another pair or method does);
#   the report must hold the four corner pairs; check-1.svg must be an SVG holding
#   the report's max error; the dashboard URL the doc names must serve the HTML page.
set -euo pipefail
export LC_ALL=C

binary=$(realpath "$1")
doc=$(realpath "${2:-$(dirname "$0")/../../docs/WALKTHROUGH.md}")
tmp=$(mktemp -d "${TMPDIR:-/tmp}/towerscan-walkthrough-XXXXXX")
server_pid=
cleanup() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }

# --- the blocks ---------------------------------------------------------------------------
mkdir -p "$tmp/blocks" "$tmp/work"
awk -v dir="$tmp/blocks" '
  /^<!-- walkthrough-test: skip/ { skip = 1; next }
  /^```sh[[:space:]]*$/ { n++; inblock = 1; out = sprintf("%s/%02d%s.sh", dir, n, skip ? ".skip" : ""); printf "" > out; next }
  /^```/ && inblock { inblock = 0; skip = 0; close(out); next }
  inblock { print > out; next }
  NF { skip = 0 }
' "$doc"
mapfile -t blocks < <(find "$tmp/blocks" -name '*.sh' ! -name '*.skip.sh' | sort)
[ ${#blocks[@]} -ge 5 ] || fail "only ${#blocks[@]} runnable sh blocks in $doc"
grep -q '^make serve' "${blocks[0]}" || fail "the first block does not start the server with make serve"

# --- the server ---------------------------------------------------------------------------
"$binary" serve --port 0 --data-dir "$tmp/var" >"$tmp/serve.out" 2>"$tmp/serve.err" &
server_pid=$!
port=
for _ in $(seq 100); do
  port=$(sed -n 's|.*listening on http://127\.0\.0\.1:\([0-9]*\).*|\1|p' "$tmp/serve.out")
  [ -n "$port" ] && break
  sleep 0.1
done
[ -n "$port" ] || {
  cat "$tmp/serve.err" >&2
  echo "FAIL: the server did not start" >&2
  exit 1
}

# --- run --------------------------------------------------------------------------------
script="$tmp/walkthrough.sh"
{
  echo 'set -eu'
  for block in "${blocks[@]}"; do
    echo "echo '@@block $(basename "$block" .sh)'"
    sed -e '/^make serve/d' \
      -e "s|build/towerscan|$binary|g" \
      -e "s|127\.0\.0\.1:8080|127.0.0.1:$port|g" \
      -e 's|curl |curl --fail-with-body |g' "$block"
  done
} >"$script"
if (cd "$tmp/work" && timeout 300 bash "$script") >"$tmp/out.log" 2>"$tmp/err.log"; then
  ok "all ${#blocks[@]} blocks ran"
else
  fail "the walk-through stopped (exit $?); its output:"
  cat "$tmp/out.log" "$tmp/err.log" >&2
fi

# Output of block NAME: the lines after its marker, up to the next one.
block_output() {
  awk -v name="$1" '/^@@block / { on = ($2 == name); next } on' "$tmp/out.log"
}

# --- expected outputs -------------------------------------------------------------------
for block in "${blocks[@]}"; do
  name=$(basename "$block" .sh)
  output=$(block_output "$name")
  while read -r pair; do
    [ -n "$pair" ] || continue
    key=${pair%%:*}
    shown=${pair#*:}
    if [[ $shown == true || $shown == false ]]; then
      grep -qF "$key:$shown" <<<"$output" && ok "block $name: $key:$shown" ||
        fail "block $name: the doc shows $key:$shown, the output has $(grep -oE "$key:[a-z]+" <<<"$output" | sort -u | tr '\n' ' ')"
      continue
    fi
    values=$(grep -oE "$key:-?[0-9.]+(e-?[0-9]+)?" <<<"$output" | cut -d: -f2 | tr '\n' ' ')
    if awk -v shown="$shown" -v values="$values" 'BEGIN {
         n = split(values, v, " ")
         for (i = 1; i <= n; i++) { d = v[i] - shown; if (d < 0) d = -d; if (d <= 0.1 + 1e-9) exit 0 }
         exit 1 }'; then
      ok "block $name: $key:$shown"
    else
      fail "block $name: the doc shows $key:$shown, the output has ${values:-nothing}"
    fi
  done < <(grep '^#' "$block" | grep -oE '"[a-z_]*(_mm|within_tolerance)":(-?[0-9.]+|true|false)' | sort -u)
done

report=$(grep -E '^\{.*"pairs":' "$tmp/out.log" | head -n 1 || true)
for corner in bottom_left bottom_right top_right top_left; do
  if grep -qE "\{\"corner\":\"$corner\"[^}]*\"error_mm\":[0-9.]+" <<<"$report"; then
    ok "the report has $corner"
  else
    fail "the report has no $corner pair with error_mm"
  fi
done

svg="$tmp/work/check-1.svg"
max=$(grep -oE '"max_error_mm":[0-9.]+' <<<"$report" | head -n 1 | cut -d: -f2)
if [ -s "$svg" ] && grep -q '<svg' "$svg" && grep -q '</svg>' "$svg"; then
  ok "check-1.svg is an SVG"
  if [ -n "$max" ] && grep -qF "$(printf '%.2f' "$max")" "$svg"; then
    ok "check-1.svg shows the max error $(printf '%.2f' "$max")"
  else
    fail "check-1.svg does not show the max error ${max:-?}"
  fi
else
  fail "check-1.svg was not written as an SVG"
fi

if grep -q '<http://127.0.0.1:8080/>' "$doc"; then
  page=$(curl -sS -D "$tmp/page.headers" "http://127.0.0.1:$port/" || true)
  if grep -qi '^content-type: text/html' "$tmp/page.headers" && grep -q '<title>towerscan</title>' <<<"$page"; then
    ok "the dashboard answers at /"
  else
    fail "the dashboard at / did not answer with the page"
  fi
else
  fail "the doc does not name the dashboard URL <http://127.0.0.1:8080/>"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "walkthrough: all checks passed"
