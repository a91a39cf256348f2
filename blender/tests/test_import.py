# Import: a file the CLI makes from a procedural bar plays in Blender at the positions of
# the C API, at frames and at sub-frames (the live mode, through `pdeanim eval` as the
# reference), bakes to shape keys and to Mesh Cache files that give the same positions
# at the frames, and sets the scene's fps and range.
import math
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

a = common.parse()
addon = common.addon()
w = a.work
common.run(a.cli, "simulate", "--motion", "bend", "--rings", "9", "--sides", "6", "--frames", "13", "--out-dir", w)
common.run(a.cli, "encode", "--mesh", w + "/mesh.obj", "--cache", w + "/anim.pc2", "--fps", "24",
           "-o", w + "/bar.pdeanim", "--max-error", "1e-3", "--quiet")
path = w + "/bar.pdeanim"
ctx = bpy.context
scene = ctx.scene
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
scene.render.fps, scene.render.fps_base = 30, 1.0
scene.frame_start = 1

# Through the operator, as File > Import does.
assert bpy.ops.import_scene.pdeanim(filepath=path, mode="LIVE") == {"FINISHED"}
obj = ctx.view_layer.objects.active
assert scene.render.fps / scene.render.fps_base == 24, scene.render.fps
assert scene.frame_end == 1 + 12, scene.frame_end
d = addon.decoder(path)
worst_eval = worst_capi = 0.0
checks = 0
for frame, sub in [(1, 0.0), (2, 0.0), (4, 0.5), (7, 0.25), (10, 0.75), (13, 0.0)]:
    scene.frame_set(frame, subframe=sub)
    got = common.mesh_positions(obj, ctx, evaluated=False)
    t = (frame + sub - 1) / 24.0
    pose = w + "/pose.obj"
    common.run(a.cli, "eval", path, "--t", repr(t), "-o", pose)
    worst_eval = max(worst_eval, common.max_distance(got, common.read_obj_vertices(pose)))
    worst_capi = max(worst_capi, common.max_distance(got, list(d.evaluate(t))))
    ev = common.mesh_positions(obj, ctx, evaluated=True)
    worst_capi = max(worst_capi, common.max_distance(ev, got))
    checks += 1
# Each frame change asked the decoder's worker to prefetch the next segment.
deadline = time.time() + 10
while d.prefetches == 0 and time.time() < deadline:
    time.sleep(0.01)
assert d.prefetches > 0, "live playback did not prefetch ahead"
# The same evaluation to float32 rounding (eval decodes one segment for random access).
assert worst_eval <= 1e-6, "live import differs from pdeanim eval by %g" % worst_eval
assert worst_capi == 0.0, worst_capi

# The motion is there: frame 13 is not frame 1.
scene.frame_set(1)
p1 = common.mesh_positions(obj, ctx, evaluated=False)
scene.frame_set(13)
moved = common.max_distance(p1, common.mesh_positions(obj, ctx, evaluated=False))
assert moved > 0.1, moved

# Shape keys and Mesh Cache (PC2, MDD): the evaluated mesh at each source frame.
worst = {}
for mode in ("SHAPE_KEYS", "PC2", "MDD"):
    o = addon.import_pdeanim(ctx, path, mode=mode, set_scene=True)
    obj.hide_viewport = True
    e = 0.0
    for k in range(0, 13, 3):
        scene.frame_set(1 + k)
        e = max(e, common.max_distance(common.mesh_positions(o, ctx), list(d.evaluate(k / 24.0))))
    worst[mode] = e
    o.hide_viewport = True
    assert e <= 1e-5, (mode, e)
# "Set scene fps and range" off: the scene's 30 fps and range are kept, and scene frame f
# still shows the file at (f - start) / 30 s.
scene.render.fps, scene.render.fps_base = 30, 1.0
scene.frame_end = 99
o = addon.import_pdeanim(ctx, path, mode="LIVE", set_scene=False)
assert scene.render.fps == 30 and scene.frame_end == 99
scene.frame_set(16)
kept = common.max_distance(common.mesh_positions(o, ctx, evaluated=False), list(d.evaluate(0.5)))
assert kept == 0.0, kept
# The up axis: the file above has none recorded (Z, no rotation); one encoded --up y
# stands up in Blender (its object turned 90 degrees about X), and one from Blender's
# own export (--up z) is not turned.
assert tuple(obj.rotation_euler) == (0.0, 0.0, 0.0), tuple(obj.rotation_euler)
common.run(a.cli, "encode", "--mesh", w + "/mesh.obj", "--cache", w + "/anim.pc2", "--fps", "24", "--up", "y",
           "-o", w + "/bar_y.pdeanim", "--quiet")
oy = addon.import_pdeanim(ctx, w + "/bar_y.pdeanim", mode="LIVE", set_scene=False)
assert abs(oy.rotation_euler.x - math.pi / 2) < 1e-6, tuple(oy.rotation_euler)
assert tuple(addon.import_pdeanim(ctx, w + "/bar_y.pdeanim", up="Z").rotation_euler) == (0.0, 0.0, 0.0)
common.report("import", live_vs_eval=worst_eval, live_vs_capi=worst_capi, live_checks=checks, moved=moved, **worst)
