# syntax=docker/dockerfile:1
# Shyway service image. Build from the repository root:
#   docker build -f docker/Dockerfile -t shyway .
# (podman without a registry: tests/container/smoke.sh.)

# ---- build ------------------------------------------------------------------------------
FROM docker.io/library/rust:1-slim-bookworm AS builder
# The official image sets CARGO_HOME=/usr/local/cargo; Debian's cargo honours it too.
ENV CARGO_HOME=/usr/local/cargo \
    CARGO_TERM_COLOR=never \
    CARGO_NET_RETRY=5
WORKDIR /src
COPY . .
# Registry and target dir are build caches; the binary is copied out of the cache mount.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked -p shyway-server --bin shyway \
 && install -D -m 0755 target/release/shyway /out/shyway

# ---- runtime ----------------------------------------------------------------------------
FROM docker.io/library/debian:bookworm-slim AS runtime
RUN groupadd --gid 10001 shyway \
 && useradd --no-log-init --uid 10001 --gid shyway --home-dir /app --no-create-home \
      --shell /usr/sbin/nologin shyway
# The binary embeds the default city (Milan); config/ holds the configs and the other maps
# so that SHYWAY_CONFIG=/app/config/delhi.toml works too.
COPY --from=builder /out/shyway /usr/local/bin/shyway
COPY --chown=root:root config/ /app/config/
# The browser map, served at / (found relative to the working directory).
COPY --chown=root:root static/ /app/static/
WORKDIR /app
USER 10001:10001
ENV SHYWAY_LISTEN=0.0.0.0:8080 \
    RUST_LOG=info
EXPOSE 8080
# No curl in the image: bash's /dev/tcp asks /health for a 200 on the listening port.
HEALTHCHECK --interval=10s --timeout=3s --start-period=30s --retries=3 \
  CMD ["/bin/bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/${SHYWAY_LISTEN##*:} && printf 'GET /health HTTP/1.0\\r\\nHost: localhost\\r\\n\\r\\n' >&3 && read -r -t 3 _ status _ <&3 && [ \"$status\" = 200 ]"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/shyway"]
CMD ["serve"]
