#!/usr/bin/env bash
# `vantage serve` as a process: it starts on a free port, answers, and on SIGTERM stops
# accepting, lets the running job finish within the grace period, and exits 0.
# test_serve.sh VANTAGE_BINARY [SHARED_MODELS_DIR]
set -u
vantage=$1
models=${2:-}
work=$(mktemp -d)
trap 'kill -9 $pid 2>/dev/null; rm -rf "$work"' EXIT
source "$(dirname "$0")/check.sh"

"$vantage" serve --port 0 --host 127.0.0.1 --roi.max_vertices 600 --shutdown.grace_s 30 --log.json true > "$work/log" 2>&1 &
pid=$!
port=
for _ in $(seq 100); do
  port=$(grep -o 'listening on 127.0.0.1:[0-9]*' "$work/log" | head -1 | sed 's/.*://')
  [ -n "$port" ] && break
  sleep 0.1
done
check "serve logs its port" test -n "$port"
check "log lines are JSON" python3 -c "import json,sys; [json.loads(l) for l in open('$work/log')]"
check "healthz answers" test "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/healthz")" = 200
check "effective config is logged, keys redacted" grep -q 'redacted' "$work/log"

if [ -n "$models" ] && [ -f "$models/common-3d-test-models/cow.obj" ]; then
  id=$(curl -s -X POST -H 'Content-Type: model/obj' --data-binary "@$models/common-3d-test-models/cow.obj" \
       "http://127.0.0.1:$port/v1/jobs?size=256&spp=64&views=1" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
  check "job accepted" test -n "$id"
  sleep 0.2
  kill -TERM $pid
  sleep 0.3
  code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/readyz" || true)
  check "draining: not ready (or already stopped)" test "$code" != 200
else
  echo "shared models absent: drain with a running job skipped"
  kill -TERM $pid
fi
wait $pid
rc=$?
check "exits 0 after SIGTERM" test $rc -eq 0
check "logs that it stopped" grep -q '"stopped"' "$work/log"
if [ -n "${id:-}" ]; then
  check "the running job finished before the exit" bash -c "! grep -q 'cancelled' '$work/log'"
fi
checks_done
