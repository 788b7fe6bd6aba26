# Runs Shyway with a mounted config and map (here Delhi's sample; put another city's
# .osm.pbf and .toml into ./data and point SHYWAY_CONFIG at it).
#   docker compose -f docker/compose.yaml up --build      (or: podman-compose ...)
#   curl -s localhost:8080/health
services:
  shyway:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: shyway:latest
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      SHYWAY_CONFIG: /data/delhi.toml
      SHYWAY_JSON_LOGS: "true"
      RUST_LOG: info
    volumes:
      # The config names its map relative to itself: /data/delhi_hauz_khas.osm.pbf.
      - ../config/delhi.toml:/data/delhi.toml:ro
      - ../config/delhi_hauz_khas.osm.pbf:/data/delhi_hauz_khas.osm.pbf:ro
      # Or another map without a config:  SHYWAY_MAP: /data/city.osm.pbf
    init: true
    read_only: true
    security_opt:
      - no-new-privileges:true
    cap_drop: [ALL]
    restart: unless-stopped
    stop_grace_period: 30s
    deploy:
      resources:
        limits:
          # Start-up (about 200 MB on Milan) + the caches' budgets (192 + 32 MiB) + headroom;
          # measured peak under a flood of cold boxes: 425 MB (tests/load/bounded.py).
          memory: 768M
