"""Render front/side/back pictures of a poly-pipe over its mesh (background Blender, Workbench engine).

    blender -b --factory-startup out/demo/man_polypipe.blend --python-exit-code 1 \
        --python scripts/render_views.py -- [--out DIR] [--views front,side,back] [--size 1024] [--prefix P]

The .blend is one written by scripts/demo_blender.py (any .blend with a PolyPipe result object works: the
object tagged ``polypipe_source``, its source mesh and the armature named in ``polypipe_armature``).
Writes ``DIR/<prefix>_<view>.png`` (defaults: the .blend's folder and file stem) and prints
``wrote <absolute path>`` per picture.  The .blend itself is not changed.

Picture: the mesh as a light, semi-transparent surface; the poly-pipe's quads colored by part
(semi-transparent) with dark edges; the armature's bones as orange sticks drawn in front.  Views follow
Blender's conventions (front looks along +Y, side ("right") along -X, back along -Y; Z up), each with an
orthographic camera framing the whole model.
"""

import argparse
import os
import sys

import bpy
import bmesh
import numpy as np
from mathutils import Matrix, Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_script  # noqa: E402  (scripts/blender_script.py)

PREFIX = "render_views.py: "
RESULT_TAG = "polypipe_source"
# view name -> direction the camera looks along (world), camera up is +Z
VIEWS = {
    "front": Vector((0.0, 1.0, 0.0)),
    "back": Vector((0.0, -1.0, 0.0)),
    "side": Vector((-1.0, 0.0, 0.0)),      # right side view
    "left": Vector((1.0, 0.0, 0.0)),
    "top": Vector((0.0, 0.0, -1.0)),
}
SURFACE_RGBA = (0.80, 0.82, 0.86, 0.22)
PIPE_ALPHA = 0.78
EDGE_RGBA = (0.03, 0.03, 0.05, 1.0)
BONE_RGBA = (1.0, 0.45, 0.0, 1.0)


class RenderError(RuntimeError):
    pass


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="scripts/render_views.py")
    p.add_argument("--out", default="", help="output folder (default: the .blend's folder)")
    p.add_argument("--views", default="front,side,back",
                   help="comma-separated, from: %s" % ", ".join(VIEWS))
    p.add_argument("--size", type=int, default=1024, help="longer side of the pictures in pixels")
    p.add_argument("--prefix", default="", help="file name prefix (default: the .blend's stem)")
    p.add_argument("--polypipe", default="", help="result object to show (default: the first one)")
    args = p.parse_args(argv)
    args.views = [v.strip() for v in args.views.split(",") if v.strip()]
    bad = [v for v in args.views if v not in VIEWS]
    if bad or not args.views:
        p.error("unknown view(s) %s (known: %s)" % (", ".join(bad), ", ".join(VIEWS)))
    if args.size < 16:
        p.error("--size must be at least 16")
    return args


# ----------------------------------------------------------------------------------------- materials

def _material(name, rgba):
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = rgba
    mat.roughness = 0.7
    mat.metallic = 0.0
    return mat


def _object_material(obj, mat):
    """Show ``obj`` with ``mat`` only (object-linked slots: the mesh data is not touched)."""
    n = max(len(obj.material_slots), 1)
    if not obj.material_slots:
        obj.data.materials.append(None)
    for slot in obj.material_slots:
        slot.link = 'OBJECT'
        slot.material = mat
    return n


def _palette(n):
    import colorsys
    out = []
    for i in range(max(n, 1)):
        h = (0.08 + i * 0.618033988749895) % 1.0
        out.append(colorsys.hsv_to_rgb(h, 0.55 + 0.25 * ((i // 3) % 2), 0.95 - 0.15 * ((i // 2) % 2)))
    return out


def style_parts(obj, attribute="polypipe_part", alpha=PIPE_ALPHA):
    """Colors per face label (the demo's materials if present, else from the face attribute
    ``attribute``: equal labels get equal colors on every object), with ``alpha``."""
    me = obj.data
    mats = [m for m in me.materials if m is not None]
    if not mats:
        n = len(me.polygons)
        part = np.zeros(n, dtype=np.int32)
        attr = me.attributes.get(attribute)
        if attr is not None and attr.domain == 'FACE' and n:
            attr.data.foreach_get("value", part)
        me.materials.clear()
        colors = _palette(int(part.max()) + 1 if n else 1)
        used = np.unique(part)
        for label in used:
            rgb = colors[int(label)]
            me.materials.append(_material("render part %d" % label, (rgb[0], rgb[1], rgb[2], 1.0)))
        if n:
            me.polygons.foreach_set("material_index", np.searchsorted(used, part).astype(np.int32))
    for slot in obj.material_slots:
        src = slot.material
        if src is not None:
            c = src.diffuse_color
            slot.link = 'OBJECT'
            slot.material = _material("render " + src.name, (c[0], c[1], c[2], alpha))
    obj.display_type = 'TEXTURED'
    obj.show_in_front = False
    obj.hide_render = False


def edge_object(pipe, thickness):
    """A copy of the poly-pipe whose edges are thin solid bars (Wireframe modifier)."""
    obj = bpy.data.objects.new(pipe.name + ".render_edges", pipe.data.copy())
    bpy.context.scene.collection.objects.link(obj)
    obj.matrix_world = pipe.matrix_world.copy()
    obj.data.materials.clear()
    obj.data.materials.append(_material("render edges", EDGE_RGBA))
    mod = obj.modifiers.new("edges", 'WIREFRAME')
    mod.thickness = thickness
    mod.use_replace = True
    mod.use_even_offset = True
    mod.use_relative_offset = False
    mod.use_boundary = True
    mod.offset = 0.0
    return obj


def bone_object(arm, radius):
    """Render geometry for the armature's rest-pose bones: a stick per bone, a ball per joint."""
    bm = bmesh.new()
    M = arm.matrix_world
    joints = []
    for b in arm.data.bones:
        h = M @ b.head_local
        t = M @ b.tail_local
        d = t - h
        length = d.length
        if length <= 1e-12:
            continue
        rot = d.normalized().to_track_quat('Z', 'Y').to_matrix().to_4x4()
        mat = Matrix.Translation((h + t) / 2.0) @ rot
        bmesh.ops.create_cone(bm, cap_ends=True, cap_tris=False, segments=12, radius1=radius,
                              radius2=radius * 0.6, depth=length, matrix=mat)
        joints.extend((h, t))
    seen = []
    for p in joints:
        if any((p - q).length < radius * 0.5 for q in seen):
            continue
        seen.append(p)
        bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=radius * 1.7,
                                  matrix=Matrix.Translation(p))
    me = bpy.data.meshes.new(arm.name + ".render_bones")
    bm.to_mesh(me)
    bm.free()
    for poly in me.polygons:
        poly.use_smooth = True
    obj = bpy.data.objects.new(me.name, me)
    bpy.context.scene.collection.objects.link(obj)
    me.materials.append(_material("render bones", BONE_RGBA))
    obj.show_in_front = True
    return obj


# -------------------------------------------------------------------------------------------- camera

def world_points(objs):
    pts = []
    for o in objs:
        if o.type == 'MESH' and len(o.data.vertices) < 500000:
            co = np.empty(len(o.data.vertices) * 3, dtype=np.float64)
            o.data.vertices.foreach_get("co", co)
            co = co.reshape(-1, 3)
            W = np.array(o.matrix_world, dtype=np.float64)
            pts.append(co @ W[:3, :3].T + W[:3, 3])
        else:
            W = o.matrix_world
            pts.append(np.array([list(W @ Vector(c)) for c in o.bound_box], dtype=np.float64))
    return np.concatenate(pts, axis=0)


def camera_frame(direction):
    """Rotation (3x3) of a camera looking along ``direction`` with +Z (or +Y for top views) up."""
    fwd = direction.normalized()
    up = Vector((0.0, 0.0, 1.0)) if abs(fwd.z) < 0.99 else Vector((0.0, 1.0, 0.0))
    right = fwd.cross(up).normalized()
    up = right.cross(fwd).normalized()
    # camera looks along its local -Z, local +Y is up, local +X is right
    return Matrix((right, up, -fwd)).transposed()


def extents(points, R):
    local = points @ np.array(R, dtype=np.float64)     # rows: coordinates in the camera's axes
    lo, hi = local.min(axis=0), local.max(axis=0)
    return lo, hi


def place_camera(cam, points, direction, aspect, margin=0.08):
    R = camera_frame(direction)
    lo, hi = extents(points, R)
    w, h = hi[0] - lo[0], hi[1] - lo[1]
    depth = hi[2] - lo[2]
    c_local = Vector(((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, hi[2]))
    center = R @ c_local                                  # nearest plane's centre (camera +Z side)
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    cam.data.type = 'ORTHO'
    # ortho_scale is the larger image side
    need_w = w * (1.0 + 2 * margin)
    need_h = h * (1.0 + 2 * margin)
    cam.data.ortho_scale = max(need_w, need_h * aspect) if aspect >= 1.0 else max(need_w / aspect, need_h)
    dist = diag * 0.5 + 1e-3
    cam.data.clip_start = dist * 0.01
    cam.data.clip_end = dist + depth + diag
    cam.matrix_world = Matrix.Translation(center + R @ Vector((0.0, 0.0, dist))) @ R.to_4x4()


def image_aspect(points, views):
    """Width/height of the pictures: the widest model silhouette over the views, clamped to [0.5, 2]."""
    a = 0.0
    for v in views:
        lo, hi = extents(points, camera_frame(VIEWS[v]))
        a = max(a, (hi[0] - lo[0]) / max(hi[1] - lo[1], 1e-12))
    return min(max(a * 1.1, 0.5), 2.0)


# --------------------------------------------------------------------------------------------- scene

def find_objects(name=""):
    results = [o for o in bpy.data.objects if o.type == 'MESH' and RESULT_TAG in o]
    if name:
        results = [o for o in results if o.name == name]
    if not results:
        raise RenderError("no PolyPipe result object%s in %s (build one with scripts/demo_blender.py)"
                          % ((" named '%s'" % name) if name else "", bpy.data.filepath or "this scene"))
    pipe = sorted(results, key=lambda o: o.name)[0]
    mesh = bpy.data.objects.get(str(pipe[RESULT_TAG]))
    if mesh is None or mesh.type != 'MESH':
        raise RenderError("'%s': its source mesh '%s' is missing" % (pipe.name, pipe[RESULT_TAG]))
    arm = bpy.data.objects.get(str(pipe.get("polypipe_armature", "")))
    if arm is not None and arm.type != 'ARMATURE':
        arm = None
    return mesh, pipe, arm


def setup_render(scene, size, aspect):
    scene.render.engine = 'BLENDER_WORKBENCH'
    if aspect >= 1.0:
        scene.render.resolution_x, scene.render.resolution_y = size, max(16, int(round(size / aspect)))
    else:
        scene.render.resolution_x, scene.render.resolution_y = max(16, int(round(size * aspect))), size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = 'PNG'
    scene.render.image_settings.color_mode = 'RGB'
    scene.display_settings.display_device = 'sRGB'
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display.render_aa = '8'
    sh = scene.display.shading
    sh.light = 'STUDIO'
    sh.color_type = 'MATERIAL'
    sh.show_xray = False
    sh.show_shadows = False
    sh.show_cavity = False
    sh.show_object_outline = False
    sh.show_specular_highlight = True
    if scene.world is None:
        scene.world = bpy.data.worlds.new("render world")
    scene.world.color = (1.0, 1.0, 1.0)


def output_place(args, script):
    """``(folder, file prefix)`` of the pictures: ``args.out``/``args.prefix``, else the open .blend's
    folder and file stem (the folder is created)."""
    if not bpy.data.filepath and not args.out:
        raise RenderError("open a .blend first: blender -b FILE.blend --python scripts/%s" % script)
    out_dir = os.path.abspath(args.out or os.path.dirname(bpy.data.filepath))
    prefix = args.prefix or os.path.splitext(os.path.basename(bpy.data.filepath or "polypipe"))[0]
    os.makedirs(out_dir, exist_ok=True)
    return out_dir, prefix


def main():
    args = parse_args()
    out_dir, prefix = output_place(args, "render_views.py")

    scene = bpy.context.scene
    mesh, pipe, arm = find_objects(args.polypipe)
    for o in scene.objects:
        o.hide_render = True
    mesh.hide_render = False
    mesh.display_type = 'TEXTURED'
    mesh.show_in_front = False
    _object_material(mesh, _material("render surface", SURFACE_RGBA))
    style_parts(pipe)

    shown = [mesh, pipe]
    points = world_points(shown + ([arm] if arm is not None else []))
    diag = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0
    edge_object(pipe, thickness=diag * 0.0035)
    if arm is not None and len(arm.data.bones):
        bone_object(arm, radius=diag * 0.0045)

    aspect = image_aspect(points, args.views)
    setup_render(scene, args.size, aspect)
    cam = bpy.data.objects.new("render camera", bpy.data.cameras.new("render camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam

    written = []
    for view in args.views:
        place_camera(cam, points, VIEWS[view], aspect)
        path = os.path.join(out_dir, "%s_%s.png" % (prefix, view))
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        if not os.path.isfile(path):
            raise RenderError("rendering the %s view wrote no %s" % (view, path))
        written.append(path)
    for path in written:
        print("wrote %s" % path, flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, RenderError, PREFIX)
