# Stateless replicas: each loads the city's graphs at start-up (Milan: about 2.5 s) and
# answers every request from memory, so any replica can serve any request.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: shyway
  labels:
    app.kubernetes.io/name: shyway
spec:
  replicas: 2
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: shyway
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: shyway
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      # SIGTERM drains in-flight requests (request_timeout_s = 30) before the pod goes.
      terminationGracePeriodSeconds: 40
      containers:
        - name: shyway
          image: shyway:latest          # push docker/Dockerfile's image to your registry
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          env:
            - name: SHYWAY_CONFIG
              value: /etc/shyway/shyway.toml
            - name: SHYWAY_LISTEN
              value: 0.0.0.0:8080
            - name: SHYWAY_JSON_LOGS
              value: "true"
            - name: RUST_LOG
              value: info
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # Measured on Milan (tests/load/bounded.py): 207 MB resident after start-up; under
          # 80 clients asking distinct cold boxes it peaks at 425 MB and stays there idle, the
          # caches being full (betweenness bounded by routing.bc_cache_mb = 192 MiB, tiles by
          # tile_cache_mb = 32 MiB). Limit = start-up + both caches + headroom. Memory grows
          # with the map: measure a region with `shyway import --map FILE` (prints peak
          # memory), see README "Deploying".
          resources:
            requests:
              cpu: 500m
              memory: 448Mi
            limits:
              memory: 768Mi
          # Start-up builds the graphs; give big regions time before liveness counts.
          startupProbe:
            httpGet: {path: /health, port: http}
            periodSeconds: 2
            failureThreshold: 90
          readinessProbe:
            httpGet: {path: /health, port: http}
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            httpGet: {path: /health, port: http}
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Let the Service's endpoints drop this pod before SIGTERM stops new connections.
            preStop:
              exec:
                command: ["/bin/sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/shyway
              readOnly: true
            # Another city's map, e.g. from a read-only volume filled by a job:
            # - name: map
            #   mountPath: /data
            #   readOnly: true
      volumes:
        - name: config
          configMap:
            name: shyway-config
        # - name: map
        #   persistentVolumeClaim:
        #     claimName: shyway-maps
        #     readOnly: true
