# Routing and simulation are CPU-bound; scale on CPU. Replicas are stateless, so the
# cluster's load balancer (the Service) spreads requests over them.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: shyway
  labels:
    app.kubernetes.io/name: shyway
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: shyway
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
