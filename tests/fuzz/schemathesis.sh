#!/usr/bin/env bash
# Property-based API fuzzing against the OpenAPI document (schemathesis from PyPI): starts
# `shyway serve` on 127.0.0.1 (the Delhi sample by default: small, so every generated route
# is computed quickly), runs schemathesis on GET /openapi.json, and fails on any 5xx
# (check not_a_server_error) except 503 from load shedding or timeouts, which the document
# declares. The other checks (schema, status-code and content-type conformance, ...) run
# too; their findings are reported, and fail the run with STRICT=1.
#   bash tests/fuzz/schemathesis.sh   # MAX_EXAMPLES=100 CONFIG=config/delhi.toml BIN=target/debug/shyway
set -euo pipefail
cd "$(dirname "$0")/../.."
MAX_EXAMPLES=${MAX_EXAMPLES:-100}
CONFIG=${CONFIG:-config/delhi.toml}
BIN=${BIN:-target/debug/shyway}
VENV=${SHYWAY_FUZZ_VENV:-tests/fuzz/.venv}

if [ ! -x "$VENV/bin/schemathesis" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q -r tests/fuzz/requirements.txt
fi
if [ ! -x "$BIN" ]; then
  cargo build --locked -p shyway-server --bin shyway
fi

work=$(mktemp -d)
OUT_DIR=${OUT_DIR:-target/fuzz}
mkdir -p "$OUT_DIR"
OUT_DIR=$(cd "$OUT_DIR" && pwd)
VENV=$(cd "$VENV" && pwd)
# schemathesis keeps a cache (.schemathesis/) in its working directory: run it in $work.
st() { (cd "$work" && "$VENV/bin/schemathesis" "$@"); }
pid=
cleanup() {
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then kill -TERM "$pid"; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
. tests/lib/serve.sh
start_shyway "$work" --config "$CONFIG" || exit 1
echo "service: $base ($CONFIG)"

# Static files and the page are not API: they are served by tower-http's ServeDir.
common=(--max-examples "$MAX_EXAMPLES" --workers 2 --request-timeout 60
        --exclude-path-regex '^/(static/.*|index\.html)?$'
        --suppress-health-check too_slow,filter_too_much
        # The coverage phase of schemathesis 4.32 crashes on this document (KeyError inside
        # schemathesis); examples, fuzzing and stateful phases run.
        --phases examples,fuzzing,stateful
        --no-color)
t0=$(date +%s)
status=0
st run "$base/openapi.json" "${common[@]}" \
  --checks not_a_server_error --report junit --report-dir "$OUT_DIR" \
  >"$OUT_DIR/gate.txt" 2>&1 || status=$?
sed -n '/= SUMMARY =/,$p' "$OUT_DIR/gate.txt"
echo "schemathesis (not_a_server_error): exit $status in $(( $(date +%s) - t0 )) s"
# A 5xx in the server's own log counts too (schemathesis may not have asked twice).
grep -E "panicked" "$work/stderr" && status=1
cp "$work/stderr" "$OUT_DIR/server.log"
if [ "${STRICT:-0}" = 1 ] || [ "${ALL_CHECKS:-1}" = 1 ]; then
  t0=$(date +%s)
  strict=0
  st run "$base/openapi.json" "${common[@]}" --checks all \
    >"$OUT_DIR/all.txt" 2>&1 || strict=$?
  echo "== all checks, informational (exit $strict in $(( $(date +%s) - t0 )) s; details in $OUT_DIR/all.txt):"
  sed -n '/= SUMMARY =/,$p' "$OUT_DIR/all.txt"
  [ "${STRICT:-0}" = 1 ] && [ "$strict" != 0 ] && status=1
fi
if [ "$status" = 0 ]; then echo "fuzz: ok, no server errors"; else echo "fuzz: FAILED"; exit 1; fi
