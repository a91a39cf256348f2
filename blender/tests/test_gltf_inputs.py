# glTF written by Blender's own exporter: a 5 x 5 grid with 6 one-hot shape keys keyed
# on frames 1..6 at 24 fps, exported with the default options, with "Selected Objects"
# (two animations: a constant node transform first, then the weights) and with
# "Selected Objects" without NLA strips. `pdeanim encode --gltf` must give an animated
# file for each, and its frames must be Blender's (glTF is Y-up: Blender's (x, y, z)
# is glTF's (x, z, -y)) within the bound.
import json
import math

import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

a = common.parse()
common.addon()
w = a.work
ctx = bpy.context
scene = common.empty_scene(24, 1, 6)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=5, y_subdivisions=5, size=1.0)
grid = ctx.active_object
grid.shape_key_add(name="Basis", from_mix=False)
for k in range(1, 7):
    key = grid.shape_key_add(name="k%d" % k, from_mix=False)
    for i, v in enumerate(grid.data.vertices):
        key.data[i].co = (v.co.x, v.co.y, 0.2 * k * (i % 5) / 4)
for f in range(1, 7):
    for k, key in enumerate(grid.data.shape_keys.key_blocks[1:], start=1):
        key.value = 1.0 if k == f else 0.0
        key.keyframe_insert("value", frame=f)
# Blender's evaluation at each frame, in glTF axes.
ref = []
for f in range(1, 7):
    scene.frame_set(f)
    p = common.mesh_positions(grid, ctx)
    ref.append([(p[i], p[i + 2], -p[i + 1]) for i in range(0, len(p), 3)])
grid.select_set(True)
results = {}
for name, opts in [("all", {}), ("selected", {"use_selection": True}),
                   ("selected_nonla", {"use_selection": True, "export_nla_strips": False})]:
    glb = "%s/%s.glb" % (w, name)
    bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", **opts)
    with open(glb, "rb") as f:
        b = f.read()
    n = int.from_bytes(b[12:16], "little")
    animations = [x.get("name", "") for x in json.loads(b[20:20 + n]).get("animations", [])]
    out = "%s/%s.pdeanim" % (w, name)
    r = common.run(a.cli, "encode", "--gltf", glb, "-o", out, "--max-error", "1e-3", "--json", "-", "--quiet")
    rep = json.loads(r.stdout)
    assert "warning" not in r.stderr, r.stderr
    common.run(a.cli, "decode", out, "-o", out + ".pc2")
    dec, _, _ = common.read_pc2(out + ".pc2")
    assert len(dec) == 6, (name, len(dec))
    moved = max(common.max_distance(dec[f], dec[0]) for f in range(6))
    # The exporter reorders (and may split) vertices: each decoded point must be within
    # the bound of one of Blender's, and each of Blender's within it of a decoded one.
    err = 0.0
    for f in range(6):
        got = [(dec[f][i], dec[f][i + 1], dec[f][i + 2]) for i in range(0, len(dec[f]), 3)]
        near = lambda p, qs: min(math.dist(p, q) for q in qs)
        err = max(err, max(near(p, ref[f]) for p in got), max(near(q, got) for q in ref[f]))
    assert moved > 0.99, (name, moved)  # key 6 (1.2) against key 1 (0.2) at frame 1
    assert err <= rep["bound_abs"], (name, err, rep["bound_abs"])
    results[name] = {"animations": animations, "moved": moved, "max_error": err, "bound": rep["bound_abs"]}
assert len(results["selected"]["animations"]) == 2, results["selected"]
common.report("gltf_inputs", **results)
