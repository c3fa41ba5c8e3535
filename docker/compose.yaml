# Scale-out on one host: Redis (the shared queue), three Vantage replicas, nginx in front on
# port 8080.   docker compose -f docker/compose.yaml up --build
# One replica without Redis: `docker run -p 8080:8080 vantage` (the image's default is the
# in-process queue).
x-vantage: &vantage
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    VANTAGE_QUEUE_BACKEND: redis
    VANTAGE_QUEUE_REDIS_URL: redis://redis:6379
    VANTAGE_QUEUE_MAX_QUEUED: "64"
    VANTAGE_LOG_JSON: "true"
    # nginx, on compose's network: clients are counted by its X-Forwarded-For.
    VANTAGE_SERVER_TRUSTED_PROXIES: "172.16.0.0/12,192.168.0.0/16,10.0.0.0/8"
  depends_on: [redis]
  stop_grace_period: 30s
  healthcheck:
    test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
    interval: 10s
    timeout: 3s
    retries: 3
  restart: unless-stopped

services:
  redis:
    image: redis:7
    command: ["redis-server", "--save", "", "--appendonly", "yes"]
    restart: unless-stopped
  vantage-1: *vantage
  vantage-2: *vantage
  vantage-3: *vantage
  nginx:
    image: nginx:1.22
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    ports:
      - "8080:8080"
    depends_on: [vantage-1, vantage-2, vantage-3]
    restart: unless-stopped
