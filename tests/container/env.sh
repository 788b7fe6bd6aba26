# Sourced by the container scripts: a podman that works on this kind of machine
# (no Docker daemon, no registry; see ../shared/specs/testing-here.md).
# Storage lives under $SHYWAY_PODMAN_DIR (default /var/tmp/shyway-podman), passed on the
# command line because a storage.conf makes every podman call wait 20 s.
SHYWAY_PODMAN_DIR=${SHYWAY_PODMAN_DIR:-/var/tmp/shyway-podman}
mkdir -p "$SHYWAY_PODMAN_DIR"
export CONTAINERS_CONF="$SHYWAY_PODMAN_DIR/containers.conf"
if [ ! -f "$CONTAINERS_CONF" ]; then
  cat > "$CONTAINERS_CONF" <<'CONF'
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]

[engine]
runtime = "runc"
CONF
fi
pm() {
  podman --root "$SHYWAY_PODMAN_DIR/root" --runroot "$SHYWAY_PODMAN_DIR/runroot" "$@"
}
