#!/usr/bin/env python3
"""Async-job throughput of 1, 2 and 3 `vantage serve` replicas sharing one redis-server on this
machine: JOBS distinct jobs submitted round-robin to the replicas, polled until done. Prints jobs/s,
per-job latency (submit → done), time queued (submit → running) and the queue's own overhead per
job (latency minus the worker's run time as the replica reports it).
bench/scaleout_bench.py [VANTAGE_BINARY] [MODEL] [JOBS]"""
import json, os, socket, statistics, subprocess, sys, tempfile, time, urllib.request

vantage = sys.argv[1] if len(sys.argv) > 1 else "build/vantage"
model = sys.argv[2] if len(sys.argv) > 2 else "../shared/models/gltf-sample-assets/Duck/glTF-Binary/Duck.glb"
jobs = int(sys.argv[3]) if len(sys.argv) > 3 else 12
ctype = "model/obj" if model.endswith(".obj") else "model/gltf-binary"
body = open(model, "rb").read()

def free_port():
    s = socket.socket(); s.bind(("127.0.0.1", 0)); p = s.getsockname()[1]; s.close(); return p

def wait_port(port, timeout=10):
    end = time.time() + timeout
    while time.time() < end:
        try: socket.create_connection(("127.0.0.1", port), 0.2).close(); return True
        except OSError: time.sleep(0.05)
    return False

def http(method, url, data=None):
    req = urllib.request.Request(url, data=data, method=method, headers={"Content-Type": ctype} if data else {})
    with urllib.request.urlopen(req, timeout=120) as r: return json.loads(r.read())

work = tempfile.mkdtemp()
print(f"{os.cpu_count()} cores; model {os.path.basename(model)}; {jobs} distinct jobs, 256² × 2 views each")
for replicas in (1, 2, 3):
    rport = free_port()
    procs = [subprocess.Popen(["redis-server", "--port", str(rport), "--bind", "127.0.0.1", "--save", "", "--appendonly", "no"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    wait_port(rport)
    ports = []
    for i in range(replicas):
        port = free_port()
        procs.append(subprocess.Popen([vantage, "serve", "--host", "127.0.0.1", "--port", str(port), "--queue.backend", "redis",
                                       "--queue.redis_url", f"redis://127.0.0.1:{rport}", "--queue.max_queued", "1000",
                                       "--cache.max_bytes", "0", "--log.level", "warn"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        wait_port(port); ports.append(port)
    start = time.time()
    submitted, running, done, ids = {}, {}, {}, []
    for k in range(jobs):
        port = ports[k % replicas]
        j = http("POST", f"http://127.0.0.1:{port}/v1/jobs?size=256&views=2&min_elevation={-10 - 0.001 * k:.3f}", body)
        ids.append(j["id"]); submitted[j["id"]] = time.time()
    runs = {}
    while len(done) < jobs:
        for i, jid in enumerate(ids):
            if jid in done: continue
            st = http("GET", f"http://127.0.0.1:{ports[i % replicas]}/v1/jobs/{jid}")
            now = time.time()
            if st["status"] == "running" and jid not in running: running[jid] = now
            if st["status"] in ("done", "failed", "cancelled"):
                done[jid] = now
                running.setdefault(jid, now)
                if st["status"] == "done": runs[jid] = st["result"]["timings_ms"]["total"] / 1000
        time.sleep(0.02)
    wall = time.time() - start
    latency = [done[j] - submitted[j] for j in ids]
    queued = [running[j] - submitted[j] for j in ids]
    overhead = [done[j] - submitted[j] - runs[j] - (running[j] - submitted[j]) for j in ids if j in runs]
    print(f"{replicas} replica(s): {jobs / wall:.2f} jobs/s; latency mean {statistics.mean(latency):.1f} s (p50 {statistics.median(latency):.1f}); "
          f"queued mean {statistics.mean(queued):.1f} s; run time mean {statistics.mean(runs.values()):.2f} s; "
          f"queue overhead per job {1000 * statistics.mean(overhead):.0f} ms (poll interval 20 ms included)")
    for p in procs: p.terminate()
    for p in procs: p.wait()
