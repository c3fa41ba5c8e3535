# Runs inside Blender 3.4 (Debian's `blender`): renders one view of a glTF with Cycles under a
# uniform white world, with the camera that bench_render --cycles-side framed, and compares it
# with our linear EXR. Driven by bench/cycles_compare.py; by hand:
#   blender -b --factory-startup -P bench/cycles_render.py -- MODEL PREFIX [--base V]
#   blender -b --factory-startup -P bench/cycles_render.py -- --furnace OUT_PREFIX
# PREFIX-camera.json and PREFIX-ours.exr come from bench_render; PREFIX-cycles.exr is written.
# Prints one line "RESULT {json}". Not a test: Blender is large and installed by hand.
import json
import math
import sys

import numpy as np

np.bool = bool  # Blender 3.4's glTF importer still uses the alias numpy 1.24 removed

import bpy
from mathutils import Matrix, Vector


def gltf_to_blender(v):
    # the importer turns glTF's +Y up into Blender's +Z up: (x, y, z) -> (x, -z, y)
    return Vector((v[0], -v[2], v[1]))


def set_world(radiance):
    world = bpy.data.worlds.new("uniform")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (radiance, radiance, radiance, 1)
    bg.inputs["Strength"].default_value = 1
    bpy.context.scene.world = world


def set_cycles(size, spp, path_length):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = spp
    c.use_adaptive_sampling = False
    c.use_denoising = False
    # Our path length counts segments from the camera (1 = direct light only); Cycles counts
    # bounces after the first hit (0 = direct light only).
    bounces = max(0, path_length - 1)
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = bounces
    c.sample_clamp_direct = 0
    c.sample_clamp_indirect = 0  # Cycles clamps indirect light at 10 by default; we do not
    c.blur_glossy = 0
    c.pixel_filter_type = "BOX"  # ours: a uniform jitter over the pixel
    c.filter_width = 1.0
    c.seed = 1
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.render.film_transparent = True
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "32"


def set_camera(cam_json):
    eye, target, up = (gltf_to_blender(cam_json[k]) for k in ("eye", "target", "up"))
    forward = (target - eye).normalized()
    right = forward.cross(up).normalized()
    true_up = right.cross(forward)
    rot = Matrix((right, true_up, -forward)).transposed()  # columns: camera X, Y, Z
    data = bpy.data.cameras.new("ours")
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(cam_json["vertical_fov_deg"])
    dist = (target - eye).length
    data.clip_start, data.clip_end = dist * 1e-4, dist * 1e3
    cam = bpy.data.objects.new("ours", data)
    cam.matrix_world = Matrix.Translation(eye) @ rot.to_4x4()
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam


def principled_nodes():
    for m in bpy.data.materials:
        if m.use_nodes:
            for n in m.node_tree.nodes:
                if n.type == "BSDF_PRINCIPLED":
                    yield m, n


def make_flat(v):
    # every base colour a flat v, as bench_render --base does: texture and vertex colour unlinked
    for m, n in principled_nodes():
        inp = n.inputs["Base Color"]
        for link in list(inp.links):
            m.node_tree.links.remove(link)
        inp.default_value = (v, v, v, 1)


def render_to(path):
    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def load_rgba(path):
    img = bpy.data.images.load(path)
    img.colorspace_settings.name = "Non-Color"  # the numbers as stored (EXR: linear)
    px = np.array(img.pixels[:], dtype=np.float64).reshape(img.size[1], img.size[0], 4)
    return px


def erode(mask, r):
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


def compare(ours, cycles):
    mask = (ours[..., 3] > 0.999) & (cycles[..., 3] > 0.999)
    inner = erode(mask, 3)
    rim = mask & ~inner
    lum = np.array([0.2126, 0.7152, 0.0722])
    out = {"pixels": int(mask.sum()), "coverage_ours": float((ours[..., 3] > 0.5).mean()), "coverage_cycles": float((cycles[..., 3] > 0.5).mean())}
    for name, m in (("all", mask), ("inner", inner), ("rim", rim)):
        if m.sum() == 0:
            continue
        o, c = ours[m][:, :3], cycles[m][:, :3]
        out[name] = {"ours": (o @ lum).mean(), "cycles": (c @ lum).mean(),
                     "ratio": (o @ lum).mean() / max((c @ lum).mean(), 1e-12),
                     "mean_abs_diff": float(np.abs(o - c).mean()),
                     "ratio_rgb": list(o.mean(0) / np.maximum(c.mean(0), 1e-12))}
    return out


def furnace(prefix):
    # White Principled spheres under a world of 1: what Cycles' own model reflects (ours is 1
    # within 1 %, tests/render's furnace tests).
    results = {}
    set_cycles(64, 256, 64)
    set_world(1.0)
    for metallic, roughness in ((0, 1), (0, 0.5), (0, 0.05), (1, 1), (1, 0.3), (1, 0.05)):
        for o in list(bpy.data.objects):
            bpy.data.objects.remove(o)
        bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=1)
        bpy.ops.object.shade_smooth()
        mat = bpy.data.materials.new("white")
        mat.use_nodes = True
        n = mat.node_tree.nodes["Principled BSDF"]
        n.inputs["Base Color"].default_value = (1, 1, 1, 1)
        n.inputs["Metallic"].default_value = metallic
        n.inputs["Roughness"].default_value = roughness
        bpy.context.active_object.data.materials.append(mat)
        set_camera({"eye": [0, 0, 4.2], "target": [0, 0, 0], "up": [0, 1, 0], "vertical_fov_deg": 30})
        path = "%s-furnace-m%g-r%g.exr" % (prefix, metallic, roughness)
        render_to(path)
        px = load_rgba(path)
        inner = erode(px[..., 3] > 0.999, 2)
        results["metallic %g roughness %g" % (metallic, roughness)] = {
            "mean": float(px[inner][:, :3].mean()), "centre": float(px[px.shape[0] // 2, px.shape[1] // 2, :3].mean()),
            "distribution": n.distribution, "subsurface_method": n.subsurface_method}
    return results


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if args[0] == "--furnace":
        print("RESULT " + json.dumps(furnace(args[1])))
        return
    model, prefix = args[0], args[1]
    cam = json.load(open(prefix + "-camera.json"))
    bpy.ops.import_scene.gltf(filepath=model)
    if "--base" in args:
        make_flat(float(args[args.index("--base") + 1]))
    set_world(1.0)
    set_cycles(cam["size"], cam["spp"], cam["path_length"])
    set_camera(cam)
    distributions = sorted({n.distribution for _, n in principled_nodes()})
    render_to(prefix + "-cycles.exr")
    result = compare(load_rgba(prefix + "-ours.exr"), load_rgba(prefix + "-cycles.exr"))
    result["principled_distribution"] = distributions
    print("RESULT " + json.dumps(result))


main()
