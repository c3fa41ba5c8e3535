apiVersion: v1
kind: Service
metadata:
  name: vantage
spec:
  selector: {app: vantage}
  ports:
    - {name: http, port: 80, targetPort: http}
