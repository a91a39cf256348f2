# Renders the README's screenshot headless: a cloth that `pdeanim simulate` makes,
# encoded, imported with the add-on (live, through the C API) and shown at three times
# of its animation side by side, Cycles on the CPU.
#   blender -b --factory-startup --python blender/render_screenshot.py -- --cli build/bin/pdeanim \
#           --lib build/lib/libpdeanim.so --work /tmp/shot --out blender/screenshot.png
import argparse
import os
import subprocess
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
argv = sys.argv[sys.argv.index("--") + 1:]
ap = argparse.ArgumentParser()
for k in ("--cli", "--lib", "--work", "--out"):
    ap.add_argument(k, required=True)
a = ap.parse_args(argv)
os.environ["PDEANIM_LIB"] = os.path.abspath(a.lib)
os.makedirs(a.work, exist_ok=True)
subprocess.run([a.cli, "simulate", "--scene", "cloth", "--resolution", "24", "--frames", "90", "--out-dir", a.work],
               check=True, capture_output=True)
f = a.work + "/cloth.pdeanim"
subprocess.run([a.cli, "encode", "--mesh", a.work + "/mesh.obj", "--cache", a.work + "/anim.pc2", "-o", f, "--quiet",
                "--up", "y"], check=True)
import pdeanim_blender
pdeanim_blender.register()
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
scene = bpy.context.scene
objs = []
for i in range(3):
    o = pdeanim_blender.import_pdeanim(bpy.context, f, mode="SHAPE_KEYS" if i else "LIVE")
    objs.append(o)
# Three poses: the live object at the current frame, two baked copies driven to later times.
scene.frame_set(1)
d = pdeanim_blender.decoder(f)
lo, hi = [1e30] * 3, [-1e30] * 3
for k in range(d.frames):
    p = d.evaluate(k / d.fps)
    for j in range(0, len(p), 3):
        for c in range(3):
            lo[c], hi[c] = min(lo[c], p[j + c]), max(hi[c], p[j + c])
size = max(h - l for h, l in zip(hi, lo))
for i, o in enumerate(objs):
    # The cloth scene is Y-up: turned Z-up, scaled to 1.4 units, side by side.
    o.rotation_euler = (1.5708, 0, 0)
    s = 1.4 / size
    o.scale = (s, s, s)
    cx, cy, cz = [(h + l) / 2 for h, l in zip(hi, lo)]
    o.location = (i * 1.6 - 1.6 - s * cx, s * cz, 0.7 - s * cy)
    if i:
        o.data.shape_keys.animation_data_clear()
        k = int((d.frames - 1) * i / 2)
        for j, kb in enumerate(o.data.shape_keys.key_blocks):
            kb.value = 1.0 if j == k and j > 0 else 0.0
    mat = bpy.data.materials.new("cloth%d" % i)
    mat.diffuse_color = (0.8, 0.35 + 0.2 * i, 0.2, 1)
    mat.use_nodes = True
    mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = mat.diffuse_color
    o.data.materials.append(mat)
    for p in o.data.polygons:
        p.use_smooth = True
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
cam.location = (0, -6.5, 1.6)
cam.rotation_euler = (1.42, 0, 0)
scene.camera = cam
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 4
sun.rotation_euler = (0.7, 0.2, 0.5)
scene.collection.objects.link(sun)
scene.world = bpy.data.worlds.new("w")
scene.world.color = (0.9, 0.92, 0.95)
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 16
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
scene.render.resolution_x, scene.render.resolution_y = 960, 360
scene.render.film_transparent = False
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = os.path.abspath(a.out)
bpy.ops.render.render(write_still=True)
print("wrote", a.out)
