# One Vantage replica on port 8080: docker compose -f docker/compose.yaml up --build
services:
  vantage:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    environment:
      VANTAGE_QUEUE_MAX_QUEUED: "16"
      VANTAGE_LOG_JSON: "true"
    stop_grace_period: 30s
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped
