#!/usr/bin/env python3
# Side by side with Blender 3.4's Cycles: the same view (our framing of our best view), the same
# light (a uniform white world of radiance 1), raw linear images, per model the mean linear
# difference (luminance, over the pixels both cover; inside and on a 3-pixel rim), for the
# models as they are and with every base colour a flat 0.5 and 0 (to tell texture decoding from
# the BSDF, and the specular lobe alone), and white spheres in Cycles (its own furnace).
#   bench/cycles_compare.py [--size N] [--spp N] [--out DIR] [MODEL_NAME...]
# Needs build/vantage, build/bench/bench_render and `blender` (Debian's 3.4, with python3-numpy;
# installed by hand: apt-get install -y blender python3-numpy). Not a test: Blender is large.
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MODELS = {
    "Duck": "gltf-sample-assets/Duck/glTF-Binary/Duck.glb",
    "DamagedHelmet": "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    "CesiumMilkTruck": "gltf-sample-assets/CesiumMilkTruck/glTF-Binary/CesiumMilkTruck.glb",
    "Avocado": "gltf-sample-assets/Avocado/glTF/Avocado.gltf",
}


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def blender(args):
    out = run(["blender", "-b", "--factory-startup", "-P", os.path.join(HERE, "cycles_render.py"), "--"] + args)
    for line in out.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError("blender printed no RESULT")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--out", default="/tmp/vantage-cycles")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("models", nargs="*")
    a = ap.parse_args()
    shared = os.environ.get("VANTAGE_SHARED_MODELS", os.path.join(ROOT, "..", "shared", "models"))
    os.makedirs(a.out, exist_ok=True)
    names = a.models or list(MODELS)
    print("%dx%d, %d spp, path length 8, uniform white world; ours / Cycles mean linear luminance, and mean |ours - Cycles| per channel" % (a.size, a.size, a.spp))
    print("%-16s %-9s %8s %8s %8s %8s %8s %9s" % ("model", "base", "ours", "cycles", "ratio", "inner", "rim", "abs diff"))
    for name in names:
        path = os.path.join(shared, MODELS[name])
        if not os.path.exists(path):
            print("%-16s missing (%s)" % (name, path))
            continue
        views = os.path.join(a.out, name + "-views.json")
        run([os.path.join(a.build, "vantage"), "views", path, "--json", views])
        d = json.load(open(views))["views"][0]["direction"]
        for base in (None, 0.5, 0.0):
            tag = "texture" if base is None else "flat %.1f" % base
            prefix = os.path.join(a.out, name + ("" if base is None else "-base%g" % base))
            extra = [] if base is None else ["--base", str(base)]
            run([os.path.join(a.build, "bench", "bench_render"), "--cycles-side", path, "%g,%g,%g" % tuple(d), str(a.size), str(a.spp), prefix] + extra)
            r = blender([path, prefix] + extra)
            print("%-16s %-9s %8.4f %8.4f %8.4f %8.4f %8.4f %9.4f" % (name, tag, r["all"]["ours"], r["all"]["cycles"], r["all"]["ratio"],
                                                                    r["inner"]["ratio"], r["rim"]["ratio"], r["all"]["mean_abs_diff"]))
            sys.stdout.flush()
    f = blender(["--furnace", os.path.join(a.out, "sphere")])
    print("Cycles' white Principled spheres under a world of 1 (ours: 1 within 1 %, tests/render RenderFurnace):")
    for k, v in f.items():
        print("  %-28s mean %.4f  centre %.4f  (%s)" % (k, v["mean"], v["centre"], v["distribution"]))


if __name__ == "__main__":
    main()
