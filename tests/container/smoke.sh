#!/usr/bin/env bash
# Builds docker/Dockerfile with podman (no Docker daemon or registry needed), runs the image,
# checks /health (and /route when the service has it), the HEALTHCHECK, the non-root user,
# then SIGTERM and a clean stop. Prints image size, build time and start-to-health time.
#   bash tests/container/smoke.sh            # SKIP_BUILD=1 reuses the existing image
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/container/env.sh

IMAGE=${IMAGE:-localhost/shyway:smoke}
NAME=shyway-smoke-$$
# A free loopback port unless PORT is given.
PORT=${PORT:-$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}
CA=/etc/ssl/certs/ca-certificates.crt
# The build context: the checkout (CONTEXT=DIR builds another tree, e.g. a `git archive` snapshot).
CONTEXT=${CONTEXT:-$PWD}
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }
secs() { printf '%d.%02d' $(( $1 / 1000 )) $(( $1 % 1000 / 10 )); }

bash tests/container/base-images.sh

if [ "${SKIP_BUILD:-0}" != 1 ]; then
  t0=$(now_ms)
  # --format docker keeps HEALTHCHECK (the OCI format has no field for it).
  pm build --pull=never --format docker -q \
    -v "$CA:$CA:ro" \
    -f "$PWD/docker/Dockerfile" -t "$IMAGE" "$CONTEXT" >/dev/null
  echo "image build: $(secs $(( $(now_ms) - t0 ))) s"
fi
size=$(pm image inspect --format '{{.Size}}' "$IMAGE")
echo "image size: $(( size / 1000000 )) MB ($IMAGE)"

cleanup() { pm rm -f "$NAME" >/dev/null 2>&1 || true; }
trap cleanup EXIT

t0=$(now_ms)
# --health-interval=disable: no systemd timer here; the check is run by hand below.
pm run -d --init --health-interval=disable --name "$NAME" -p "127.0.0.1:$PORT:8080" "$IMAGE" \
  >/dev/null 2> >(grep -v 'systemd connection' >&2)
base="http://127.0.0.1:$PORT"
ok=0
for _ in $(seq 1 600); do
  if curl -fsS -o /dev/null "$base/health" 2>/dev/null; then ok=1; break; fi
  sleep 0.05
done
if [ "$ok" != 1 ]; then
  echo "FAIL: /health did not answer within 30 s" >&2
  pm logs "$NAME" >&2 || true
  exit 1
fi
echo "container start to /health 200: $(secs $(( $(now_ms) - t0 ))) s"

health=$(curl -fsS "$base/health")
echo "$health" | grep -q '"status":"ok"' || { echo "FAIL: /health body: $health" >&2; exit 1; }
echo "$health" | grep -q '"city":"Milan"' || { echo "FAIL: default city is not Milan: $health" >&2; exit 1; }
echo "/health: ok, city Milan"

uid=$(pm exec "$NAME" id -u)
[ "$uid" != 0 ] || { echo "FAIL: the service runs as root" >&2; exit 1; }
echo "runs as uid $uid"

# The image's own HEALTHCHECK (bash /dev/tcp, no curl in the image).
pm healthcheck run "$NAME" >/dev/null || { echo "FAIL: HEALTHCHECK failed" >&2; exit 1; }
echo "HEALTHCHECK: healthy"

# /route once it exists: two points in central Milan (Duomo -> Castello Sforzesco).
code=$(curl -s -o /tmp/shyway-smoke-route.$$ -w '%{http_code}' \
  "$base/route?from=45.4642,9.1900&to=45.4705,9.1794&profile=type1" || true)
case "$code" in
  200) echo "/route: 200 ($(wc -c </tmp/shyway-smoke-route.$$) bytes)";;
  404) echo "/route: not in this build yet (404), skipped";;
  *) echo "FAIL: /route answered $code: $(head -c 300 /tmp/shyway-smoke-route.$$)" >&2; exit 1;;
esac
rm -f /tmp/shyway-smoke-route.$$

# Memory of the service (for the Kubernetes requests): resident now and peak.
pm exec "$NAME" bash -c 'for f in /proc/[0-9]*/status; do grep -q "^Name:.*shyway" "$f" && grep -E "^Vm(RSS|HWM)" "$f"; done' | tr -s ' \t' ' ' | paste -sd' ' | sed 's/^/shyway memory: /'

# /metrics and /openapi.json once they exist.
for path in /metrics /openapi.json; do
  code=$(curl -s -o /dev/null -w '%{http_code}' "$base$path" || true)
  case "$code" in
    200) echo "$path: 200";;
    404) echo "$path: not in this build yet (404)";;
    *) echo "FAIL: $path answered $code" >&2; exit 1;;
  esac
done

# SIGTERM: the service drains and exits 0 well before podman's SIGKILL.
t0=$(now_ms)
pm kill --signal TERM "$NAME" >/dev/null
rc=$(timeout 20 podman --root "$SHYWAY_PODMAN_DIR/root" --runroot "$SHYWAY_PODMAN_DIR/runroot" wait "$NAME")
stop_ms=$(( $(now_ms) - t0 ))
logs=$(pm logs "$NAME" 2>&1)
if [ "$rc" != 0 ] || ! grep -q "shut down cleanly" <<<"$logs"; then
  echo "FAIL: exit code $rc after SIGTERM; logs:" >&2
  echo "$logs" | tail -20 >&2
  exit 1
fi
echo "SIGTERM: clean stop, exit 0, in $(secs "$stop_ms") s"
echo "container smoke test: ok"
