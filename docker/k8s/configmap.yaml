# The service's config file. No `map` key: the replicas serve the city embedded in the image
# (Milan). For another city, add `map = "/data/city.osm.pbf"` (see deployment.yaml's volume).
apiVersion: v1
kind: ConfigMap
metadata:
  name: shyway-config
  labels:
    app.kubernetes.io/name: shyway
data:
  shyway.toml: |
    city = "Milan"
    snap_max_m = 300
    # Dashboards allowed to call the API from a browser; [] = same origin only, ["*"] = any.
    cors_origins = []

    [limits]
    max_body_bytes = 2_097_152
    request_timeout_s = 30
    max_concurrent_requests = 64
    max_box_side_m = 10000
