"""The Blender half of the PolyPipe demo (run by scripts/demo.sh; background Blender).

    blender -b --factory-startup --python-exit-code 1 --python scripts/demo_blender.py -- \
        --mesh data/meshes/man.off --skeleton data/skeletons/man.json --out out/demo \
        [--zip build/polypipe_blender.zip] [--blend NAME.blend]

Installs and enables the packaged add-on in a throw-away user config (like blender_tests/run.py: when
``POLYPIPE_DEMO_SANDBOX`` is not set, the script re-runs itself in a fresh Blender whose
``BLENDER_USER_SCRIPTS``/``BLENDER_USER_CONFIG`` point to a temporary directory), then on an empty scene:

1. imports the mesh file as an object (``polypipe.import_mesh_file``, the core's OFF/OBJ/PLY reader),
2. imports the skeleton JSON as an armature in the mesh's frame (``polypipe.import_skeleton_json``),
3. builds the poly-pipe (``polypipe.build_polypipe``),
4. sets up the viewport: solid grey mesh, poly-pipe drawn as wire in front of it (its faces colored by
   part for solid/material shading), armature in front, the 3D views framed on the model,
5. saves ``OUT/<model>_polypipe.blend`` (default name) and prints ``wrote <absolute path>``.

Exit code 0 on success, 1 on any failure (the reason is printed as ``demo_blender.py: error: ...``).
"""

import argparse
import colorsys
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import blender_script  # noqa: E402  (scripts/blender_script.py)

ROOT = os.path.dirname(HERE)
ADDON = "polypipe_blender"
SANDBOX_ENV = "POLYPIPE_DEMO_SANDBOX"
PREFIX = "demo_blender.py: "


class DemoError(RuntimeError):
    pass


def _argv():
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def parse_args(argv):
    p = argparse.ArgumentParser(prog="scripts/demo_blender.py")
    p.add_argument("--mesh", required=True, help="OFF/OBJ/PLY mesh file")
    p.add_argument("--skeleton", required=True, help="skeleton JSON in the mesh file's coordinates")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--blend", default="", help="file name of the .blend (default: <model>_polypipe.blend)")
    p.add_argument("--zip", default=os.path.join(ROOT, "build", "polypipe_blender.zip"),
                   help="packaged add-on (scripts/package_addon.sh)")
    p.add_argument("--no-install", action="store_true",
                   help="use the add-on already enabled in this Blender (no sandbox, no install)")
    return p.parse_args(argv)


# ------------------------------------------------------------------------------------- sandbox/add-on

def rerun_unless_ready(script, argv, args):
    """None once the add-on can be used in this Blender: with ``args.no_install`` as it is, else in the
    throw-away user config, where ``args.zip`` is installed now.  Outside that sandbox, runs ``script``
    again with ``argv`` in a sandboxed Blender and returns that run's exit code."""
    if args.no_install:
        return None
    if os.environ.get(SANDBOX_ENV) != "1" or not os.environ.get("BLENDER_USER_SCRIPTS"):
        return blender_script.rerun_in_sandbox(script, argv, "polypipe-demo-", SANDBOX_ENV)
    install_addon(os.path.abspath(args.zip))
    return None


def install_addon(zip_path):
    """Install the zip into the (sandboxed) user scripts folder and enable it."""
    if not os.path.isfile(zip_path):
        raise DemoError("add-on zip %s not found (run scripts/setup.sh or scripts/package_addon.sh)"
                        % zip_path)
    try:
        mod = blender_script.install_and_enable(zip_path, ADDON)
    except blender_script.InstallError as exc:
        if exc.result is not None:
            raise DemoError("installing %s failed: %s" % (zip_path, exc.result)) from None
        raise DemoError(str(exc)) from None
    native = sys.modules[ADDON + ".native"]
    if not native.available(retry=True):
        raise DemoError("the add-on has no usable native module: %s" % native.status())
    return mod


# --------------------------------------------------------------------------------------------- scene

def empty_scene():
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for coll in (bpy.data.meshes, bpy.data.materials, bpy.data.cameras, bpy.data.lights):
        for block in list(coll):
            if block.users == 0:
                coll.remove(block)


def _run_op(op, what, **kwargs):
    """Run an operator; an ERROR report (RuntimeError) or a non-FINISHED result becomes a DemoError."""
    try:
        res = op(**kwargs)
    except RuntimeError as exc:
        raise DemoError("%s failed: %s" % (what, str(exc).strip().replace("Error: ", "")))
    if 'FINISHED' not in res:
        raise DemoError("%s failed: %s" % (what, res))


def part_colors(n):
    """``n`` well separated, fairly saturated RGB colors (golden-ratio hue walk)."""
    out = []
    for i in range(max(n, 1)):
        h = (0.08 + i * 0.618033988749895) % 1.0
        s = 0.55 + 0.25 * ((i // 3) % 2)
        v = 0.95 - 0.15 * ((i // 2) % 2)
        out.append(colorsys.hsv_to_rgb(h, s, v))
    return out


def color_parts(obj, attribute="polypipe_part"):
    """One material per face label (face attribute ``attribute``: a poly-pipe's parts, a quad mesh's
    patches); returns the number of labels."""
    import bpy
    import numpy as np
    me = obj.data
    n_faces = len(me.polygons)
    attr = me.attributes.get(attribute)
    if attr is not None and attr.domain == 'FACE' and n_faces:
        part = np.empty(n_faces, dtype=np.int32)
        attr.data.foreach_get("value", part)
    else:
        part = np.zeros(n_faces, dtype=np.int32)
    labels, index = np.unique(part, return_inverse=True)
    me.materials.clear()
    for i, rgb in enumerate(part_colors(len(labels))):
        name = "%s %d" % (attribute, int(labels[i])) if len(labels) else attribute
        mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
        mat.diffuse_color = (rgb[0], rgb[1], rgb[2], 1.0)
        mat.roughness = 0.6
        me.materials.append(mat)
    if n_faces:
        me.polygons.foreach_set("material_index", index.astype(np.int32))
    me.update()
    return len(labels)


def surface_material(obj):
    import bpy
    mat = bpy.data.materials.get("PolyPipe Demo Surface") or bpy.data.materials.new("PolyPipe Demo Surface")
    mat.diffuse_color = (0.72, 0.72, 0.74, 1.0)
    mat.roughness = 0.8
    obj.data.materials.clear()
    obj.data.materials.append(mat)


def world_bounds(objs):
    """Centre and diagonal of the world-space bounding box of ``objs``."""
    from mathutils import Vector
    pts = [o.matrix_world @ Vector(c) for o in objs for c in o.bound_box]
    lo = Vector((min(p.x for p in pts), min(p.y for p in pts), min(p.z for p in pts)))
    hi = Vector((max(p.x for p in pts), max(p.y for p in pts), max(p.z for p in pts)))
    return (lo + hi) / 2.0, max((hi - lo).length, 1e-9)


def setup_viewport(mesh, pipe, arm):
    """Solid grey mesh, poly-pipe as wire in front of it, armature in front; every 3D view framed."""
    import bpy
    from mathutils import Euler

    surface_material(mesh)
    mesh.display_type = 'SOLID'
    pipe.display_type = 'WIRE'
    pipe.show_in_front = True
    pipe.show_wire = True
    pipe.show_all_edges = True
    pipe.color = (0.05, 0.25, 0.9, 1.0)
    arm.show_in_front = True
    arm.data.display_type = 'OCTAHEDRAL'
    arm.data.show_names = False

    center, diag = world_bounds([mesh])
    # a front-ish three-quarter view (Blender's front looks along +Y), slightly from above
    rot = Euler((math.radians(80.0), 0.0, math.radians(-25.0)), 'XYZ').to_quaternion()
    for screen in bpy.data.screens:
        for area in screen.areas:
            if area.type != 'VIEW_3D':
                continue
            for space in area.spaces:
                if space.type != 'VIEW_3D':
                    continue
                sh = space.shading
                sh.type = 'SOLID'
                sh.light = 'STUDIO'
                sh.color_type = 'MATERIAL'
                sh.show_xray = False
                sh.show_cavity = True
                sh.wireframe_color_type = 'OBJECT'
                space.overlay.show_wireframes = False
                space.overlay.show_floor = True
                space.clip_start = diag * 1e-3
                space.clip_end = diag * 100.0
                r3d = space.region_3d
                if r3d is not None:
                    r3d.view_perspective = 'PERSP'
                    r3d.view_location = center
                    r3d.view_rotation = rot
                    r3d.view_distance = diag * 1.6

    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    bpy.context.view_layer.objects.active = pipe
    pipe.select_set(True)


# ---------------------------------------------------------------------------------------------- main

def build_demo(mesh_path, skeleton_path, out_dir, blend_name=""):
    """Steps 1-5 on an empty scene with the add-on enabled; returns a dict of what was made."""
    import bpy
    mesh_path = os.path.abspath(mesh_path)
    skeleton_path = os.path.abspath(skeleton_path)
    out_dir = os.path.abspath(out_dir)
    for p, what in ((mesh_path, "mesh"), (skeleton_path, "skeleton")):
        if not os.path.isfile(p):
            raise DemoError("%s file %s not found" % (what, p))
    os.makedirs(out_dir, exist_ok=True)
    empty_scene()

    _run_op(bpy.ops.polypipe.import_mesh_file, "importing mesh %s" % mesh_path, filepath=mesh_path)
    mesh = bpy.context.view_layer.objects.active
    if mesh is None or mesh.type != 'MESH':
        raise DemoError("importing %s made no mesh object" % mesh_path)
    before = set(bpy.data.objects.keys())
    _run_op(bpy.ops.polypipe.import_skeleton_json, "importing skeleton %s" % skeleton_path,
            filepath=skeleton_path, mesh_name=mesh.name)
    new = [bpy.data.objects[n] for n in set(bpy.data.objects.keys()) - before]
    arms = [o for o in new if o.type == 'ARMATURE']
    if len(arms) != 1:
        raise DemoError("importing %s made %d armatures" % (skeleton_path, len(arms)))
    arm = arms[0]
    bpy.context.view_layer.update()

    _run_op(bpy.ops.polypipe.build_polypipe, "building the poly-pipe of '%s'" % mesh.name,
            mesh_name=mesh.name, armature_name=arm.name)
    bridge = sys.modules[ADDON + ".bridge"]
    pipe = bridge.find_result_object(mesh)
    if pipe is None:
        raise DemoError("the build made no '%s'" % bridge.result_name(mesh))
    parts = color_parts(pipe)
    setup_viewport(mesh, pipe, arm)

    blend = os.path.join(out_dir, blend_name or (bpy.path.clean_name(mesh.name) + "_polypipe.blend"))
    res = bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False, compress=True)
    if 'FINISHED' not in res or not os.path.isfile(blend):
        raise DemoError("saving %s failed" % blend)
    return {"blend": blend, "mesh": mesh.name, "armature": arm.name, "polypipe": pipe.name,
            "mesh_vertices": len(mesh.data.vertices), "mesh_triangles": len(mesh.data.polygons),
            "bones": len(arm.data.bones), "quads": len(pipe.data.polygons),
            "vertices": len(pipe.data.vertices), "parts": parts,
            "genus": int(pipe.get("polypipe_genus", 0)), "rings": int(pipe.get("polypipe_rings", 0))}


def main():
    argv = _argv()
    args = parse_args(argv)
    code = rerun_unless_ready(__file__, argv, args)
    if code is not None:
        return code
    info = build_demo(args.mesh, args.skeleton, args.out, args.blend)
    print(PREFIX + "'%s': %d vertices, %d triangles; armature '%s': %d bones"
          % (info["mesh"], info["mesh_vertices"], info["mesh_triangles"], info["armature"], info["bones"]))
    print(PREFIX + "'%s': %d quads, %d vertices, %d part(s), genus %d, %d ring(s)"
          % (info["polypipe"], info["quads"], info["vertices"], info["parts"], info["genus"], info["rings"]))
    print("wrote %s" % info["blend"], flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, DemoError, PREFIX)
