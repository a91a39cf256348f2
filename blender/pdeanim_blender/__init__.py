# pdeanim for Blender: import .pdeanim files (played through the C API, baked to shape
# keys, or written to a Mesh Cache file) and export the active object's evaluated mesh
# (modifiers, cloth / soft-body caches, armatures) through the pdeanim CLI.
bl_info = {
    "name": "pdeanim",
    "author": "pdeanim",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > pdeanim, File > Export > pdeanim",
    "description": "Animated meshes as .pdeanim: import (C API, shape keys or Mesh Cache) and export",
    "category": "Import-Export",
}

import math
import os
import shutil
import struct
import subprocess
import tempfile
from array import array

import bpy
from bpy.app.handlers import persistent
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import capi

# Open decoders by file path, shared by every object that plays the same file.
_decoders = {}


def _prefs(context=None):
    context = context or bpy.context
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def _library_path(context=None):
    p = _prefs(context)
    return bpy.path.abspath(p.library_path) if p and p.library_path else ""


def decoder(path, context=None):
    path = os.path.abspath(bpy.path.abspath(path))
    d = _decoders.get(path)
    if d is None:
        d = capi.Decoder(path, _library_path(context))
        _decoders[path] = d
    return d


def find_cli(context=None):
    """The pdeanim CLI: the preference, $PDEANIM_CLI, the zip's bin/, a source tree's
    build/bin, then PATH."""
    p = _prefs(context)
    here = os.path.dirname(os.path.abspath(__file__))
    bundled = os.path.join(here, "bin", "pdeanim")
    if os.path.isfile(bundled) and not os.access(bundled, os.X_OK):
        os.chmod(bundled, 0o755)  # zip extraction drops the mode bits
    for c in ((bpy.path.abspath(p.cli_path) if p and p.cli_path else ""), os.environ.get("PDEANIM_CLI", ""),
              bundled, os.path.join(here, "..", "..", "build", "bin", "pdeanim")):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    return shutil.which("pdeanim")


def scene_fps(scene):
    return scene.render.fps / scene.render.fps_base


def time_at(obj, scene, frame):
    """The file time (seconds) that scene frame `frame` (sub-frames included) shows."""
    d = decoder(obj["pdeanim_path"])
    return d.t_start + (frame - obj["pdeanim_frame_start"]) / scene_fps(scene)


def set_positions(mesh, positions):
    mesh.vertices.foreach_set("co", positions)
    mesh.update()


@persistent
def _frame_change(scene, *_):
    # Before the depsgraph evaluates the frame: the original mesh gets the positions at
    # the frame's time (with sub-frames, e.g. motion blur steps).
    frame = scene.frame_current + scene.frame_subframe
    for obj in scene.objects:
        if obj.type != "MESH" or "pdeanim_path" not in obj or not obj.get("pdeanim_live", False):
            continue
        try:
            d = decoder(obj["pdeanim_path"])
            t = time_at(obj, scene, frame)
            set_positions(obj.data, d.evaluate(t))
            # The next segment decoded on a worker while playback goes on, so that
            # reaching it does not stall the frame.
            d.prefetch_ahead(t + d.segment_seconds())
        except (OSError, ValueError) as e:
            print("pdeanim: %s: %s" % (obj.name, e))


def _write_pc2(path, frames, vertex_count, start_frame):
    with open(path, "wb") as f:
        f.write(b"POINTCACHE2\0" + struct.pack("<iiffi", 1, vertex_count, float(start_frame), 1.0, len(frames)))
        for p in frames:
            a = array("f", p)
            if struct.pack("=I", 1) != struct.pack("<I", 1):
                a.byteswap()
            a.tofile(f)


def _write_mdd(path, frames, times, vertex_count):
    with open(path, "wb") as f:
        f.write(struct.pack(">ii", len(frames), vertex_count))
        f.write(struct.pack(">%df" % len(times), *times))
        for p in frames:
            a = array("f", p)
            if struct.pack("=I", 1) != struct.pack(">I", 1):
                a.byteswap()
            a.tofile(f)


def file_up_axis(path, context=None):
    """The up axis the file's metadata records ("y", "z" or ""), read with `pdeanim info`
    (the C API does not expose the metadata); "" without the CLI."""
    import json
    cli = find_cli(context)
    if not cli:
        return ""
    r = subprocess.run([cli, "info", bpy.path.abspath(path), "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        return ""
    meta = json.loads(r.stdout).get("metadata") or {}
    up = meta.get("up", "") if isinstance(meta, dict) else ""
    return up if up in ("y", "z") else ""


def import_pdeanim(context, path, mode="LIVE", set_scene=True, cache_path="", up="AUTO"):
    """Creates the mesh object of `path` in the scene; returns it. up: "AUTO" (the file's
    metadata, else Z), "Y" or "Z": a Y-up file's object is turned 90 degrees about X so
    that it stands in Blender's Z-up (the mesh keeps the file's coordinates)."""
    scene = context.scene
    d = decoder(path, context)
    if d.triangle_count == 0:
        raise ValueError("%s has no triangles" % path)
    if set_scene:
        fps = d.fps
        scene.render.fps = max(1, int(round(fps)))
        scene.render.fps_base = scene.render.fps / fps
        scene.frame_end = scene.frame_start + int(round((d.t_end - d.t_start) * fps))
    name = os.path.splitext(os.path.basename(path))[0]
    mesh = bpy.data.meshes.new(name)
    tri = d.triangles()
    p0 = list(d.evaluate(d.t_start))
    mesh.from_pydata([tuple(p0[3 * i:3 * i + 3]) for i in range(d.vertex_count)], [],
                     [tuple(tri[3 * i:3 * i + 3]) for i in range(d.triangle_count)])
    mesh.validate(clean_customdata=False)
    obj = bpy.data.objects.new(name, mesh)
    context.collection.objects.link(obj)
    if up == "AUTO":
        up = file_up_axis(path, context).upper() or "Z"
    if up == "Y":
        obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
    obj["pdeanim_path"] = os.path.abspath(bpy.path.abspath(path))
    obj["pdeanim_frame_start"] = scene.frame_start
    fps = scene_fps(scene)
    if mode == "LIVE":
        obj["pdeanim_live"] = True
    elif mode == "SHAPE_KEYS":
        # One shape key per source frame, keyed one-hot at its scene frame (a fraction
        # when the scene's fps is not the file's): Blender blends linearly between them.
        obj.shape_key_add(name="Basis", from_mix=False)
        frames = [obj["pdeanim_frame_start"] + (k / d.fps) * fps for k in range(d.frames)]
        for k in range(1, d.frames):
            key = obj.shape_key_add(name="frame_%04d" % k, from_mix=False)
            key.data.foreach_set("co", d.evaluate(d.t_start + k / d.fps))
            for j in (k - 1, k, k + 1):
                if 0 <= j < d.frames:
                    key.value = 1.0 if j == k else 0.0
                    key.keyframe_insert("value", frame=frames[j])
        action = mesh.shape_keys.animation_data.action
        for fc in action.fcurves:
            for kp in fc.keyframe_points:
                kp.interpolation = "LINEAR"
    elif mode in ("PC2", "MDD"):
        # A Mesh Cache modifier over a cache of every scene frame of the file's range.
        first = scene.frame_start
        last = first + int(round((d.t_end - d.t_start) * fps))
        times = [d.t_start + (f - first) / fps for f in range(first, last + 1)]
        frames = [array("f", d.evaluate(min(t, d.t_end))) for t in times]
        cache_path = bpy.path.abspath(cache_path) if cache_path else os.path.splitext(path)[0] + "." + mode.lower()
        if mode == "PC2":
            _write_pc2(cache_path, frames, d.vertex_count, first)
        else:
            _write_mdd(cache_path, frames, times, d.vertex_count)
        mod = obj.modifiers.new("pdeanim cache", "MESH_CACHE")
        mod.cache_format = mode
        mod.filepath = cache_path
        mod.frame_start = first
        mod.time_mode = "FRAME"
        mod.play_mode = "SCENE"
        mod.forward_axis = "POS_Y"
        mod.up_axis = "POS_Z"
    else:
        raise ValueError("unknown import mode " + mode)
    context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def _transformed(co, m):
    """Flat float positions times the 4 x 4 matrix m (numpy when Blender has it)."""
    try:
        import numpy as np
    except ImportError:
        out = array("f", [0.0]) * len(co)
        for i in range(0, len(co), 3):
            x, y, z = co[i], co[i + 1], co[i + 2]
            for r in range(3):
                out[i + r] = m[r][0] * x + m[r][1] * y + m[r][2] * z + m[r][3]
        return out
    a = np.frombuffer(co, dtype=np.float32).reshape(-1, 3).astype(np.float64)
    mm = np.array([list(row) for row in m], dtype=np.float64)
    out = array("f")
    out.frombytes((a @ mm[:3, :3].T + mm[:3, 3]).astype(np.float32).tobytes())
    return out


def evaluated_frames(context, obj, world=True):
    """The evaluated mesh of obj at every frame of the scene's range: (triangles,
    [flat positions per frame]). The vertex count must not change."""
    scene = context.scene
    current = scene.frame_current
    frames, tris, count = [], None, None
    try:
        for f in range(scene.frame_start, scene.frame_end + 1):
            scene.frame_set(f)
            dg = context.evaluated_depsgraph_get()
            ob = obj.evaluated_get(dg)
            me = ob.to_mesh()
            try:
                if count is None:
                    count = len(me.vertices)
                    me.calc_loop_triangles()
                    tris = [tuple(t.vertices) for t in me.loop_triangles]
                elif len(me.vertices) != count:
                    raise ValueError("%s has %d vertices at frame %d, %d at frame %d: pdeanim needs one vertex count" %
                                     (obj.name, len(me.vertices), f, count, scene.frame_start))
                co = array("f", [0.0]) * (3 * count)
                me.vertices.foreach_get("co", co)
                if world:
                    co = _transformed(co, ob.matrix_world)
                frames.append(co)
            finally:
                ob.to_mesh_clear()
    finally:
        scene.frame_set(current)
    return tris, frames


def export_pdeanim(context, obj, path, max_error=1e-3, world=True, cache="PC2", cli=None):
    """Encodes obj's evaluated mesh over the scene's frame range to `path` with the CLI;
    returns the CLI's JSON report."""
    import json
    cli = cli or find_cli(context)
    if not cli:
        raise OSError("the pdeanim CLI was not found: set its path in the add-on's preferences")
    tris, frames = evaluated_frames(context, obj, world)
    if not tris:
        raise ValueError("%s has no faces" % obj.name)
    scene = context.scene
    fps = scene_fps(scene)
    count = len(frames[0]) // 3
    with tempfile.TemporaryDirectory(prefix="pdeanim_export_") as tmp:
        mesh_path = os.path.join(tmp, "mesh.obj")
        with open(mesh_path, "w") as f:
            p = frames[0]
            f.write("".join("v %.9g %.9g %.9g\n" % (p[3 * i], p[3 * i + 1], p[3 * i + 2]) for i in range(count)))
            f.write("".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in tris))
        if cache == "PC2":
            cache_path = os.path.join(tmp, "anim.pc2")
            _write_pc2(cache_path, frames, count, scene.frame_start)
            source = ["--cache", cache_path]
        else:
            cache_path = os.path.join(tmp, "anim.mdd")
            _write_mdd(cache_path, frames, [k / fps for k in range(len(frames))], count)
            source = ["--mdd", cache_path]
        cmd = [cli, "encode", "--mesh", mesh_path] + source + ["--fps", repr(fps), "--max-error", repr(max_error),
                                                                "--up", "z", "-o", bpy.path.abspath(path), "--quiet",
                                                                "--json", "-"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError((r.stderr or r.stdout).strip() or "pdeanim encode failed")
        return json.loads(r.stdout)


class PdeanimPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__
    cli_path: StringProperty(name="pdeanim CLI", subtype="FILE_PATH",
                             description="The pdeanim program export runs (empty: bundled, $PDEANIM_CLI or PATH)")
    library_path: StringProperty(name="libpdeanim.so", subtype="FILE_PATH",
                                 description="The C API library import loads (empty: bundled or $PDEANIM_LIB)")

    def draw(self, context):
        self.layout.prop(self, "cli_path")
        self.layout.prop(self, "library_path")


class IMPORT_OT_pdeanim(bpy.types.Operator, ImportHelper):
    """Import a .pdeanim animated mesh"""
    bl_idname = "import_scene.pdeanim"
    bl_label = "Import pdeanim"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".pdeanim"
    filter_glob: StringProperty(default="*.pdeanim", options={"HIDDEN"})
    mode: EnumProperty(name="Playback", items=[
        ("LIVE", "Live (C API)", "Evaluate the file at the scene's time on every frame change, sub-frames included"),
        ("SHAPE_KEYS", "Shape keys", "Bake one shape key per source frame"),
        ("PC2", "Mesh Cache (PC2)", "Write a PC2 of every scene frame and play it with a Mesh Cache modifier"),
        ("MDD", "Mesh Cache (MDD)", "Write an MDD of every scene frame and play it with a Mesh Cache modifier"),
    ], default="LIVE")
    set_scene: BoolProperty(name="Set scene fps and range", default=True,
                            description="Set the scene's frame rate to the file's and its end frame to the file's end")
    up: EnumProperty(name="Up axis", items=[
        ("AUTO", "From the file", "As the file's metadata records (pdeanim info), else Z"),
        ("Z", "Z (Blender)", "The file is Z-up: no rotation"),
        ("Y", "Y (glTF)", "The file is Y-up: the object is turned 90 degrees about X"),
    ], default="AUTO")

    def execute(self, context):
        try:
            import_pdeanim(context, self.filepath, self.mode, self.set_scene, up=self.up)
        except (OSError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class EXPORT_OT_pdeanim(bpy.types.Operator, ExportHelper):
    """Export the active object's evaluated mesh over the scene's frame range as .pdeanim"""
    bl_idname = "export_scene.pdeanim"
    bl_label = "Export pdeanim"
    filename_ext = ".pdeanim"
    filter_glob: StringProperty(default="*.pdeanim", options={"HIDDEN"})
    max_error: FloatProperty(name="Max error", default=1e-3, min=1e-6, max=0.5, precision=6,
                             description="Largest vertex error on any frame, as a fraction of the first frame's "
                                         "bounding-box diagonal")
    world: BoolProperty(name="World space", default=True,
                        description="Positions with the object's transform (else in object space)")
    cache: EnumProperty(name="Via", items=[("PC2", "OBJ + PC2", ""), ("MDD", "OBJ + MDD", "")], default="PC2")

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def execute(self, context):
        try:
            rep = export_pdeanim(context, context.active_object, self.filepath, self.max_error, self.world, self.cache)
        except (OSError, ValueError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "pdeanim: %s, max error %.3g (bound %.3g)" %
                    (self.filepath, rep.get("max_error_abs", 0.0), rep.get("bound_abs", 0.0)))
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(IMPORT_OT_pdeanim.bl_idname, text="pdeanim (.pdeanim)")


def _menu_export(self, context):
    self.layout.operator(EXPORT_OT_pdeanim.bl_idname, text="pdeanim (.pdeanim)")


_classes = (PdeanimPreferences, IMPORT_OT_pdeanim, EXPORT_OT_pdeanim)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)
    if _frame_change not in bpy.app.handlers.frame_change_pre:
        bpy.app.handlers.frame_change_pre.append(_frame_change)


def unregister():
    if _frame_change in bpy.app.handlers.frame_change_pre:
        bpy.app.handlers.frame_change_pre.remove(_frame_change)
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
    for d in _decoders.values():
        d.close()
    _decoders.clear()
