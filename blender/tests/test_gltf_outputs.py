# What decode writes opens in Blender's own glTF importer within the file's bound of the
# source: float32, --gltf-compress=quant (KHR_mesh_quantization; Blender 3.4 has no
# EXT_meshopt_compression), --no-normals, and a Z-up file (--up z) turned Y-up on decode,
# which Blender's importer turns back to Z-up (it is the source's own axes again). The
# shape keys carry the names of mesh.extras.targetNames, the action the file's name.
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
common.run(a.cli, "simulate", "--motion", "bend", "--rings", "7", "--sides", "5", "--frames", "9", "--out-dir", w)
src, _, _ = common.read_pc2(w + "/anim.pc2")
results = {}
for bound, up in (("2e-2", "y"), ("1e-3", "y"), ("2e-2", "z")):
    f = "%s/bar_%s_%s.pdeanim" % (w, bound, up)
    rep = common.run(a.cli, "encode", "--mesh", w + "/mesh.obj", "--cache", w + "/anim.pc2", "-o", f, "--max-error", bound,
                     "--up", up, "--quiet", "--json", "-").stdout
    bound_abs = __import__("json").loads(rep)["bound_abs"]
    for opts in (["--gltf-compress=quant"], ["--no-normals"], []):
        name = "walk_%s_%s%s" % (bound, up, opts[0].replace("--", "_").replace("=", "_") if opts else "")
        glb = "%s/%s.glb" % (w, name)
        printed = common.run(a.cli, "decode", f, "-o", glb, *opts).stdout.strip()
        for o in list(bpy.data.objects):
            bpy.data.objects.remove(o)
        # Shading "SMOOTH": Debian's Blender 3.4 importer guesses flat faces with np.bool, which
        # Debian's numpy 1.24 no longer has (its default "NORMALS" fails on every file).
        assert bpy.ops.import_scene.gltf(filepath=glb, import_shading="SMOOTH") == {"FINISHED"}
        obj = [o for o in bpy.data.objects if o.type == "MESH"][0]
        keys = obj.data.shape_keys.key_blocks
        assert len(keys) == len(src), (len(keys), len(src))
        assert keys[1].name == "frame_0001", keys[1].name
        action = obj.data.shape_keys.animation_data.action
        assert action.name.startswith(name), action.name
        err = 0.0
        for k in range(len(src)):
            for i, kb in enumerate(keys):
                kb.value = 1.0 if i == k and i > 0 else 0.0
            ctx.view_layer.update()
            ob = obj.evaluated_get(ctx.evaluated_depsgraph_get())
            me = ob.to_mesh()
            got = [tuple(ob.matrix_world @ v.co) for v in me.vertices]
            ob.to_mesh_clear()
            # The source in Blender's axes: Y-up glTF (x, y, z) is Blender (x, -z, y); a Z-up
            # file comes back in its own axes.
            s = src[k]
            ref = [(s[i], -s[i + 2], s[i + 1]) if up == "y" else (s[i], s[i + 1], s[i + 2]) for i in range(0, len(s), 3)]
            near = lambda p, qs: min(math.dist(p, q) for q in qs)
            err = max(err, max(near(p, ref) for p in got), max(near(q, got) for q in ref))
        assert err <= bound_abs, (name, err, bound_abs, printed)
        results[name] = {"max_error": err, "bound": bound_abs, "quantized": "int16" in printed}
common.report("gltf_outputs", **results)
