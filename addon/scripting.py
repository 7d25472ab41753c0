"""Scripting API for background Blender: import models with their skeletons, quadrangulate a compatible
group into per-model quad meshes and a morph object, all without the UI.  A batch over a folder::

    # blender -b --python batch.py
    import bpy
    import polypipe_blender.scripting as pp
    rows = pp.find_models("data/skeletons/humanoid", "data/meshes")   # [(name, mesh, skeleton)]
    pp.import_models(rows)                                             # objects + the group list
    out = pp.quadrangulate_group(reference="man", target_quads=4000, frames=(1, 120))
    print(out["morph"].name, [o.name for o in out["quads"]])
    bpy.ops.wm.save_as_mainfile(filepath="/tmp/humanoid_morph.blend")

Each call runs the same operators as the panel (``polypipe.quadrangulate_group`` ...), so the results are
the same objects; a failure raises :class:`ScriptError` with the operator's message (naming the model and
bone).  See docs/addon.md, "Scripting API".
"""

import os

import bpy
from mathutils import Matrix

from . import bridge, engine, group, operators

__all__ = ["ScriptError", "MESH_EXTENSIONS", "find_models", "import_model", "import_models",
           "automatic_weights", "quadrangulate_group"]

MESH_EXTENSIONS = (".off", ".obj", ".ply")


class ScriptError(RuntimeError):
    """A PolyPipe step failed; the message is the operator's report."""


def find_models(skeleton_folder, mesh_folder=None):
    """``[(name, mesh_path, skeleton_path)]``, sorted by name: every ``<name>.json`` skeleton in
    ``skeleton_folder`` with a mesh ``<name>.off|.obj|.ply`` in ``mesh_folder`` (default: the same
    folder).  Skeletons without a mesh are left out."""
    mesh_folder = mesh_folder or skeleton_folder
    rows = []
    for entry in sorted(os.listdir(skeleton_folder)):
        name, ext = os.path.splitext(entry)
        if ext.lower() != ".json":
            continue
        for mext in MESH_EXTENSIONS:
            mesh = os.path.join(mesh_folder, name + mext)
            if os.path.isfile(mesh):
                rows.append((name, mesh, os.path.join(skeleton_folder, entry)))
                break
    return rows


def import_model(mesh_path, skeleton_path, name=None, matrix_world=None, context=None):
    """A mesh object read by the core's reader and its armature from skeleton JSON (in the mesh file's
    coordinates): ``(mesh, armature)``, named ``name`` and ``name + ".rig"``."""
    name = name or os.path.splitext(os.path.basename(mesh_path))[0]
    V, F = engine.check_mesh(*engine.read_mesh(mesh_path), model=name)
    mesh = bridge.new_mesh_object(name, V, F, matrix_world=matrix_world, context=context)
    bones = engine.load_skeleton(skeleton_path)["bones"]
    arm = bridge.bones_to_armature(bones, name=name + ".rig", mesh_obj=mesh, context=context)
    return mesh, arm


def import_models(rows, spacing=1.2, context=None):
    """Import ``rows`` (from :func:`find_models`) side by side along X (gaps of ``spacing - 1`` times each
    model's width) and make them the scene's group list.  Returns ``[(mesh, armature)]``."""
    context = context or bpy.context
    settings = context.scene.polypipe
    settings.group.clear()
    pairs, x = [], 0.0
    for name, mesh_path, skeleton_path in rows:
        mesh, arm = import_model(mesh_path, skeleton_path, name=name, context=context)
        V = bridge.mesh_vertices(mesh.data)
        place = Matrix.Translation((x - float(V[:, 0].min()), 0.0, 0.0))
        mesh.matrix_world = place
        arm.matrix_world = place
        x += spacing * float(V[:, 0].max() - V[:, 0].min())
        row = settings.group.add()
        row.mesh, row.armature = mesh, arm
        pairs.append((mesh, arm))
    return pairs


HEAT_SIZE = 10.0   # model size (world units) at which automatic weights are computed


def automatic_weights(mesh, armature, context=None):
    """Rig ``mesh`` to ``armature`` with Blender's automatic (bone heat) weights, as *Ctrl P > With
    Automatic Weights* does (this changes ``mesh``: it gets vertex groups, an Armature modifier and the
    armature as parent).  Returns the number of vertices left without any weight.

    Bone heat fails on small models ("failed to find solution", every weight 0; CGAL's man is 1 unit
    tall), so both objects are scaled up to about HEAT_SIZE for the call and put back after it."""
    context = context or bpy.context
    for o in context.selected_objects:
        o.select_set(False)
    mesh.select_set(True)
    armature.select_set(True)
    context.view_layer.objects.active = armature
    saved = mesh.matrix_world.copy(), armature.matrix_world.copy()
    size = max(mesh.dimensions)
    up = Matrix.Scale(HEAT_SIZE / size, 4) if 0.0 < size < HEAT_SIZE else Matrix()
    mesh.matrix_world = up @ saved[0]
    armature.matrix_world = up @ saved[1]
    try:
        bpy.ops.object.parent_set(type='ARMATURE_AUTO')
    finally:
        armature.matrix_world = saved[1]
        context.view_layer.update()
        mesh.matrix_world = saved[0]
    _names, W = bridge.vertex_group_weights(mesh, use_modifiers=False)
    return len(mesh.data.vertices) if W is None else int((W.sum(axis=1) <= 0.0).sum())


def _reference_row(settings, reference):
    if isinstance(reference, str):
        names = [row.mesh.name if row.mesh else "" for row in settings.group]
        if reference not in names:
            raise ScriptError("PolyPipe: no model '%s' in the group (%s)" % (reference, ", ".join(names)))
        return names.index(reference)
    return int(reference)


def quadrangulate_group(reference=0, frames=None, morph=True, align=True, vertex_groups=True, context=None,
                        **options):
    """Run Quadrangulate Group on the scene's group list.

    ``reference``: row index or model name; ``frames``: ``(start, end)`` keyframes the morph sequence
    (None: no animation); ``morph``, ``align``, ``vertex_groups``: make the morph object, align the shapes
    onto the reference, transfer skin weights;
    ``options``: scene settings of the Quadrangulate panel (``target_quads``, ``use_target_edge_length``
    and ``target_edge_length``, ``smoothing_iterations``, ``compute_metrics``, ``distance_samples``,
    ``merge_tolerance``, ``hinge_corner_turn``, ``use_modifiers``).  Returns ``{"quads": [objects in group order],
    "polypipes": [...], "morph": object or None}``."""
    context = context or bpy.context
    settings = context.scene.polypipe
    for key, value in options.items():
        if key not in settings.bl_rna.properties.keys() or key.startswith("group"):
            raise ScriptError("PolyPipe: unknown setting %r" % key)
        setattr(settings, key, value)
    settings.group_reference = _reference_row(settings, reference)
    settings.make_morph = bool(morph)
    settings.align_morph = bool(align)
    settings.transfer_vertex_groups = bool(vertex_groups)
    settings.animate_morph = frames is not None
    if frames is not None:
        settings.morph_frame_start, settings.morph_frame_end = (int(f) for f in frames)
    try:
        bpy.ops.polypipe.quadrangulate_group('EXEC_DEFAULT')
    except RuntimeError as exc:   # the operator's ERROR report
        raise ScriptError(str(exc).replace("Error: ", "", 1).strip()) from None
    names = [row.mesh.name for row in settings.group]
    ref_name = names[settings.group_reference]
    found = bpy.data.objects.get(ref_name + group.MORPH_SUFFIX)
    return {"quads": [bpy.data.objects[n + operators.QUADS_SUFFIX] for n in names],
            "polypipes": [bpy.data.objects[n + bridge.RESULT_SUFFIX] for n in names],
            "morph": found if morph and group.is_morph(found) else None}
