"""Sidebar UI: View3D > Sidebar > PolyPipe."""

import bpy

from . import bridge, group, native, operators


class _SidebarPanel:
    """Where the PolyPipe panels live: View3D > Sidebar > PolyPipe."""
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "PolyPipe"


class POLYPIPE_PT_main(_SidebarPanel, bpy.types.Panel):
    bl_label = "PolyPipe"
    bl_idname = "POLYPIPE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.polypipe
        col = layout.column(align=True)
        col.prop(settings, "mesh")
        col.prop(settings, "armature")
        layout.prop(settings, "merge_tolerance")
        layout.prop(settings, "hinge_corner_turn")
        layout.prop(settings, "use_modifiers")

        if not native.available():
            box = layout.box()
            box.alert = True
            box.label(text="Native module not found", icon='ERROR')
            box.label(text="See the system console / README")
        row = layout.row()
        row.scale_y = 1.4
        row.operator("polypipe.build_polypipe", icon='MOD_SKIN')

        row = layout.row(align=True)
        row.operator("polypipe.import_skeleton_json", text="Import JSON", icon='IMPORT')
        row.operator("polypipe.export_skeleton_json", text="Export JSON", icon='EXPORT')

        result = _result_object(context)
        if result is not None:
            box = layout.box()
            box.label(text=result.name, icon='MESH_GRID')
            grid = box.grid_flow(columns=2, align=True)
            for key, label in (("polypipe_vertices", "Vertices"), ("polypipe_quads", "Quads"),
                               ("polypipe_genus", "Genus"), ("polypipe_rings", "Rings")):
                grid.label(text=label)
                grid.label(text=str(result.get(key, "-")))
            if "polypipe_seconds" in result:
                grid.label(text="Time")
                grid.label(text="%.2f s" % float(result["polypipe_seconds"]))


def _source_mesh(context, obj, of_result):
    """The mesh whose results to show: with ``of_result``, the source ``obj`` (a PolyPipe result) was
    made from; else the panel's mesh, or the active object ``obj`` if that is a mesh."""
    if of_result:
        return bpy.data.objects.get(str(obj.get(bridge.RESULT_TAG, "")))
    mesh = context.scene.polypipe.mesh
    if mesh is None and obj is not None and obj.type == 'MESH':
        mesh = obj
    return mesh


def _result_object(context):
    """The poly-pipe to show: the active object if it is one, else that of the source of the active
    quadrangulation result, else that of the panel's mesh (or of the active mesh)."""
    obj = context.active_object
    is_quads = operators.is_quads_result(obj)
    if not is_quads and obj is not None and bridge.RESULT_TAG in obj:
        return obj
    source = _source_mesh(context, obj, is_quads)
    return bridge.find_result_object(source) if source is not None else None


def _draw_job_and_run(layout, operator_idname):
    """The running job's stage and progress (either modal operator's), then the big run button."""
    job = operators.JobOperator.running
    if job is not None and not job.done():
        box = layout.box()
        box.label(text="%s: %d%%" % (job.stage, int(round(100.0 * job.fraction))), icon='TIME')
        box.label(text="Esc or right-click cancels")
    row = layout.row()
    row.scale_y = 1.4
    row.operator(operator_idname, icon='MOD_REMESH')


def _quads_object(context):
    """The quadrangulation result to show: the active object if it is one, else that of the panel's mesh
    (or of the active mesh)."""
    obj = context.active_object
    if operators.is_quads_result(obj):
        return obj
    # a poly-pipe: its source's quads
    source = _source_mesh(context, obj, obj is not None and bridge.RESULT_TAG in obj)
    return operators.find_quads_object(source) if source is not None else None


# (label, custom property, format); the fraction-of-diagonal distances are shown in percent
QUAD_RESULT_ROWS = (
    ("Quads", "polypipe_quads", "%d"),
    ("Vertices", "polypipe_vertices", "%d"),
    ("Genus", "polypipe_genus", "%d"),
    ("Param. Stretch (L2)", "polypipe_parameterization_stretch", "%.3f"),
    ("Quad Stretch (L2)", "polypipe_quad_mesh_stretch", "%.3f"),
    ("Hausdorff", "polypipe_hausdorff", "%.3f %%"),
    ("RMS Distance", "polypipe_rms", "%.3f %%"),
    ("Inverted Quads", "polypipe_inverted_quads", "%d"),
    ("Turned-over Quads", "polypipe_turned_over_quads", "%d"),
    ("Irregular Vertices", "polypipe_irregular_vertices", "%d"),
    ("Min Scaled Jacobian", "polypipe_min_scaled_jacobian", "%.3f"),
    ("Total Time", "polypipe_seconds", "%.2f s"),
)
PERCENT_KEYS = ("polypipe_hausdorff", "polypipe_rms")


def quad_result_rows(obj):
    """``[(label, text)]`` of the Result box for a quadrangulation result object (missing figures
    are left out)."""
    rows = []
    for label, key, fmt in QUAD_RESULT_ROWS:
        if key not in obj:
            continue
        value = obj[key]
        try:
            value = 100.0 * float(value) if key in PERCENT_KEYS else value
            text = fmt % value
        except (TypeError, ValueError):
            text = str(value)
        rows.append((label, text))
    return rows


class POLYPIPE_PT_quadrangulate(_SidebarPanel, bpy.types.Panel):
    bl_label = "Quadrangulate"
    bl_idname = "POLYPIPE_PT_quadrangulate"
    bl_parent_id = "POLYPIPE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.polypipe
        col = layout.column(align=True)
        row = col.row()
        row.enabled = not settings.use_target_edge_length
        row.prop(settings, "target_quads")
        row = col.row(align=True)
        row.prop(settings, "use_target_edge_length", text="")
        sub = row.row()
        sub.enabled = settings.use_target_edge_length
        sub.prop(settings, "target_edge_length")
        layout.prop(settings, "smoothing_iterations")
        layout.prop(settings, "compute_metrics")
        row = layout.row()
        row.enabled = settings.compute_metrics
        row.prop(settings, "distance_samples")

        _draw_job_and_run(layout, "polypipe.quadrangulate")

        obj = _quads_object(context)
        if obj is not None:
            box = layout.box()
            box.label(text="Result: " + obj.name, icon='MESH_GRID')
            grid = box.grid_flow(columns=2, align=True)
            for label, text in quad_result_rows(obj):
                grid.label(text=label)
                grid.label(text=text)
            if "polypipe_hausdorff" not in obj:
                box.label(text="Metrics not computed")


class POLYPIPE_UL_group(bpy.types.UIList):
    """A row of the group list: mesh, armature, and a mark on the reference."""

    def draw_item(self, context, layout, _data, item, _icon, _active_data, _active_prop, index=0):
        row = layout.row(align=True)
        ref = index == context.scene.polypipe.group_reference
        row.label(text="", icon='PINNED' if ref else 'DOT')
        row.prop(item, "mesh", text="")
        row.prop(item, "armature", text="")


def _morph_object(context):
    """The morph object to show: the active object if it is one, else the group reference's."""
    obj = context.active_object
    if group.is_morph(obj):
        return obj
    settings = context.scene.polypipe
    if 0 <= settings.group_reference < len(settings.group):
        mesh = settings.group[settings.group_reference].mesh
        if mesh is not None:
            found = bpy.data.objects.get(mesh.name + group.MORPH_SUFFIX)
            return found if group.is_morph(found) else None
    return None


class POLYPIPE_PT_group(_SidebarPanel, bpy.types.Panel):
    bl_label = "Compatible Group"
    bl_idname = "POLYPIPE_PT_group"
    bl_parent_id = "POLYPIPE_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.polypipe
        row = layout.row()
        row.template_list("POLYPIPE_UL_group", "", settings, "group", settings, "group_index", rows=3)
        col = row.column(align=True)
        col.operator("polypipe.group_add", icon='ADD', text="")
        col.operator("polypipe.group_remove", icon='REMOVE', text="")
        col.operator("polypipe.group_set_reference", icon='PINNED', text="")
        layout.label(text="Density and smoothing: Quadrangulate settings")
        layout.prop(settings, "adapt_counts")
        layout.prop(settings, "transfer_vertex_groups")
        layout.prop(settings, "make_morph")
        col = layout.column(align=True)
        col.enabled = settings.make_morph
        col.prop(settings, "align_morph")
        col.prop(settings, "animate_morph")
        row = col.row(align=True)
        row.enabled = settings.animate_morph
        row.prop(settings, "morph_frame_start")
        row.prop(settings, "morph_frame_end")

        _draw_job_and_run(layout, "polypipe.quadrangulate_group")

        obj = _morph_object(context)
        if obj is not None:
            box = layout.box()
            box.label(text="Morph: " + obj.name, icon='SHAPEKEY_DATA')
            models = group.morph_models(obj)
            box.label(text="%d models, %d quads" % (len(models), len(obj.data.polygons)))
            box.operator("polypipe.animate_morph", icon='KEYFRAME')
        layout.label(text="Move poly-pipe vertices onto features and rerun:")
        layout.label(text="the quads follow, all models stay compatible.")


class POLYPIPE_PT_bone_axes(_SidebarPanel, bpy.types.Panel):
    bl_label = "Bone Axes"
    bl_idname = "POLYPIPE_PT_bone_axes"
    bl_parent_id = "POLYPIPE_PT_main"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == 'ARMATURE' and context.active_bone is not None

    def draw(self, context):
        layout = self.layout
        bone = context.active_bone  # an EditBone in edit mode, a Bone otherwise
        layout.label(text=bone.name, icon='BONE_DATA')
        col = layout.column(align=True)
        col.prop(bone, "polypipe_axis_head")
        col.prop(bone, "polypipe_axis_tail")
        layout.label(text="Mark two bone ends per branching node,")
        layout.label(text="or none for the most collinear pair.")


_classes = (POLYPIPE_PT_main, POLYPIPE_PT_quadrangulate, POLYPIPE_UL_group, POLYPIPE_PT_group,
            POLYPIPE_PT_bone_axes)


register, unregister = bpy.utils.register_classes_factory(_classes)
