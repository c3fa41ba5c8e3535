# Scales on CPU: a replica at work uses all its cores, so CPU tracks load well.
# Scaling on queue depth is better still: export vantage_cluster_queue_depth (every replica
# reports the cluster-wide value) through the Prometheus adapter as an External metric and
# target, e.g., 2 waiting jobs per replica; the queue, not the CPU, says when work is waiting.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: vantage
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: vantage}
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
