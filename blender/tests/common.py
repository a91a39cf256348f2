# Shared by the add-on's tests, which run inside Blender:
#   blender -b --factory-startup --python-exit-code 1 --python TEST.py -- --cli PDEANIM --lib LIBPDEANIM --work DIR
# The add-on is loaded from this source tree (blender/pdeanim_blender) and registered.
import argparse
import json
import math
import os
import shutil
import struct
import subprocess
import sys
from array import array

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--lib", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args(argv)
    os.environ["PDEANIM_CLI"] = a.cli
    os.environ["PDEANIM_LIB"] = a.lib
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    return a


def addon():
    import pdeanim_blender
    try:
        pdeanim_blender.register()
    except ValueError:  # already registered
        pass
    return pdeanim_blender


def empty_scene(fps, frame_start, frame_end):
    """The factory scene without its objects, at `fps` over [frame_start, frame_end]."""
    import bpy
    scene = bpy.context.scene
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    scene.render.fps, scene.render.fps_base = fps, 1.0
    scene.frame_start, scene.frame_end = frame_start, frame_end
    return scene


def run(cli, *args):
    r = subprocess.run([cli] + [str(x) for x in args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("pdeanim %s: %s" % (" ".join(map(str, args)), r.stderr.strip()))
    return r


def read_pc2(path):
    with open(path, "rb") as f:
        b = f.read()
    assert b[:12] == b"POINTCACHE2\0", path
    _, points, start, rate, samples = struct.unpack("<iiffi", b[12:32])
    a = array("f")
    a.frombytes(b[32:])
    if sys.byteorder != "little":
        a.byteswap()
    n = 3 * points
    return [a[i * n:(i + 1) * n] for i in range(samples)], start, rate


def read_obj_vertices(path):
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                out.extend(float(x) for x in line.split()[1:4])
    return out


def max_distance(a, b):
    assert len(a) == len(b), (len(a), len(b))
    worst = 0.0
    for i in range(0, len(a), 3):
        worst = max(worst, math.sqrt((a[i] - b[i]) ** 2 + (a[i + 1] - b[i + 1]) ** 2 + (a[i + 2] - b[i + 2]) ** 2))
    return worst


def mesh_positions(obj, context, evaluated=True):
    """The object's vertex positions (evaluated: after modifiers and shape keys), object space."""
    import bpy
    if evaluated:
        ob = obj.evaluated_get(context.evaluated_depsgraph_get())
        me = ob.to_mesh()
        co = array("f", [0.0]) * (3 * len(me.vertices))
        me.vertices.foreach_get("co", co)
        ob.to_mesh_clear()
        return co
    co = array("f", [0.0]) * (3 * len(obj.data.vertices))
    obj.data.vertices.foreach_get("co", co)
    return co


def report(name, **numbers):
    print("pdeanim blender test %s: %s" % (name, json.dumps(numbers, sort_keys=True)))
