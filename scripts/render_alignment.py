"""Render feature alignment (paper, Fig. 8) for the user guide: a poly-pipe vertex of every model of a
group moved onto the same feature (default: the tip of the nose), the group run again, and the quads
before and after, close up (background Blender, Workbench engine).

    blender -b --factory-startup --python-exit-code 1 --python scripts/render_alignment.py -- \
        --blend out/demo/humanoid_morph.blend [--out DIR] [--prefix P] [--bone head] [--toward=-y] \
        [--size 1600] [--zip build/polypipe_blender.zip | --no-install]

The .blend is one written by scripts/demo_group.py.  Per model, the feature is the mesh vertex farthest
along ``--toward`` (the bone's direction, or a world axis) among those nearest to bone ``--bone``; the poly-pipe vertex moved (the same
index on every model: the layout is shared) is the one whose farthest model has it nearest to its
feature.  Writes ``DIR/P_alignment.png`` (defaults: the .blend's folder and stem): top row before, bottom
row after, one column per model, quads coloured by patch, the feature as a red ball, the poly-pipe vertex
as a blue one.  Prints per model how far the nearest quad vertex is from the feature before and after,
then ``wrote <absolute path>``.  The .blend itself is not changed.
"""

import argparse
import os
import sys

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_script  # noqa: E402  (scripts/blender_script.py)
import demo_blender  # noqa: E402  (sandbox, add-on install)
import render_group  # noqa: E402  (the group's objects, shooting a picture)
import render_views as rv  # noqa: E402  (materials, edges, render settings)

PREFIX = "render_alignment.py: "
AXES = {"x": 0, "y": 1, "z": 2}
FEATURE_RGBA = (0.85, 0.05, 0.05, 1.0)
CORNER_RGBA = (0.05, 0.25, 0.9, 1.0)


def parse_args(argv):
    p = argparse.ArgumentParser(prog="scripts/render_alignment.py")
    p.add_argument("--blend", required=True, help="a .blend written by scripts/demo_group.py")
    p.add_argument("--out", default="", help="output folder (default: the .blend's folder)")
    p.add_argument("--prefix", default="", help="file name prefix (default: the .blend's stem)")
    p.add_argument("--bone", default="head", help="bone whose part of the mesh holds the feature")
    p.add_argument("--toward", default="bone", help="where the feature is farthest: 'bone' (along the "
                   "bone, from head to tail: the tip of a snout) or a world axis [-]x, y or z (-y: the "
                   "front of the demo's models, e.g. the nose of a humanoid)")
    p.add_argument("--size", type=int, default=1600, help="longer side of the picture in pixels")
    p.add_argument("--zip", default=os.path.join(demo_blender.ROOT, "build", "polypipe_blender.zip"),
                   help="packaged add-on (scripts/package_addon.sh)")
    p.add_argument("--no-install", action="store_true",
                   help="use the add-on already enabled in this Blender (no sandbox, no install)")
    args = p.parse_args(argv)
    axis = args.toward.lstrip("+-")
    args.direction = None
    if args.toward != "bone":
        if axis not in AXES:
            p.error("--toward must be 'bone' or x, y or z with an optional sign, not %r" % args.toward)
        args.direction = np.zeros(3)
        args.direction[AXES[axis]] = -1.0 if args.toward.startswith("-") else 1.0
    return args


def world_vertices(obj):
    return rv.world_points([obj])


def bone_segment(arm, name):
    W = arm.matrix_world
    b = arm.data.bones[name]
    return np.array(W @ b.head_local), np.array(W @ b.tail_local)


def nearest_on_segment(X, h, t):
    d = t - h
    s = np.clip((X - h) @ d / max(float(d @ d), 1e-30), 0.0, 1.0)
    return h + s[..., None] * d


def feature_point(mesh, arm, bone_name, direction):
    """The vertex of ``mesh`` farthest along ``direction`` (None: along the bone) among those nearer to
    bone ``bone_name`` of ``arm`` than to any other bone (world coordinates)."""
    if arm is None or bone_name not in arm.data.bones:
        raise rv.RenderError("'%s' has no armature with a bone '%s'" % (mesh.name, bone_name))
    X = world_vertices(mesh)
    names = [b.name for b in arm.data.bones]
    dist = [np.linalg.norm(X - nearest_on_segment(X, *bone_segment(arm, n)), axis=1) for n in names]
    mine = X[np.argmin(np.array(dist), axis=0) == names.index(bone_name)]
    if not len(mine):
        raise rv.RenderError("no vertex of '%s' lies nearest to bone '%s'" % (mesh.name, bone_name))
    if direction is None:
        h, t = bone_segment(arm, bone_name)
        direction = t - h
    return mine[np.argmax(mine @ direction)]


def nearest_distance(obj, point):
    return float(np.linalg.norm(world_vertices(obj) - point, axis=1).min())


def move_vertex(pipe, index, point):
    """Move poly-pipe vertex ``index`` to the world ``point``, as the artist does in Edit Mode."""
    pipe.data.vertices[index].co = pipe.matrix_world.inverted() @ Vector(point)
    pipe.data.update()


def ball(name, point, radius, rgba):
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=radius, matrix=Matrix.Translation(point))
    bm.to_mesh(me)
    bm.free()
    for poly in me.polygons:
        poly.use_smooth = True
    me.materials.append(rv._material(name, rgba))
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    obj.show_in_front = True
    return obj


def keep_within(obj, center, radius):
    """Delete the vertices of ``obj`` (its own mesh data) farther than ``radius`` from the world point
    ``center``."""
    far = np.linalg.norm(world_vertices(obj) - center, axis=1) > radius
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.verts.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.verts[i] for i in np.flatnonzero(far)], context='VERTS')
    bm.to_mesh(obj.data)
    bm.free()


def median_edge(obj):
    """In ``obj``'s own frame, where its modifiers work."""
    X = np.empty(3 * len(obj.data.vertices))
    obj.data.vertices.foreach_get("co", X)
    X = X.reshape(-1, 3)
    ends = np.empty(2 * len(obj.data.edges), dtype=np.int32)
    obj.data.edges.foreach_get("vertices", ends)
    ends = ends.reshape(-1, 2)
    return float(np.median(np.linalg.norm(X[ends[:, 0]] - X[ends[:, 1]], axis=1))) if len(ends) else 0.0


def close_up(quads, corner, feature, offset, radius):
    """The part of ``quads`` within ``radius`` of the feature (patch colours, edges), moved by ``offset``,
    with the feature as a red ball (half sunk into the surface) and the poly-pipe vertex as a smaller blue
    one in front: once aligned, a blue dot in a red ring.  Returns the objects shown."""
    obj = bpy.data.objects.new(quads.name + ".close_up", quads.data.copy())
    bpy.context.scene.collection.objects.link(obj)
    obj.matrix_world = Matrix.Translation(offset) @ quads.matrix_world
    keep_within(obj, np.array(feature) + np.array(offset), radius)
    obj.data.materials.clear()
    rv.style_parts(obj, "polypipe_patch", alpha=1.0)
    mark = ball(obj.name + ".feature", Vector(feature) + offset, radius * 0.035, FEATURE_RGBA)
    mark.show_in_front = False
    return [obj, rv.edge_object(obj, thickness=0.05 * median_edge(obj)), mark,
            ball(obj.name + ".corner", Vector(corner) + offset, radius * 0.018, CORNER_RGBA)]


def shared_corner(rows, features):
    """The poly-pipe vertex (the same index on every model) whose farthest model has it nearest to its
    feature, in units of that model's bounding-box diagonal: the reference's nearest vertex can lie on
    the side of another model's neck, and dragging it across a face folds the patches there."""
    gaps = [np.linalg.norm(world_vertices(pipe) - f, axis=1) / render_group.diagonal(m)
            for (m, _a, pipe, _q), f in zip(rows, features)]
    return int(np.argmin(np.max(gaps, axis=0)))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    args = parse_args(argv)
    code = demo_blender.rerun_unless_ready(__file__, argv, args)
    if code is not None:
        return code
    if not os.path.isfile(args.blend):
        raise rv.RenderError("%s not found (make it with scripts/demo_group.py)" % args.blend)
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    out_dir, prefix = rv.output_place(args, "render_alignment.py")
    scene = bpy.context.scene
    _morph, rows = render_group.find_group()
    reference = scene.polypipe.group_reference
    features = [feature_point(m, a, args.bone, args.direction) for m, a, _p, _q in rows]
    index = shared_corner(rows, features)
    radius = 0.12 * render_group.model_size(rows)
    spacing = 2.2 * radius
    # look at the reference's feature from outside, toward its bone; models side by side in the picture
    view = Vector(nearest_on_segment(features[reference], *bone_segment(rows[reference][1], args.bone))
                  - features[reference]).normalized()
    R = rv.camera_frame(view)
    right, up = R.col[0], R.col[1]
    shown = []

    def add_row(row):
        for i, ((_m, _a, pipe, quads), f) in enumerate(zip(rows, features)):
            corner = world_vertices(pipe)[index]
            offset = i * spacing * right - row * spacing * up - Vector(f)
            shown.extend(close_up(quads, corner, f, offset, radius))

    before = [nearest_distance(q, f) for (_m, _a, _p, q), f in zip(rows, features)]
    add_row(0)
    for (_m, _a, pipe, _q), f in zip(rows, features):
        move_vertex(pipe, index, f)
    try:
        bpy.ops.polypipe.quadrangulate_group('EXEC_DEFAULT')
    except RuntimeError as exc:   # the operator's ERROR report
        raise rv.RenderError(str(exc)) from None
    _morph, rows = render_group.find_group()
    add_row(1)
    for (m, _a, _p, q), f, b in zip(rows, features, before):
        size = render_group.diagonal(m)
        print(PREFIX + "%s: nearest quad vertex to the feature %.2f%% of the model's bounding-box diagonal "
              "away before, %.4f%% after" % (m.name, 100 * b / size, 100 * nearest_distance(q, f) / size))

    render_group.only(shown)
    cam = bpy.data.objects.new("render camera", bpy.data.cameras.new("render camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    points = rv.world_points(shown[0::4])
    lo, hi = rv.extents(points, R)
    aspect = min(max((hi[0] - lo[0]) / max(hi[1] - lo[1], 1e-12), 0.5), 3.0)
    rv.setup_render(scene, args.size, aspect)
    rv.place_camera(cam, points, view, aspect, margin=0.03)
    path = os.path.join(out_dir, prefix + "_alignment.png")
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    if not os.path.isfile(path):
        raise rv.RenderError("rendering wrote no %s" % path)
    print("wrote %s" % path, flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, (rv.RenderError, demo_blender.DemoError), PREFIX)
