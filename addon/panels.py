"""Sidebar UI: View3D > Sidebar > PolyPipe."""

import bpy

from . import bridge, native


class POLYPIPE_PT_main(bpy.types.Panel):
    bl_label = "PolyPipe"
    bl_idname = "POLYPIPE_PT_main"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "PolyPipe"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.polypipe
        col = layout.column(align=True)
        col.prop(settings, "mesh")
        col.prop(settings, "armature")
        layout.prop(settings, "merge_tolerance")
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


def _result_object(context):
    obj = context.active_object
    if obj is not None and bridge.RESULT_TAG in obj:
        return obj
    mesh = context.scene.polypipe.mesh
    if mesh is None and obj is not None and obj.type == 'MESH':
        mesh = obj
    return bridge.find_result_object(mesh) if mesh is not None else None


class POLYPIPE_PT_bone_axes(bpy.types.Panel):
    bl_label = "Bone Axes"
    bl_idname = "POLYPIPE_PT_bone_axes"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "PolyPipe"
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


_classes = (POLYPIPE_PT_main, POLYPIPE_PT_bone_axes)


def register():
    for cls in _classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
