"""Operators of compatible groups: edit the group list, quadrangulate the group (one quad layout for all
models, a morph object), keyframe the morph sequence.  Errors are reported with ``self.report`` naming
the model (and bone); the source meshes and armatures are only read."""

import bpy

from . import engine, group, operators


class _GroupOperator:
    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "polypipe")


def _armature_of(mesh, context):
    """The armature deforming or parenting ``mesh``, else the one selected armature, else None."""
    arm = operators.deforming_armature(mesh)
    if arm is None:
        arms = [o for o in (context.selected_objects or ()) if o.type == 'ARMATURE']
        arm = arms[0] if len(arms) == 1 else None
    return arm


class POLYPIPE_OT_group_add(_GroupOperator, bpy.types.Operator):
    """Add the selected meshes (each with the armature deforming it, or the selected armature) to the
    group; with no mesh selected, an empty row to fill in"""
    bl_idname = "polypipe.group_add"
    bl_label = "Add to Group"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.polypipe
        listed = {row.mesh for row in settings.group if row.mesh is not None}
        meshes = [o for o in (context.selected_objects or ()) if o.type == 'MESH' and o not in listed
                  and not operators.is_quads_result(o) and not group.is_morph(o)
                  and "polypipe_source" not in o]
        for mesh in sorted(meshes, key=lambda o: o.name) or [None]:
            row = settings.group.add()
            if mesh is not None:
                row.mesh = mesh
                row.armature = _armature_of(mesh, context)
        settings.group_index = len(settings.group) - 1
        return {'FINISHED'}


class POLYPIPE_OT_group_remove(_GroupOperator, bpy.types.Operator):
    """Remove the selected row from the group"""
    bl_idname = "polypipe.group_remove"
    bl_label = "Remove from Group"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.polypipe
        i = settings.group_index
        if not 0 <= i < len(settings.group):
            self.report({'WARNING'}, "PolyPipe: no group row selected")
            return {'CANCELLED'}
        settings.group.remove(i)
        if settings.group_reference > i or settings.group_reference >= len(settings.group):
            settings.group_reference = max(0, settings.group_reference - 1)
        settings.group_index = min(i, max(0, len(settings.group) - 1))
        return {'FINISHED'}


class POLYPIPE_OT_group_set_reference(_GroupOperator, bpy.types.Operator):
    """Make the selected row the reference: the model whose poly-pipe layout the others follow and whose
    quad mesh is the morph object's basis"""
    bl_idname = "polypipe.group_set_reference"
    bl_label = "Set as Reference"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.polypipe
        if not 0 <= settings.group_index < len(settings.group):
            self.report({'WARNING'}, "PolyPipe: no group row selected")
            return {'CANCELLED'}
        settings.group_reference = settings.group_index
        return {'FINISHED'}


class POLYPIPE_OT_quadrangulate_group(operators.JobOperator, _GroupOperator, bpy.types.Operator):
    """Quadrangulate every model of the group with the reference's quad layout: identical faces on all
    ("<mesh>.quads" each, with the source's vertex groups), editable poly-pipes ("<mesh>.polypipe": moved
    vertices are kept on the next run) and a morph object with one shape key per model. The sources are
    left unchanged. Esc or right-click cancels"""
    bl_idname = "polypipe.quadrangulate_group"
    bl_label = "Quadrangulate Group"
    bl_options = {'REGISTER', 'UNDO'}

    def _prepare(self, context):
        operators.leave_edit_mode(context)
        settings = context.scene.polypipe
        pairs, ref, models = group.read_group(settings)
        options = engine.check_options(settings.quad_options())
        weights = group.read_weights(pairs, settings) if settings.transfer_vertex_groups \
            else [([], None)] * len(pairs)
        if settings.make_morph and settings.animate_morph and len(pairs) > 1 \
                and settings.morph_frame_end <= settings.morph_frame_start:
            raise operators.TargetError("the morph sequence's end frame (%d) must come after its start "
                                        "frame (%d)" % (settings.morph_frame_end, settings.morph_frame_start))
        names = [(mesh.name, arm.name) for mesh, arm in pairs]

        def work(progress):
            return engine.quadrangulate_compatible(models, ref, options=options, progress=progress)
        keep = (names, ref, models, weights, options)
        return "quadrangulating a group of %d models" % len(pairs), work, keep

    def _store(self, context, results, keep):
        names, ref, models, weights, options = keep
        settings = context.scene.polypipe
        quads = group.store_results(context, names, ref, models, results, weights, options)
        message = "PolyPipe: %d models, %d quads each (identical faces)" % (len(quads), len(results[0]["quads"]))
        if settings.make_morph:
            arm = bpy.data.objects.get(names[ref][1]) if settings.transfer_vertex_groups else None
            obj = group.morph_object(context, quads, ref, armature=arm, align=settings.align_morph)
            if settings.animate_morph:
                group.animate_morph(obj, settings.morph_frame_start, settings.morph_frame_end)
            message += "; morph '%s' with %d shape key(s)" % (obj.name, len(quads) - 1)
        return message


class POLYPIPE_OT_animate_morph(_GroupOperator, bpy.types.Operator):
    """Keyframe the morph object's shape keys to go through its models in group order over the frame
    range of the panel (replaces its earlier shape-key animation)"""
    bl_idname = "polypipe.animate_morph"
    bl_label = "Keyframe Morph Sequence"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.polypipe
        obj = context.active_object
        if not group.is_morph(obj):
            obj = next((o for o in bpy.data.objects if group.is_morph(o)), None)
        if obj is None:
            self.report({'ERROR'}, "PolyPipe: no morph object: run Quadrangulate Group first")
            return {'CANCELLED'}
        try:
            group.animate_morph(obj, settings.morph_frame_start, settings.morph_frame_end)
        except ValueError as exc:
            self.report({'ERROR'}, "PolyPipe: %s: %s" % (obj.name, exc))
            return {'CANCELLED'}
        self.report({'INFO'}, "PolyPipe: %s: %d models over frames %d-%d"
                    % (obj.name, len(group.morph_models(obj)), settings.morph_frame_start,
                       settings.morph_frame_end))
        return {'FINISHED'}


_classes = (POLYPIPE_OT_group_add, POLYPIPE_OT_group_remove, POLYPIPE_OT_group_set_reference,
            POLYPIPE_OT_quadrangulate_group,
            POLYPIPE_OT_animate_morph)


register, unregister = bpy.utils.register_classes_factory(_classes)
