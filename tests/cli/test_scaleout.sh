#!/usr/bin/env bash
# Scale-out with processes: a redis-server and `vantage serve` replicas sharing its queue on
# loopback ports. A job whose replica is SIGKILLed mid-run is finished by another; nginx
# round-robins synchronous thumbnails over two replicas. Skips without redis-server or nginx.
# test_scaleout.sh VANTAGE_BINARY [SHARED_MODELS_DIR]
set -u
vantage=$1
models=${2:-}
if ! command -v redis-server > /dev/null; then echo "redis-server is not installed: skipped"; exit 0; fi
work=$(mktemp -d)
chmod 755 "$work"
pids=()
nginx_pid=
cleanup() {
  if [ -n "$nginx_pid" ]; then
    # Stop nginx before anything is SIGKILLed: a master killed outright leaves its worker
    # running, and a worker holding this script's output kept ctest waiting (27 minutes, once).
    nginx -p "$work/nginx" -c "$work/nginx/nginx.conf" -s stop 2>/dev/null
    for _ in $(seq 50); do kill -0 "$nginx_pid" 2>/dev/null || break; sleep 0.1; done
    pkill -9 -P "$nginx_pid" 2>/dev/null
  fi
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
source "$(dirname "$0")/check.sh"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'; }
start_replica() {  # start_replica NAME: sets $pid and $port
  "$vantage" serve --host 127.0.0.1 --port 0 --queue.backend redis --queue.redis_url "redis://127.0.0.1:$redis_port" \
    --queue.visibility_timeout_s 2 --roi.max_vertices 600 --cache.max_bytes 0 > "$work/$1.log" 2>&1 &
  pid=$!
  pids+=("$pid")
  port=
  for _ in $(seq 100); do
    port=$(grep -o 'listening on 127.0.0.1:[0-9]*' "$work/$1.log" | head -1 | sed 's/.*://')
    [ -n "$port" ] && return
    sleep 0.1
  done
}
status_of() { curl -s "http://127.0.0.1:$1/v1/jobs/$2" | python3 -c 'import json,sys; print(json.load(sys.stdin).get("status",""))' 2>/dev/null; }

redis_port=$(free_port)
redis-server --port "$redis_port" --bind 127.0.0.1 --save "" --appendonly no --loglevel warning > "$work/redis.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do (echo > "/dev/tcp/127.0.0.1/$redis_port") 2>/dev/null && break; sleep 0.1; done

model=$work/sphere.obj
python3 - "$model" <<'PY'
import math, sys
n = 40
with open(sys.argv[1], "w") as f:
    for i in range(n + 1):
        for j in range(n):
            t, p = math.pi * i / n, 2 * math.pi * j / n
            f.write(f"v {math.sin(t)*math.cos(p)} {math.cos(t)} {math.sin(t)*math.sin(p)}\n")
    for i in range(n):
        for j in range(n):
            a, b = i * n + j + 1, i * n + (j + 1) % n + 1
            c, d = a + n, b + n
            f.write(f"f {a} {c} {d}\nf {a} {d} {b}\n")
PY

start_replica a; a_pid=$pid; a_port=$port
check "replica A starts" test -n "$a_port"
id=$(curl -s -X POST -H 'Content-Type: model/obj' --data-binary "@$model" "http://127.0.0.1:$a_port/v1/jobs?size=384&spp=256&views=2" \
     | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
check "job accepted by A" test -n "$id"
for _ in $(seq 100); do [ "$(status_of "$a_port" "$id")" = running ] && break; sleep 0.05; done
check "A runs it" test "$(status_of "$a_port" "$id")" = running
start_replica b; b_pid=$pid; b_port=$port
check "replica B starts" test -n "$b_port"
kill -9 "$a_pid"
final=
for _ in $(seq 600); do
  final=$(status_of "$b_port" "$id")
  [ "$final" = done ] || [ "$final" = failed ] && break
  sleep 0.1
done
check "the job A held is finished by B after the visibility timeout" test "$final" = done
views=$(curl -s "http://127.0.0.1:$b_port/v1/jobs/$id" | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["result"]["views"]))')
check "its result is complete" test "$views" -ge 1

if command -v nginx > /dev/null; then
  start_replica c; c_port=$port
  lb_port=$(free_port)
  mkdir -p "$work/nginx"
  cat > "$work/nginx/nginx.conf" <<CONF
worker_processes 1;
user root;
error_log $work/nginx/error.log;
pid $work/nginx/nginx.pid;
events { worker_connections 64; }
http {
  access_log $work/nginx/access.log;
  client_body_temp_path $work/nginx/body;
  proxy_temp_path $work/nginx/proxy;
  fastcgi_temp_path $work/nginx/fastcgi;
  uwsgi_temp_path $work/nginx/uwsgi;
  scgi_temp_path $work/nginx/scgi;
  client_max_body_size 64m;
  upstream vantage { server 127.0.0.1:$b_port; server 127.0.0.1:$c_port; }
  server {
    listen 127.0.0.1:$lb_port;
    location / { proxy_pass http://vantage; proxy_read_timeout 120s; }
  }
}
CONF
  # Its output goes to files, never to the test's own (which ctest waits on).
  nginx -p "$work/nginx" -c "$work/nginx/nginx.conf" -g 'daemon off;' > "$work/nginx/stdout" 2> "$work/nginx/stderr" < /dev/null &
  nginx_pid=$!
  pids+=("$nginx_pid")
  for _ in $(seq 50); do (echo > "/dev/tcp/127.0.0.1/$lb_port") 2>/dev/null && break; sleep 0.1; done
  ok=0
  for k in 1 2 3 4; do
    code=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H 'Content-Type: model/obj' --data-binary "@$model" \
           "http://127.0.0.1:$lb_port/v1/thumbnails?size=$((32 + k))&views=1")
    [ "$code" = 200 ] && ok=$((ok + 1))
  done
  check "synchronous thumbnails through nginx" test "$ok" -eq 4
  served_b=$(grep -c 'POST /v1/thumbnails' "$work/b.log")
  served_c=$(grep -c 'POST /v1/thumbnails' "$work/c.log")
  check "nginx round-robins over both replicas" test "$served_b" -ge 1 -a "$served_c" -ge 1
else
  echo "nginx is not installed: the load-balancer check skipped"
fi
checks_done
