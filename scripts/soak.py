#!/usr/bin/env python3
"""Soak of a running `vantage serve` (scripts/load --soak starts one): a mix of synchronous,
asynchronous, cancelled, oversized, malformed and trickling clients for SECONDS at CONCURRENCY,
with /healthz probed every 100 ms from a client of its own. Prints answers by kind and status,
lost or mixed-up results (each result is checked against its own request: the image size asked
for and the uploaded file's own SHA-256 in model.files), /healthz p50/p99 latency and failures,
and the server's RSS at start, peak and end.

  scripts/soak.py --port PORT --pid PID [--seconds 600] [--concurrency 32] [--limit BYTES]
"""
import argparse
import collections
import hashlib
import http.client
import json
import random
import socket
import threading
import time

KINDS = [("sync", 40), ("async", 20), ("cancel", 10), ("oversized", 10), ("malformed", 10), ("trickle", 10)]


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def model(rng):
    """A small closed OBJ (an octahedron with jittered vertices): distinct bytes per request."""
    v = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    faces = [(1, 3, 5), (3, 2, 5), (2, 4, 5), (4, 1, 5), (3, 1, 6), (2, 3, 6), (4, 2, 6), (1, 4, 6)]
    lines = ["v %.6f %.6f %.6f" % tuple(c * (1 + 0.3 * rng.random()) for c in p) for p in v]
    lines += ["f %d %d %d" % f for f in faces]
    return ("\n".join(lines) + "\n").encode()


class Soak:
    def __init__(self, args):
        self.args = args
        self.lock = threading.Lock()
        self.answers = collections.Counter()  # (kind, status)
        self.lost = 0  # a request that should have had a result and did not (no answer, or an async job gone)
        self.mixed = 0  # a result that is not its request's
        self.health_ms = []
        self.health_failures = 0
        self.stop = threading.Event()

    def count(self, kind, status):
        with self.lock:
            self.answers[(kind, status)] += 1

    def conn(self, timeout=120):
        return http.client.HTTPConnection("127.0.0.1", self.args.port, timeout=timeout)

    def check(self, result, size, body):
        """True when the result is this request's: its images have the asked size and its file is ours."""
        files = result.get("model", {}).get("files", [])
        ours = hashlib.sha256(body).hexdigest()
        sizes_ok = all(v["image"]["width"] == size and v["image"]["height"] == size for v in result.get("views", []))
        return bool(result.get("views")) and sizes_ok and any(f.get("sha256") == ours for f in files)

    def sync(self, rng):
        body, size = model(rng), rng.randrange(16, 48)
        c = self.conn()
        try:
            c.request("POST", "/v1/thumbnails?size=%d&views=1&spp=2" % size, body, {"Content-Type": "model/obj"})
            r = c.getresponse()
            data = r.read()
            self.count("sync", r.status)
            if r.status == 200 and not self.check(json.loads(data), size, body):
                with self.lock:
                    self.mixed += 1
            elif r.status >= 500 and r.status != 503:
                with self.lock:
                    self.lost += 1
        except (OSError, http.client.HTTPException):
            self.count("sync", "no answer")
            with self.lock:
                self.lost += 1
        finally:
            c.close()

    def async_job(self, rng, cancel=False):
        kind = "cancel" if cancel else "async"
        body, size = model(rng), rng.randrange(16, 48)
        spp = 64 if cancel else 2
        c = self.conn()
        try:
            c.request("POST", "/v1/jobs?size=%d&views=1&spp=%d" % (size, spp), body, {"Content-Type": "model/obj"})
            r = c.getresponse()
            data = r.read()
            self.count(kind, r.status)
            if r.status != 202:
                return
            job = json.loads(data)["id"]
            if cancel:
                time.sleep(rng.random() * 0.5)
                c.request("DELETE", "/v1/jobs/" + job)
                r = c.getresponse()
                r.read()
                self.count("cancel DELETE", r.status)
            deadline = time.time() + 300
            while time.time() < deadline and not self.stop.is_set():
                c.request("GET", "/v1/jobs/" + job)
                r = c.getresponse()
                st = r.read()
                if r.status != 200:
                    self.count(kind + " GET", r.status)
                    with self.lock:
                        self.lost += 1
                    return
                st = json.loads(st)
                if st["status"] in ("done", "failed", "cancelled"):
                    self.count(kind + " final", st["status"])
                    if st["status"] == "done" and not self.check(st["result"], size, body):
                        with self.lock:
                            self.mixed += 1
                    if st["status"] == "failed" or (st["status"] == "cancelled" and not cancel):
                        with self.lock:
                            self.lost += 1
                    return
                time.sleep(0.2)
        except (OSError, http.client.HTTPException):
            self.count(kind, "no answer")
            with self.lock:
                self.lost += 1
        finally:
            c.close()

    def oversized(self, rng):
        s = socket.create_connection(("127.0.0.1", self.args.port), timeout=30)
        try:
            s.sendall(b"POST /v1/thumbnails HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nTransfer-Encoding: chunked\r\n\r\n")
            piece = b"10000\r\n" + b"0" * 65536 + b"\r\n"
            sent = 0
            s.setblocking(False)
            while sent < self.args.limit * 4:
                try:
                    if s.recv(1, socket.MSG_PEEK):
                        break
                except BlockingIOError:
                    pass
                try:
                    sent += s.send(piece)
                except BlockingIOError:
                    time.sleep(0.001)
            s.setblocking(True)
            s.settimeout(10)
            head = s.recv(64).split(b"\r\n")[0].decode(errors="replace")
            self.count("oversized", head[9:12] if head.startswith("HTTP/1.1 ") else "no answer")
        except (OSError, ValueError):
            self.count("oversized", "reset")
        finally:
            s.close()

    def malformed(self, rng):
        body = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4096)))
        ctype = rng.choice(["model/obj", "model/gltf-binary", "model/gltf+json"])
        if rng.random() < 0.3:
            body = b"glTF\x02\x00\x00\x00" + body
        c = self.conn()
        try:
            c.request("POST", "/v1/thumbnails?size=16", body, {"Content-Type": ctype})
            r = c.getresponse()
            r.read()
            self.count("malformed", r.status)
        except (OSError, http.client.HTTPException):
            self.count("malformed", "no answer")
        finally:
            c.close()

    def trickle(self, rng):
        s = socket.create_connection(("127.0.0.1", self.args.port), timeout=30)
        try:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: ")
            end = time.time() + 30
            s.setblocking(False)
            while time.time() < end:
                try:
                    if s.recv(1, socket.MSG_PEEK):
                        break
                except BlockingIOError:
                    pass
                s.send(b"a")
                time.sleep(0.5)
            s.setblocking(True)
            s.settimeout(5)
            head = s.recv(64).split(b"\r\n")[0].decode(errors="replace")
            self.count("trickle", head[9:12] if head.startswith("HTTP/1.1 ") else "closed")
        except OSError:
            self.count("trickle", "reset")
        finally:
            s.close()

    def client(self, index):
        rng = random.Random(index)
        kinds, weights = zip(*KINDS)
        while not self.stop.is_set():
            kind = rng.choices(kinds, weights)[0]
            if kind == "sync":
                self.sync(rng)
            elif kind == "async":
                self.async_job(rng)
            elif kind == "cancel":
                self.async_job(rng, cancel=True)
            elif kind == "oversized":
                self.oversized(rng)
            elif kind == "malformed":
                self.malformed(rng)
            else:
                self.trickle(rng)

    def health(self):
        while not self.stop.is_set():
            t = time.time()
            c = self.conn(timeout=5)
            try:
                c.request("GET", "/healthz")
                r = c.getresponse()
                r.read()
                if r.status == 200:
                    with self.lock:
                        self.health_ms.append((time.time() - t) * 1e3)
                else:
                    self.health_failures += 1
            except (OSError, http.client.HTTPException):
                self.health_failures += 1
            finally:
                c.close()
            time.sleep(0.1)

    def run(self):
        rss_start = rss_kib(self.args.pid)
        rss_peak = rss_start
        threads = [threading.Thread(target=self.client, args=(i,), daemon=True) for i in range(self.args.concurrency)]
        threads.append(threading.Thread(target=self.health, daemon=True))
        for t in threads:
            t.start()
        end = time.time() + self.args.seconds
        while time.time() < end:
            time.sleep(1)
            rss_peak = max(rss_peak, rss_kib(self.args.pid))
        self.stop.set()
        for t in threads:
            t.join(timeout=330)
        time.sleep(2)
        rss_end = rss_kib(self.args.pid)
        print("soak: %d s at concurrency %d" % (self.args.seconds, self.args.concurrency))
        print("answers by kind and status:")
        for (kind, status), n in sorted(self.answers.items(), key=lambda kv: (kv[0][0], str(kv[0][1]))):
            print("  %-16s %-10s %6d" % (kind, status, n))
        print("lost results: %d   mixed-up results: %d" % (self.lost, self.mixed))
        h = sorted(self.health_ms)
        if h:
            print("/healthz: %d answered, %d failed, p50 %.1f ms, p99 %.1f ms, max %.1f ms" %
                  (len(h), self.health_failures, h[len(h) // 2], h[min(len(h) - 1, int(len(h) * 0.99))], h[-1]))
        print("server RSS: start %.0f MiB, peak %.0f MiB, end %.0f MiB" % (rss_start / 1024, rss_peak / 1024, rss_end / 1024))
        return 0 if self.lost == 0 and self.mixed == 0 else 1


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--pid", type=int, required=True)
    p.add_argument("--seconds", type=int, default=600)
    p.add_argument("--concurrency", type=int, default=32)
    p.add_argument("--limit", type=int, default=1 << 20, help="the server's limits.max_upload_bytes")
    raise SystemExit(Soak(p.parse_args()).run())


if __name__ == "__main__":
    main()
