# The installable zip: Blender installs and enables it like any add-on, and the add-on
# then imports and exports with the library and CLI bundled in it (no build tree, no
# environment variables).
#   blender -b --factory-startup --python-exit-code 1 --python test_zip.py -- --zip Z --cli PDEANIM --work DIR
# (run with BLENDER_USER_SCRIPTS=DIR/scripts so that nothing is installed for the user).
import argparse
import os
import shutil
import subprocess
import sys

import addon_utils
import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
ap = argparse.ArgumentParser()
ap.add_argument("--zip", required=True)
ap.add_argument("--cli", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args(argv)
for k in ("PDEANIM_LIB", "PDEANIM_CLI"):
    os.environ.pop(k, None)
scripts = os.environ.get("BLENDER_USER_SCRIPTS", "")
assert scripts and scripts.startswith(os.path.abspath(a.work)), "BLENDER_USER_SCRIPTS must be under --work"
w = a.work
os.makedirs(w, exist_ok=True)

assert bpy.ops.preferences.addon_install(filepath=a.zip, overwrite=True) == {"FINISHED"}
assert bpy.ops.preferences.addon_enable(module="pdeanim_blender") == {"FINISHED"}
import pdeanim_blender
where = os.path.dirname(pdeanim_blender.__file__)
assert where.startswith(scripts), where
assert pdeanim_blender.capi.find_library().startswith(where), pdeanim_blender.capi.find_library()
assert pdeanim_blender.find_cli().startswith(where), pdeanim_blender.find_cli()

subprocess.run([a.cli, "simulate", "--motion", "twist", "--rings", "5", "--sides", "4", "--frames", "6", "--out-dir", w],
               check=True, capture_output=True)
subprocess.run([a.cli, "encode", "--mesh", w + "/mesh.obj", "--cache", w + "/anim.pc2", "-o", w + "/t.pdeanim", "--quiet"],
               check=True)
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
assert bpy.ops.import_scene.pdeanim(filepath=w + "/t.pdeanim", mode="LIVE") == {"FINISHED"}
obj = bpy.context.view_layer.objects.active
assert bpy.ops.export_scene.pdeanim(filepath=w + "/back.pdeanim", max_error=1e-3) == {"FINISHED"}
assert os.path.getsize(w + "/back.pdeanim") > 0
print("pdeanim blender test zip: installed in %s, import + export through the bundled library and CLI" % where)
