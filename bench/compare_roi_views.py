#!/usr/bin/env python3
"""Do two builds choose the same regions of interest and views? (issue 21, roispeed)

Runs `vantage roi --json` and `vantage views --json` of a baseline and a candidate binary on
shared models, drops `timings_ms` (and the views' `prepare_and_roi` timing inside it), and
compares the rest byte for byte. For fields that differ it prints the largest absolute
difference of the per-vertex interest fields, and the views' directions.

  bench/compare_roi_views.py BASELINE CANDIDATE [MODEL ...]   (models relative to ../shared/models)
Exit status 1 when any model differs.
"""
import json
import os
import subprocess
import sys
import tempfile

DEFAULT_MODELS = [
    "gltf-sample-assets/Duck/glTF-Binary/Duck.glb",
    "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    "common-3d-test-models/stanford-bunny.obj",
    "assimp-test-models/2CylinderEngine/2CylinderEngine.glb",
    "odedstein-meshes/armadillo.obj",
    "common-3d-test-models/cow.obj",
    "common-3d-test-models/spot/spot_triangulated.obj",
    "common-3d-test-models/teapot.obj",
    "gltf-sample-assets/BoxTextured/glTF-Binary/BoxTextured.glb",
    "gltf-sample-assets/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb",
    "gltf-sample-assets/Avocado/glTF/Avocado.gltf",
    "libigl-tutorial-data/camelhead.obj",
    "debian-libcgal-demo/elephant-with-holes.obj",
    "assimp-test-models/spider/spider.obj",
    "libigl-tutorial-data/truck.obj",
    "npm-bunny/bunny.obj",
]


def run(binary, command, model, out):
    subprocess.run([binary, command, model, "--json", out], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    with open(out) as f:
        result = json.load(f)
    result.pop("timings_ms", None)
    return result


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    base, cand = sys.argv[1], sys.argv[2]
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "models")
    models = sys.argv[3:] or DEFAULT_MODELS
    differ = 0
    with tempfile.TemporaryDirectory() as tmp:
        for model in models:
            path = os.path.join(root, model)
            if not os.path.exists(path):
                print(f"{model:60s} missing, skipped")
                continue
            line = f"{model:60s}"
            for command in ("roi", "views"):
                a = run(base, command, path, os.path.join(tmp, "a.json"))
                b = run(cand, command, path, os.path.join(tmp, "b.json"))
                if json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True):
                    line += f" {command}: identical"
                    continue
                differ += 1
                if command == "roi":
                    worst = max((max((abs(x - y) for x, y in zip(a[k], b[k])), default=0)
                                 for k in ("interest", "distinctness", "association", "extremity", "appearance")
                                 if k in a and k in b and len(a[k]) == len(b[k])), default=-1)
                    line += f" roi: DIFFERS (max |d| {worst:.3g})"
                else:
                    da = [v["direction"] for v in a.get("views", [])]
                    db = [v["direction"] for v in b.get("views", [])]
                    line += f" views: DIFFERS ({da} vs {db})"
            print(line, flush=True)
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
