#!/usr/bin/env python3
"""Start-up cost of `vantage thumbnail`: the process's wall time minus the pipeline's own
timings_ms.total (dynamic loading, TBB and Embree set-up, exit), and the load stage, for one or
more builds run in turn (A B A B ...) so that a drifting machine affects them alike.

    bench/startup_overhead.py MODEL SIZE RUNS VANTAGE [VANTAGE ...]
    bench/startup_overhead.py ../shared/models/gltf-sample-assets/Duck/glTF-Binary/Duck.glb 256 7 \\
        build/vantage /path/to/baseline/vantage

Prints medians (and the overhead's min and max) per build; one warm-up run each is not counted.
`vantage config` alone: /usr/bin/time -f %e build/vantage config."""
import json, os, statistics, subprocess, sys, tempfile, time

model, size, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
builds = sys.argv[4:]
results = {b: [] for b in builds}
for i in range(runs + 1):
    for b in builds:
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([b, "thumbnail", model, "-o", out, "--size", size, "--views", "1"], check=True,
                           stdout=subprocess.DEVNULL)
            wall = (time.perf_counter() - start) * 1000
            with open(os.path.join(out, "result.json")) as f:
                t = json.load(f)["timings_ms"]
        if i > 0:
            results[b].append((wall, t["total"], t["load"]))
for b in builds:
    r = results[b]
    over = [w - t for w, t, _ in r]
    print("%s: %d runs, median wall %.0f ms, timings_ms.total %.0f ms, wall - total %.0f ms (min %.0f, max %.0f), load %.0f ms"
          % (b, len(r), statistics.median(w for w, _, _ in r), statistics.median(t for _, t, _ in r),
             statistics.median(over), min(over), max(over), statistics.median(l for _, _, l in r)))
