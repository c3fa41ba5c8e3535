# Vantage replicas sharing one Redis queue (deploy Redis separately, e.g. a StatefulSet or a
# managed Redis; its URL goes into VANTAGE_QUEUE_REDIS_URL).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vantage
  labels: {app: vantage}
spec:
  replicas: 3
  selector:
    matchLabels: {app: vantage}
  template:
    metadata:
      labels: {app: vantage}
    spec:
      terminationGracePeriodSeconds: 30   # ≥ shutdown.grace_s: SIGTERM drains the jobs it holds
      containers:
        - name: vantage
          image: vantage:latest
          args: ["--port", "8080"]
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: VANTAGE_QUEUE_BACKEND, value: redis}
            - {name: VANTAGE_QUEUE_REDIS_URL, value: "redis://redis:6379"}
            - {name: VANTAGE_QUEUE_MAX_QUEUED, value: "64"}
            - {name: VANTAGE_LOG_JSON, value: "true"}
          resources:
            requests: {cpu: "2", memory: 1Gi}   # one job uses every core it is given
            limits: {cpu: "2", memory: 4Gi}
          livenessProbe:
            httpGet: {path: /healthz, port: http}
            periodSeconds: 10
          readinessProbe:   # 503 while Redis is away, the cluster queue is full, or draining
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
