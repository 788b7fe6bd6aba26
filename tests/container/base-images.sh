#!/usr/bin/env bash
# Makes the two images docker/Dockerfile starts FROM, without a registry:
#   docker.io/library/debian:bookworm-slim   <- debootstrap --variant=minbase bookworm
#   docker.io/library/rust:1-slim-bookworm   <- that + Debian's rustc-web/cargo-web (Rust >= 1.90)
# Both come from Debian's mirror as apt is configured on this machine. Idempotent: images
# that already exist are kept (FORCE=1 rebuilds).
set -euo pipefail
cd "$(dirname "$0")/../.."
. tests/container/env.sh

RUNTIME_TAG=docker.io/library/debian:bookworm-slim
BUILDER_TAG=docker.io/library/rust:1-slim-bookworm
MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
SECURITY=${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}

have() { pm image exists "$1"; }

if [ "${FORCE:-0}" = 1 ] || ! have localhost/debian:bookworm-min; then
  t0=$(date +%s)
  rootfs=$(mktemp -d /var/tmp/shyway-rootfs.XXXXXX)
  trap 'rm -rf "$rootfs"' EXIT
  debootstrap --variant=minbase bookworm "$rootfs" "$MIRROR" >"$SHYWAY_PODMAN_DIR/debootstrap.log" 2>&1 \
    || { tail -20 "$SHYWAY_PODMAN_DIR/debootstrap.log"; exit 1; }
  cat > "$rootfs/etc/apt/sources.list" <<SRC
deb $MIRROR bookworm main
deb $MIRROR bookworm-updates main
deb $SECURITY bookworm-security main
SRC
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
  tar -C "$rootfs" -c . | pm import -q --change 'CMD ["/bin/bash"]' - localhost/debian:bookworm-min >/dev/null
  rm -rf "$rootfs"; trap - EXIT
  echo "base image localhost/debian:bookworm-min: $(( $(date +%s) - t0 )) s"
fi
pm tag localhost/debian:bookworm-min "$RUNTIME_TAG"

if [ "${FORCE:-0}" = 1 ] || ! have localhost/rust-debian:bookworm; then
  t0=$(date +%s)
  ctx=$(mktemp -d)
  cat > "$ctx/Containerfile" <<'CF'
FROM localhost/debian:bookworm-min
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      rustc-web cargo-web ca-certificates gcc libc6-dev pkg-config \
 && rm -rf /var/lib/apt/lists/*
CF
  pm build --pull=never -q -t localhost/rust-debian:bookworm "$ctx" >/dev/null
  rm -rf "$ctx"
  echo "builder image localhost/rust-debian:bookworm: $(( $(date +%s) - t0 )) s"
fi
pm tag localhost/rust-debian:bookworm "$BUILDER_TAG"

# The workspace needs Rust 1.90 (edition 2024).
ver=$(pm run --rm --pull=never "$BUILDER_TAG" rustc --version)
echo "builder: $ver"
minor=$(echo "$ver" | sed -E 's/^rustc 1\.([0-9]+).*/\1/')
if [ "$minor" -lt 90 ]; then
  echo "builder Rust is older than 1.90: $ver" >&2
  exit 1
fi
