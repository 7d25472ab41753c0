"""Blender data <-> numpy arrays and bone dicts (the only module besides the UI that touches bpy data).

Frames: a mesh is exported in its object's local coordinates (the coordinates of the mesh file).  An
armature's rest-pose bones are exported in the *mesh's* local frame:
``mesh.matrix_world^-1 @ armature.matrix_world @ bone.head_local``.  Importing reverses that, so a skeleton
JSON written for a mesh file lines up with that mesh wherever its object is placed.

Nothing here changes the source mesh or armature (beyond loading pending edit-mode changes into them).
"""

import bpy
import numpy as np
from mathutils import Matrix

RESULT_SUFFIX = ".polypipe"
RESULT_TAG = "polypipe_source"      # custom property marking objects made by a PolyPipe run
LAYOUT_TAG = "polypipe_layout"      # on a poly-pipe object: the group reference it follows ("" for its own)
PLACED_ATTRIBUTE = "polypipe_placed"    # point attribute: where the core put each poly-pipe vertex
PINNED_ATTRIBUTE = "polypipe_pinned"    # point attribute: 1 where the artist placed the vertex
COUNT_KEYS = ("polypipe_vertices", "polypipe_quads", "polypipe_genus", "polypipe_rings")
# Blender 3.4 keeps the vertex indices of loops and loop triangles as unsigned ints: foreach_get/_set
# copy a buffer of that type at once and convert any other item by item (refined_elephant's 88,000
# triangles: 14 ms with int32, 2 ms with uint32). Indices stay far below 2^31, so a uint32 array
# viewed as int32 holds the same numbers.
INDEX_DTYPE = np.uint32


class BridgeError(ValueError):
    """Blender data that cannot be converted; the message names the object/bone."""


def _matrix_np(m):
    return np.array([list(row) for row in m], dtype=np.float64)


def _load_edit_mode(obj):
    if obj.mode == 'EDIT':
        obj.update_from_editmode()


# ------------------------------------------------------------------------------------------ meshes

def mesh_to_arrays(obj, use_modifiers=True, depsgraph=None):
    """Triangulated geometry of a mesh object in its local frame: ``(V float64 (n,3), F int32 (m,3))``.

    ``use_modifiers``: evaluate modifiers/shape keys (via the depsgraph); otherwise the base mesh.  Works
    on a temporary copy (``to_mesh``); the object's data is untouched."""
    if obj is None or obj.type != 'MESH':
        raise BridgeError("'%s' is not a mesh object" % getattr(obj, "name", obj))
    _load_edit_mode(obj)
    if use_modifiers:
        if depsgraph is None:
            depsgraph = bpy.context.evaluated_depsgraph_get()
        owner = obj.evaluated_get(depsgraph)
        me = owner.to_mesh()
    else:
        owner = obj
        me = obj.to_mesh()
    try:
        if me is None:
            raise BridgeError("mesh '%s' has no geometry" % obj.name)
        if hasattr(me, "calc_loop_triangles"):
            me.calc_loop_triangles()
        n = len(me.vertices)
        m = len(me.loop_triangles)
        co = np.empty(n * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        tri = np.empty(m * 3, dtype=INDEX_DTYPE)
        me.loop_triangles.foreach_get("vertices", tri)
    finally:
        owner.to_mesh_clear()
    if m == 0:
        raise BridgeError("mesh '%s' has no faces" % obj.name)
    return co.astype(np.float64).reshape(n, 3), tri.view(np.int32).reshape(m, 3)


def mesh_vertices(me):
    """Vertex coordinates of a Mesh datablock (or of a shape key block): float64 (n, 3)."""
    points = me.vertices if hasattr(me, "vertices") else me.data
    co = np.empty(len(points) * 3, dtype=np.float32)
    points.foreach_get("co", co)
    return co.astype(np.float64).reshape(-1, 3)


def mesh_data_snapshot(mesh):
    """Raw arrays of a Mesh datablock (vertex coordinates, loops, polygons, edges) for comparisons."""
    def grab(coll, attr, dtype, width):
        a = np.empty(len(coll) * width, dtype=dtype)
        coll.foreach_get(attr, a)
        return a
    return {
        "co": grab(mesh.vertices, "co", np.float32, 3),
        "loop_vertex": grab(mesh.loops, "vertex_index", np.int32, 1),
        "poly_start": grab(mesh.polygons, "loop_start", np.int32, 1),
        "poly_total": grab(mesh.polygons, "loop_total", np.int32, 1),
        "edges": grab(mesh.edges, "vertices", np.int32, 2),
    }


def _fill_mesh(me, vertices, faces_flat, starts, sizes):
    me.vertices.add(len(vertices))
    me.vertices.foreach_set("co", np.ascontiguousarray(vertices, dtype=np.float32).ravel())
    me.loops.add(len(faces_flat))
    me.loops.foreach_set("vertex_index", np.ascontiguousarray(faces_flat, dtype=INDEX_DTYPE))
    me.polygons.add(len(starts))
    me.polygons.foreach_set("loop_start", np.ascontiguousarray(starts, dtype=np.int32))
    if bpy.app.version < (4, 0, 0):
        # read-only since 4.0, where face sizes follow from loop_start
        me.polygons.foreach_set("loop_total", np.ascontiguousarray(sizes, dtype=np.int32))
    me.update(calc_edges=True)


def new_mesh_data(name, vertices, faces):
    """A new Mesh datablock from ``vertices`` (n,3) and ``faces`` (an (m,k) array or a list of index lists)."""
    V = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        k = faces.shape[1]
        flat = faces.astype(np.int32).ravel()
        starts = np.arange(0, len(flat), k, dtype=np.int32)
        sizes = np.full(len(faces), k, dtype=np.int32)
    else:
        faces = [list(f) for f in faces]
        sizes = np.array([len(f) for f in faces], dtype=np.int32)
        flat = np.array([i for f in faces for i in f], dtype=np.int32)
        starts = (np.cumsum(sizes) - sizes).astype(np.int32)
    if len(flat) and flat.min() < 0:     # as uint32 it would index far past the vertices
        raise BridgeError("mesh '%s': negative vertex index in the faces" % name)
    me = bpy.data.meshes.new(name)
    _fill_mesh(me, V, flat, starts, sizes)
    return me


def _target_collection(source, collection, context):
    if collection is not None:
        return collection
    if source is not None and source.users_collection:
        return source.users_collection[0]
    context = context or bpy.context
    return context.collection or context.scene.collection


def new_mesh_object(name, vertices, faces, collection=None, matrix_world=None, context=None):
    """A new mesh object (always a new object) linked to ``collection`` (default: the active one)."""
    me = new_mesh_data(name, vertices, faces)
    obj = bpy.data.objects.new(name, me)
    _target_collection(None, collection, context).objects.link(obj)
    if matrix_world is not None:
        obj.matrix_world = Matrix(matrix_world)
    return obj


def put_mesh_object(obj, name, me, source, collection=None, context=None):
    """Give ``obj`` (an earlier result, or None for a new object called ``name``) the new mesh data ``me``,
    freeing its old data, and place it like ``source`` (its world matrix, no parent, in its first
    collection unless ``collection``).  If this fails, nothing new is left behind (``me`` included)."""
    created = None
    try:
        if obj is None:
            obj = created = bpy.data.objects.new(name, me)
            _target_collection(source, collection, context).objects.link(obj)
        else:
            old = obj.data
            obj.data = me
            if old is not None and old.users == 0:
                bpy.data.meshes.remove(old)
            if not obj.users_collection:
                _target_collection(source, collection, context).objects.link(obj)
    except BaseException:
        if created is not None:
            bpy.data.objects.remove(created)
        bpy.data.meshes.remove(me)
        raise
    if me.name != name and name not in bpy.data.meshes:
        me.name = name
    obj.parent = None
    obj.matrix_world = source.matrix_world.copy()
    return obj


def result_name(source):
    return source.name + RESULT_SUFFIX


def find_result_object(source):
    """The object a previous run made for ``source`` (by name and tag), or None."""
    obj = bpy.data.objects.get(result_name(source))
    if obj is not None and obj.type == 'MESH' and RESULT_TAG in obj:
        return obj
    return None


def quads_to_object(source, result, armature=None, collection=None, context=None, layout="", pinned=()):
    """Store a build result as the mesh object ``"<source>.polypipe"``.

    If a result object of an earlier run exists, its mesh data is replaced (no duplicate objects).
    The object gets the source's world matrix, a face attribute ``polypipe_part`` (int), point
    attributes ``polypipe_center`` (vector), ``polypipe_placed`` (the vertex positions as made, to see
    later which ones the artist moved) and ``polypipe_pinned`` (1 at the ``pinned`` vertex indices: placed
    by the artist), and custom properties with the counts and ``polypipe_layout`` (``layout``: the group
    reference whose layout it follows, "" for its own)."""
    V = np.asarray(result["vertices"], dtype=np.float64).reshape(-1, 3)
    Q = np.asarray(result["quads"], dtype=np.int32).reshape(-1, 4)
    name = result_name(source)
    me = new_mesh_data(name, V, Q)
    part = result.get("face_part")
    if part is not None and len(part) == len(me.polygons):
        attr = me.attributes.new("polypipe_part", 'INT', 'FACE')
        attr.data.foreach_set("value", np.ascontiguousarray(part, dtype=np.int32))
    centers = result.get("centers")
    if centers is not None and len(centers) == len(me.vertices):
        attr = me.attributes.new("polypipe_center", 'FLOAT_VECTOR', 'POINT')
        attr.data.foreach_set("vector", np.ascontiguousarray(centers, dtype=np.float32).ravel())
    attr = me.attributes.new(PLACED_ATTRIBUTE, 'FLOAT_VECTOR', 'POINT')
    attr.data.foreach_set("vector", np.ascontiguousarray(V, dtype=np.float32).ravel())
    flags = np.zeros(len(V), dtype=np.int32)
    flags[np.asarray(list(pinned), dtype=np.int64)] = 1
    me.attributes.new(PINNED_ATTRIBUTE, 'INT', 'POINT').data.foreach_set("value", flags)

    obj = put_mesh_object(find_result_object(source), name, me, source, collection, context)
    obj[RESULT_TAG] = source.name
    obj[LAYOUT_TAG] = layout
    obj["polypipe_armature"] = armature.name if armature is not None else ""
    obj["polypipe_vertices"] = len(me.vertices)
    obj["polypipe_quads"] = len(me.polygons)
    obj["polypipe_genus"] = int(result.get("genus", 0))
    obj["polypipe_rings"] = int(result.get("rings", 0))
    timings = result.get("timings") or {}
    try:
        obj["polypipe_seconds"] = float(sum(float(v) for v in timings.values()))
    except (TypeError, ValueError):
        pass
    return obj


def placed_vertices(pipe):
    """``{vertex index: [x, y, z]}`` of a poly-pipe object's vertices the artist placed (feature
    alignment): those moved away from where the core put them, and those pinned by an earlier run, at
    their current positions (in the source mesh's frame: the poly-pipe has the source's transform)."""
    _load_edit_mode(pipe)
    me = pipe.data
    n = len(me.vertices)
    placed = me.attributes.get(PLACED_ATTRIBUTE)
    if placed is None or len(placed.data) != n:
        return {}
    co = np.empty(n * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    made = np.empty(n * 3, dtype=np.float32)
    placed.data.foreach_get("vector", made)
    co, made = co.reshape(n, 3), made.reshape(n, 3)
    pinned = np.zeros(n, dtype=np.int32)
    flags = me.attributes.get(PINNED_ATTRIBUTE)
    if flags is not None and len(flags.data) == n:
        flags.data.foreach_get("value", pinned)
    # both arrays are float32 copies of the same float64 numbers unless the vertex was moved
    size = float(np.linalg.norm(made.max(axis=0) - made.min(axis=0))) if n else 0.0
    moved = np.linalg.norm(co - made, axis=1) > 1e-6 * size
    return {int(i): co[i].astype(np.float64).tolist() for i in np.flatnonzero(moved | (pinned != 0))}


# ---------------------------------------------------------------------------------- vertex groups

def vertex_group_weights(obj, use_modifiers=True, depsgraph=None):
    """The vertex groups (skin weights) of a mesh object on the same vertices as :func:`mesh_to_arrays`
    with the same arguments: ``(names list, weights float64 (n, k))``, 0 where a vertex is not in a group."""
    names = [g.name for g in obj.vertex_groups]
    if not names:
        return [], None
    _load_edit_mode(obj)
    if use_modifiers:
        owner = obj.evaluated_get(depsgraph or bpy.context.evaluated_depsgraph_get())
        me = owner.to_mesh()
    else:
        owner = obj
        me = obj.to_mesh()
    try:
        W = np.zeros((len(me.vertices), len(names)), dtype=np.float64)
        for v in me.vertices:
            for g in v.groups:
                if g.group < len(names):
                    W[v.index, g.group] = g.weight
    finally:
        owner.to_mesh_clear()
    return names, W


def set_vertex_groups(obj, names, weights, threshold=1e-6):
    """Replace the vertex groups of ``obj`` by ``names`` with ``weights`` (n, k); entries at or below
    ``threshold`` are left out."""
    obj.vertex_groups.clear()
    for k, name in enumerate(names):
        group = obj.vertex_groups.new(name=name)
        column = weights[:, k]
        for i in np.flatnonzero(column > threshold):
            group.add([int(i)], float(column[i]), 'REPLACE')


def set_shape_keys(obj, keys):
    """Give ``obj`` (with new mesh data: no keys yet) a basis and one relative shape key per
    ``(name, vertices (n, 3))`` of ``keys``; returns the key blocks after the basis."""
    obj.shape_key_add(name="Basis", from_mix=False)
    blocks = []
    for name, V in keys:
        kb = obj.shape_key_add(name=name, from_mix=False)
        if kb.name != name:
            raise BridgeError("shape key '%s': Blender cannot use this name (too long or duplicate)" % name)
        kb.data.foreach_set("co", np.ascontiguousarray(V, dtype=np.float32).ravel())
        blocks.append(kb)
    return blocks


def keyframe_shape_keys(obj, keyframes):
    """Replace the shape-key animation of ``obj`` by ``{key name: [(frame, value), ...]}``, linear
    between keyframes."""
    key = obj.data.shape_keys
    if key.animation_data is not None:
        key.animation_data_clear()
    for name, points in keyframes.items():
        kb = key.key_blocks[name]
        for frame, value in points:
            kb.value = value
            kb.keyframe_insert("value", frame=frame)
    if key.animation_data is not None and key.animation_data.action is not None:
        for fc in key.animation_data.action.fcurves:
            for kp in fc.keyframe_points:
                kp.interpolation = 'LINEAR'


# --------------------------------------------------------------------------------------- armatures

def frame_matrix(armature_obj, mesh_obj=None):
    """4x4 float64 matrix taking armature space to the mesh's local frame (world if ``mesh_obj`` is None)."""
    A = _matrix_np(armature_obj.matrix_world)
    if mesh_obj is None:
        return A
    W = _matrix_np(mesh_obj.matrix_world)
    if abs(np.linalg.det(W[:3, :3])) < 1e-12:
        raise BridgeError("mesh '%s' has a degenerate (zero-scale) transform" % mesh_obj.name)
    return np.linalg.solve(W, A)


def armature_to_bones(armature_obj, mesh_obj=None):
    """Rest-pose bones of an armature object as bone dicts in ``mesh_obj``'s local frame.

    ``parent`` is the parent bone's name ("" for roots); ``axis_head``/``axis_tail`` come from the
    bone properties ``polypipe_axis_head``/``polypipe_axis_tail``."""
    if armature_obj is None or armature_obj.type != 'ARMATURE':
        raise BridgeError("'%s' is not an armature object" % getattr(armature_obj, "name", armature_obj))
    _load_edit_mode(armature_obj)
    bones = armature_obj.data.bones
    if len(bones) == 0:
        raise BridgeError("armature '%s' has no bones" % armature_obj.name)
    M = frame_matrix(armature_obj, mesh_obj)
    n = len(bones)
    heads = np.empty(n * 3, dtype=np.float32)
    tails = np.empty(n * 3, dtype=np.float32)
    bones.foreach_get("head_local", heads)
    bones.foreach_get("tail_local", tails)

    def to_frame(p):
        p = p.reshape(n, 3).astype(np.float64)
        return p @ M[:3, :3].T + M[:3, 3]
    heads, tails = to_frame(heads), to_frame(tails)
    out = []
    for i, b in enumerate(bones):
        out.append({
            "name": b.name,
            "head": [float(x) for x in heads[i]],
            "tail": [float(x) for x in tails[i]],
            "parent": b.parent.name if b.parent is not None else "",
            "axis_head": bool(getattr(b, "polypipe_axis_head", False)),
            "axis_tail": bool(getattr(b, "polypipe_axis_tail", False)),
        })
    return out


def _same_point(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return float(np.linalg.norm(a - b)) <= 1e-7 * (1.0 + float(np.linalg.norm(b)))


def bones_to_armature(bones, name="Skeleton", mesh_obj=None, collection=None, context=None):
    """Create a new armature object from bone dicts.

    With ``mesh_obj`` the coordinates are read in that mesh's local frame (the armature object gets the
    mesh's world matrix); otherwise in world space.  A bone whose head equals its parent's tail is
    connected.  Temporarily enters edit mode on the new armature; the previous active object and mode
    are restored."""
    context = context or bpy.context
    bones = list(bones)
    if not bones:
        raise BridgeError("no bones to create")
    coll = _target_collection(mesh_obj, collection, context)
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    coll.objects.link(obj)
    if mesh_obj is not None:
        obj.matrix_world = mesh_obj.matrix_world.copy()

    view_layer = context.view_layer
    prev_active = view_layer.objects.active
    prev_mode = prev_active.mode if prev_active is not None else 'OBJECT'
    if prev_active is not None and prev_mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    view_layer.objects.active = obj
    ok = False
    try:
        bpy.ops.object.mode_set(mode='EDIT')
        ebs = arm.edit_bones
        by_name = {}
        for b in bones:
            eb = ebs.new(b["name"])
            if eb.name != b["name"]:
                raise BridgeError("bone '%s': Blender cannot use this name (too long or duplicate)"
                                  % b["name"])
            eb.head = b["head"]
            eb.tail = b["tail"]
            eb.polypipe_axis_head = bool(b.get("axis_head", False))
            eb.polypipe_axis_tail = bool(b.get("axis_tail", False))
            by_name[b["name"]] = (eb, b)
        for eb, b in by_name.values():
            parent = b.get("parent") or ""
            if parent:
                if parent not in by_name:
                    raise BridgeError("bone '%s': parent '%s' does not exist" % (b["name"], parent))
                peb, pb = by_name[parent]
                eb.parent = peb
                eb.use_connect = _same_point(b["head"], pb["tail"])
        bpy.ops.object.mode_set(mode='OBJECT')
        if len(arm.bones) != len(bones):
            lost = sorted(set(by_name) - set(arm.bones.keys()))
            raise BridgeError("Blender dropped zero-length bone(s): %s" % ", ".join(lost))
        for b in bones:
            bb = arm.bones[b["name"]]
            bb.polypipe_axis_head = bool(b.get("axis_head", False))
            bb.polypipe_axis_tail = bool(b.get("axis_tail", False))
        ok = True
    finally:
        if obj.mode != 'OBJECT':
            bpy.ops.object.mode_set(mode='OBJECT')
        if not ok:
            bpy.data.objects.remove(obj)
            bpy.data.armatures.remove(arm)
        view_layer.objects.active = prev_active
        if prev_active is not None and prev_mode != 'OBJECT':
            try:
                bpy.ops.object.mode_set(mode=prev_mode)
            except RuntimeError:
                pass
    return obj
