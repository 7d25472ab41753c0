"""Render the pictures of a compatible group (background Blender, Workbench engine) for the user guide.

    blender -b --factory-startup out/demo/humanoid_morph.blend --python-exit-code 1 \
        --python scripts/render_group.py -- [--out DIR] [--prefix P] [--size 1600] [--view front] [--steps 2]

The .blend is one written by scripts/demo_group.py (any .blend with a PolyPipe morph object works: its
models' meshes, armatures, ``.polypipe`` and ``.quads`` objects are found by name).  Writes to DIR
(default: the .blend's folder), prefix P (default: the .blend's stem):

* ``P_skeleton.png`` -- every model, semi-transparent, with its armature's bones inside;
* ``P_polypipe.png`` -- every model with its poly-pipe, faces coloured by part;
* ``P_quads.png`` -- every model's quad mesh, coloured by patch (the same colour is the same patch on
  every model: the layout is shared), with its edges;
* ``P_morph.png`` -- the morph object along its keyframed sequence: each model and ``--steps - 1``
  blends between consecutive ones;
* ``P_posed.png`` -- the morph object at each model's frame with the reference armature posed
  (``--pose BONE=DEGREES,...``: rotations about the view direction; bones the armature lacks are
  skipped, and with none left there is no such picture): the skin weights carried over from the
  reference deform every shape.

Prints ``wrote <absolute path>`` per picture; the .blend itself is not changed.
"""

import argparse
import json
import math
import os
import sys

import bpy
import numpy as np
from mathutils import Matrix, Quaternion

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_script  # noqa: E402  (scripts/blender_script.py)
import render_views as rv  # noqa: E402  (materials, edges, bones, camera, render settings)

PREFIX = "render_group.py: "
RenderError = rv.RenderError


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="scripts/render_group.py")
    p.add_argument("--out", default="", help="output folder (default: the .blend's folder)")
    p.add_argument("--prefix", default="", help="file name prefix (default: the .blend's stem)")
    p.add_argument("--size", type=int, default=1600, help="longer side of the pictures in pixels")
    p.add_argument("--view", default="front", choices=sorted(rv.VIEWS), help="direction of view")
    p.add_argument("--steps", type=int, default=2, help="morph pictures per pair of consecutive models")
    p.add_argument("--pose", default="upper_arm.L=-35,upper_arm.R=35,forearm.L=-30,forearm.R=30",
                   help="bone rotations for the posed picture, BONE=DEGREES about the view direction")
    return p.parse_args(argv)


def find_group():
    """``(morph, [(mesh, armature, poly-pipe, quads)])`` of the first morph object, in group order."""
    morphs = sorted((o for o in bpy.data.objects if o.get("polypipe_kind") == "morph"), key=lambda o: o.name)
    if not morphs:
        raise RenderError("no PolyPipe morph object in %s (make one with scripts/demo_group.py)"
                          % (bpy.data.filepath or "this scene"))
    morph = morphs[0]
    rows = []
    for name in json.loads(morph.get("polypipe_models", "[]")):
        objs = [bpy.data.objects.get(n) for n in (name, name + ".polypipe", name + ".quads")]
        if any(o is None for o in objs):
            raise RenderError("model '%s' of '%s' lacks its mesh, .polypipe or .quads object" % (name, morph.name))
        rows.append((objs[0], bpy.data.objects.get(objs[2].get("polypipe_armature", "")), objs[1], objs[2]))
    return morph, rows


def only(objs):
    """Render just ``objs``."""
    keep = set(o.name for o in objs)
    for o in bpy.context.scene.objects:
        o.hide_render = o.name not in keep
        if o.name in keep:
            o.hide_set(False)


def shoot(scene, cam, shown, view, size, path):
    points = rv.world_points(shown)
    aspect = rv.image_aspect(points, [view])
    rv.setup_render(scene, size, aspect)
    rv.place_camera(cam, points, rv.VIEWS[view], aspect, margin=0.03)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    if not os.path.isfile(path):
        raise RenderError("rendering wrote no %s" % path)
    return path


def diagonal(obj):
    """The bounding-box diagonal of ``obj`` in world space: the size distances are measured against
    (docs/metrics.md)."""
    return float(np.linalg.norm(rv.world_points([obj]).ptp(axis=0)))


def model_size(rows):
    return max(diagonal(m) for m, _a, _p, _q in rows)


def pose(arm, spec, axis):
    """Rotate the armature's bones as ``spec`` ("BONE=DEGREES,...") says, about the world direction
    ``axis`` (the view direction: the motion shows in the picture); returns the bones posed."""
    posed = []
    for item in filter(None, (x.strip() for x in spec.split(","))):
        name, _, degrees = item.partition("=")
        pb = arm.pose.bones.get(name.strip())
        if pb is None:
            continue
        to_bone = (arm.matrix_world.to_3x3() @ pb.bone.matrix_local.to_3x3()).inverted()
        pb.rotation_mode = 'QUATERNION'
        pb.rotation_quaternion = Quaternion((to_bone @ axis).normalized(), math.radians(float(degrees)))
        posed.append(pb.name)
    return posed


def morph_copies(scene, morph, rows, steps):
    """Meshes of the morph object (as evaluated: shape keys, then its armature) at its sequence's models
    and ``steps - 1`` blends between each pair, side by side along X."""
    frames = sorted({kp.co[0] for fc in morph.data.shape_keys.animation_data.action.fcurves
                     for kp in fc.keyframe_points})
    samples = [frames[0]] + [a + (b - a) * k / steps for a, b in zip(frames, frames[1:])
                             for k in range(1, steps + 1)]
    width = max(float(rv.world_points([q]).ptp(axis=0)[0]) for _m, _a, _p, q in rows)
    copies = []
    for i, f in enumerate(samples):
        scene.frame_set(int(f), subframe=f - int(f))
        dg = bpy.context.evaluated_depsgraph_get()
        me = bpy.data.meshes.new_from_object(morph.evaluated_get(dg))
        obj = bpy.data.objects.new("%s.frame%g" % (morph.name, f), me)
        scene.collection.objects.link(obj)
        obj.matrix_world = Matrix.Translation((1.15 * width * i, 0.0, 0.0)) @ morph.matrix_world
        me.materials.clear()
        rv.style_parts(obj, "polypipe_patch", alpha=1.0)
        copies.append(obj)
    return copies


def main():
    args = parse_args()
    out_dir, prefix = rv.output_place(args, "render_group.py")
    scene = bpy.context.scene
    morph, rows = find_group()
    size = model_size(rows)
    cam = bpy.data.objects.new("render camera", bpy.data.cameras.new("render camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    surface = rv._material("render surface", rv.SURFACE_RGBA)
    meshes = [m for m, _a, _p, _q in rows]
    for m in meshes:
        m.display_type = 'TEXTURED'
        rv._object_material(m, surface)
    written = []

    bones = [rv.bone_object(a, radius=size * 0.006) for _m, a, _p, _q in rows if a is not None]
    only(meshes + bones)
    written.append(shoot(scene, cam, meshes, args.view, args.size, os.path.join(out_dir, prefix + "_skeleton.png")))

    pipes = [p for _m, _a, p, _q in rows]
    edges = []
    for p in pipes:
        p.data.materials.clear()
        rv.style_parts(p)
        edges.append(rv.edge_object(p, thickness=size * 0.004))
    only(meshes + pipes + edges)
    written.append(shoot(scene, cam, meshes, args.view, args.size, os.path.join(out_dir, prefix + "_polypipe.png")))

    quads = [q for _m, _a, _p, q in rows]
    edges = []
    for q in quads:
        q.data.materials.clear()
        rv.style_parts(q, "polypipe_patch", alpha=1.0)
        edges.append(rv.edge_object(q, thickness=size * 0.0012))
    only(quads + edges)
    written.append(shoot(scene, cam, quads, args.view, args.size, os.path.join(out_dir, prefix + "_quads.png")))

    copies = morph_copies(scene, morph, rows, max(1, args.steps))
    edges = [rv.edge_object(c, thickness=size * 0.0012) for c in copies]
    only(copies + edges)
    written.append(shoot(scene, cam, copies, args.view, args.size, os.path.join(out_dir, prefix + "_morph.png")))

    mod = morph.modifiers.get("PolyPipe Armature")
    if mod is not None and mod.object is not None and pose(mod.object, args.pose, rv.VIEWS[args.view]):
        copies = morph_copies(scene, morph, rows, 1)
        edges = [rv.edge_object(c, thickness=size * 0.0012) for c in copies]
        only(copies + edges)
        written.append(shoot(scene, cam, copies, args.view, args.size,
                             os.path.join(out_dir, prefix + "_posed.png")))
    for path in written:
        print("wrote %s" % path, flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, RenderError, PREFIX)
