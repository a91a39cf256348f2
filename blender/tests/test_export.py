# Export: a baked cloth simulation and an armature animation, exported by the add-on
# (evaluated mesh over the scene's range at the scene's fps, through the CLI), decode
# within the file's bound of Blender's own evaluation of every frame.
import json
import math

import os
import sys

import bpy
from mathutils import Euler, Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

a = common.parse()
addon = common.addon()
w = a.work
ctx = bpy.context
scene = common.empty_scene(24, 1, 12)


def check(obj, name, world=True, cache="PC2"):
    """Exports obj, decodes the file and compares every frame with Blender's evaluation."""
    out = "%s/%s.pdeanim" % (w, name)
    rep = addon.export_pdeanim(ctx, obj, out, max_error=1e-3, world=world, cache=cache)
    common.run(a.cli, "decode", out, "-o", out + ".pc2")
    dec, _, _ = common.read_pc2(out + ".pc2")
    # Blender's own evaluation, frame by frame (not the add-on's code): the evaluated
    # mesh, times the evaluated object's world matrix with mathutils.
    ref = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        p = common.mesh_positions(obj, ctx)
        if world:
            m = obj.evaluated_get(ctx.evaluated_depsgraph_get()).matrix_world
            q = [m @ Vector(p[i:i + 3]) for i in range(0, len(p), 3)]
            p = [c for v in q for c in v]
        ref.append(p)
    assert len(dec) == len(ref) == scene.frame_end - scene.frame_start + 1, (len(dec), len(ref))
    err = max(common.max_distance(dec[f], ref[f]) for f in range(len(ref)))
    moved = max(common.max_distance(ref[f], ref[0]) for f in range(len(ref)))
    assert err <= rep["bound_abs"], (name, err, rep["bound_abs"])
    assert moved > 20 * rep["bound_abs"], (name, moved)
    info = json.loads(common.run(a.cli, "info", out, "--json").stdout)
    assert info["header"]["fps"] == 24.0, info["header"]  # the scene's fps
    assert info["metadata"]["up"] == "z", info["metadata"]  # Blender is Z-up
    common.report(name, max_error=err, bound=rep["bound_abs"], moved=moved, frames=len(ref),
                  vertices=len(ref[0]) // 3, bytes=rep.get("bytes", 0), fps=info["header"]["fps"])
    return rep


# A cloth: an 8 x 8 grid pinned at two corners, falling, baked for frames 1..12.
bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=1.0, location=(0, 0, 1))
cloth = ctx.active_object
pins = cloth.vertex_groups.new(name="pins")
xs = [v.co.x for v in cloth.data.vertices]
ys = [v.co.y for v in cloth.data.vertices]
pins.add([i for i, v in enumerate(cloth.data.vertices) if v.co.x == max(xs) and v.co.y in (min(ys), max(ys))], 1.0, "REPLACE")
mod = cloth.modifiers.new("Cloth", "CLOTH")
mod.settings.quality = 3
mod.settings.vertex_group_mass = "pins"
mod.point_cache.frame_start, mod.point_cache.frame_end = 1, 12
with ctx.temp_override(scene=scene, active_object=cloth, point_cache=mod.point_cache):
    bpy.ops.ptcache.bake(bake=True)
assert mod.point_cache.is_baked
check(cloth, "cloth")
cloth.hide_viewport = cloth.hide_render = True

# An armature-skinned tube: 9 rings x 8 sides along z, two bones, the upper one bending
# 80 degrees between frames 1 and 12 while the armature object moves.
verts, faces = [], []
for r in range(9):
    for s in range(8):
        ang = 2 * math.pi * s / 8
        verts.append((0.2 * math.cos(ang), 0.2 * math.sin(ang), r * 0.25))
for r in range(8):
    for s in range(8):
        a0, a1 = r * 8 + s, r * 8 + (s + 1) % 8
        faces.append((a0, a1, a1 + 8, a0 + 8))
me = bpy.data.meshes.new("tube")
me.from_pydata(verts, [], faces)
tube = bpy.data.objects.new("tube", me)
ctx.collection.objects.link(tube)
arm_data = bpy.data.armatures.new("rig")
rig = bpy.data.objects.new("rig", arm_data)
ctx.collection.objects.link(rig)
ctx.view_layer.objects.active = rig
bpy.ops.object.mode_set(mode="EDIT")
lower = arm_data.edit_bones.new("lower")
lower.head, lower.tail = (0, 0, 0), (0, 0, 1)
upper = arm_data.edit_bones.new("upper")
upper.head, upper.tail = (0, 0, 1), (0, 0, 2)
upper.parent = lower
bpy.ops.object.mode_set(mode="OBJECT")
gl, gu = tube.vertex_groups.new(name="lower"), tube.vertex_groups.new(name="upper")
for i, (x, y, z) in enumerate(verts):
    wu = min(1.0, max(0.0, (z - 0.75) / 0.5))
    if wu < 1:
        gl.add([i], 1 - wu, "REPLACE")
    if wu > 0:
        gu.add([i], wu, "REPLACE")
am = tube.modifiers.new("Armature", "ARMATURE")
am.object = rig
pb = rig.pose.bones["upper"]
pb.rotation_mode = "XYZ"
pb.rotation_euler = Euler((0, 0, 0))
pb.keyframe_insert("rotation_euler", frame=1)
pb.rotation_euler = Euler((math.radians(80), 0, 0))
pb.keyframe_insert("rotation_euler", frame=12)
rig.location = (0, 0, 0)
rig.keyframe_insert("location", frame=1)
rig.location = (0.5, 0, 0)
rig.keyframe_insert("location", frame=12)
ctx.view_layer.objects.active = tube
check(tube, "armature")
check(tube, "armature_mdd_object_space", world=False, cache="MDD")
