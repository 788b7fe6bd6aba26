#!/usr/bin/env bash
# End-to-end tests of the map in headless Chromium against the real service.
#
#   bash tests/browser/run.sh
#
# Needs Node >= 18 and Debian's Chromium (apt-get install -y chromium); installs
# playwright-core from npm (never a browser of its own). Builds `shyway` (release) unless
# SHYWAY_BIN points at one, starts `shyway serve --listen 127.0.0.1:0`, runs the tests with
# `node --test`, stops the service. Screenshots go to artifacts/browser/. Tests of another
# city (city.test.js) start their own services from SHYWAY_BIN on tests/fixtures/delhi_ina
# (or SHYWAY_CITY_MAP).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"

export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1
if [ ! -d "$here/node_modules/playwright-core" ]; then
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
fi
export CHROMIUM_PATH="${CHROMIUM_PATH:-/usr/bin/chromium}"
if [ ! -x "$CHROMIUM_PATH" ]; then
  echo "no Chromium at $CHROMIUM_PATH: apt-get install -y chromium" >&2
  exit 1
fi

bin="${SHYWAY_BIN:-}"
if [ -z "$bin" ]; then
  cargo build --release --locked -p shyway-server --bin shyway
  bin="$root/target/release/shyway"
fi
export SHYWAY_BIN="$bin"

mkdir -p artifacts/browser
log="artifacts/browser/shyway.log"
out="$(mktemp)"
"$bin" serve --listen 127.0.0.1:0 >"$out" 2>"$log" &
pid=$!
cleanup() {
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  rm -f "$out"
}
trap cleanup EXIT

addr=""
for _ in $(seq 1 600); do
  addr="$(sed -n 's/^shyway listening on http:\/\/\([^ ]*\).*/\1/p' "$out" | head -n1)"
  [ -n "$addr" ] && break
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "shyway exited before listening:" >&2
    cat "$out" "$log" >&2
    exit 1
  fi
  sleep 0.1
done
if [ -z "$addr" ]; then
  echo "shyway did not print its address within 60 s" >&2
  exit 1
fi
export SHYWAY_URL="http://$addr"
echo "shyway at $SHYWAY_URL (pid $pid)"

node --test --test-concurrency=1 "$here"/*.test.js
