"""Compatible groups in Blender: the scene's (mesh, armature) pairs read as engine models, and a group
run's results written back -- per model its quad mesh ``"<mesh>.quads"`` (with the source's vertex groups)
and its editable poly-pipe ``"<mesh>.polypipe"``, and the morph object ``"<reference>.morph"``: the
reference's quad mesh with one shape key per other model, optionally keyframed through the models and
bound to the reference armature.  The sources are only read."""

import json

import bpy
import numpy as np

from . import bridge, engine, morph, operators

MORPH_SUFFIX = ".morph"
MORPH_KIND = "morph"
ARMATURE_MODIFIER = "PolyPipe Armature"


def group_pairs(settings):
    """``([(mesh, armature)], reference index)`` of the group list, checked (names the row at fault)."""
    rows = list(settings.group)
    if len(rows) < 2:
        raise operators.TargetError("a group needs at least two (mesh, armature) pairs (it has %d): add "
                                    "them in the Group list" % len(rows))
    pairs, seen = [], set()
    for i, row in enumerate(rows, 1):
        mesh, arm = row.mesh, row.armature
        if mesh is None:
            raise operators.TargetError("group row %d has no mesh" % i)
        if arm is None:
            raise operators.TargetError("model '%s' (group row %d) has no armature" % (mesh.name, i))
        if operators.is_quads_result(mesh) or bridge.RESULT_TAG in mesh or is_morph(mesh):
            raise operators.TargetError("model '%s' (group row %d) is a PolyPipe result; pick its source "
                                        "mesh" % (mesh.name, i))
        if mesh.name in seen:
            raise operators.TargetError("model '%s' is in the group twice (row %d)" % (mesh.name, i))
        seen.add(mesh.name)
        pairs.append((mesh, arm))
    ref = settings.group_reference
    if not 0 <= ref < len(pairs):
        raise operators.TargetError("the reference row %d is not in the group (rows 1..%d)"
                                    % (ref + 1, len(pairs)))
    return pairs, ref


def read_group(settings):
    """``(pairs, reference, models)``: ``models`` are ``engine.quadrangulate_compatible`` dicts, with the
    vertices the artist placed on poly-pipes that follow this reference's layout."""
    pairs, ref = group_pairs(settings)
    layout = pairs[ref][0].name
    models = []
    for mesh, arm in pairs:
        V, F, bones = operators.read_targets(mesh, arm, settings)
        models.append({"name": mesh.name, "vertices": V, "triangles": F, "bones": bones,
                       "placed_vertices": operators.placed_vertices(mesh, layout)})
    return pairs, ref, models


def read_weights(pairs, settings):
    """Per model ``(group names, weights (n, k) or None)`` on the vertices the run reads."""
    return [bridge.vertex_group_weights(mesh, use_modifiers=settings.use_modifiers) for mesh, _ in pairs]


def transferred_weights(model, result, weights):
    """The source's per-vertex ``weights`` at the quad mesh's vertices: each lies on the source surface,
    so its weights are the barycentric blend of its triangle's corners."""
    faces, bary = engine.locate_on_surface(model["vertices"], model["triangles"], result["vertices"],
                                           model["name"])
    return engine.interpolate_on_surface(model["triangles"], faces, bary, weights)


def store_results(context, names, reference, models, results, weights, options):
    """Write each model's quad mesh (with its vertex groups, if ``weights`` has them) and poly-pipe
    (following the reference's layout, its placed vertices pinned); returns the quad objects."""
    layout = names[reference][0]
    objects = []
    for (mesh_name, arm_name), model, result, (groups, W) in zip(names, models, results, weights):
        mesh = operators.existing_object(mesh_name)
        arm = bpy.data.objects.get(arm_name)
        obj = operators.quads_to_object(mesh, result, armature=arm, options=options, context=context)
        bridge.quads_to_object(mesh, result["polypipe"], armature=arm, context=context, layout=layout,
                               pinned=sorted(model["placed_vertices"]))
        if groups:
            bridge.set_vertex_groups(obj, groups, transferred_weights(model, result, W))
        objects.append(obj)
    return objects


def is_morph(obj):
    return obj is not None and obj.get("polypipe_kind") == MORPH_KIND


def morph_object(context, quads, reference, armature=None, align=True):
    """The morph object ``"<reference source>.morph"`` from a group's quad objects ``quads`` (same faces):
    basis the reference's, one shape key per other model named after its source mesh, the reference's
    vertex groups and, with ``armature``, an Armature modifier bound to it.  With ``align`` each model's
    shape is first brought onto the reference by its best similarity transform (``morph.similarity``;
    stored per model in the JSON property ``polypipe_alignments``), so the keys blend shapes, not file
    frames.  An earlier morph object of the same name gets the new data."""
    ref = quads[reference]
    source = operators.existing_object(ref[bridge.RESULT_TAG])
    name = source.name + MORPH_SUFFIX
    me = ref.data.copy()
    me.name = name
    previous = bpy.data.objects.get(name)
    obj = bridge.put_mesh_object(previous if is_morph(previous) else None, name, me, source,
                                 context=context)
    models = [q[bridge.RESULT_TAG] for q in quads]
    basis = bridge.mesh_vertices(ref.data)
    keys, alignments = [], {}
    for i, (model, q) in enumerate(zip(models, quads)):
        V = bridge.mesh_vertices(q.data)
        M = morph.similarity(V, basis) if align and i != reference else np.eye(4)
        alignments[model] = M.tolist()
        if i != reference:
            keys.append((model, morph.apply_matrix(M, V)))
    bridge.set_shape_keys(obj, keys)
    groups, weights = bridge.vertex_group_weights(ref, use_modifiers=False)
    bridge.set_vertex_groups(obj, groups, weights)
    obj["polypipe_kind"] = MORPH_KIND
    obj["polypipe_models"] = json.dumps(models)
    obj["polypipe_reference"] = models[reference]
    obj["polypipe_alignments"] = json.dumps(alignments)
    mod = obj.modifiers.get(ARMATURE_MODIFIER)
    if armature is not None:
        if mod is None:
            mod = obj.modifiers.new(ARMATURE_MODIFIER, 'ARMATURE')
        mod.object = armature
    elif mod is not None:
        obj.modifiers.remove(mod)
    return obj


def morph_alignments(obj):
    """``{model: 4x4 array}``: the similarity each model's quad mesh went through to become its key."""
    return {k: np.array(v) for k, v in json.loads(obj.get("polypipe_alignments", "{}")).items()}


def morph_models(obj):
    """The model names of a morph object, in group order."""
    return json.loads(obj.get("polypipe_models", "[]"))


def animate_morph(obj, frame_start, frame_end):
    """Keyframe the morph object's shape keys to show its models in group order from ``frame_start`` to
    ``frame_end`` (linear blends in between)."""
    reference = obj.get("polypipe_reference", "")
    visits = [None if m == reference else m for m in morph_models(obj)]
    bridge.keyframe_shape_keys(obj, morph.sequence_keyframes(visits, frame_start, frame_end))
