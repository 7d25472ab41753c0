"""PolyPipe operators: build the poly-pipe, import/export skeleton JSON, import OFF/OBJ/PLY meshes.

Every failure is reported with ``self.report({'ERROR'}, ...)`` and the operator returns {'CANCELLED'};
the source mesh and armature are only read.
"""

import os
import traceback

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import bridge, engine, native


class TargetError(ValueError):
    pass


def _is_result(obj):
    return obj is not None and bridge.RESULT_TAG in obj


def _pick(context, type_, what):
    """The active object if of ``type_``, else the single selected object of that type."""
    active = context.view_layer.objects.active
    if active is not None and active.type == type_ and not _is_result(active):
        return active
    selected = [o for o in (context.selected_objects or ()) if o.type == type_ and not _is_result(o)]
    if len(selected) == 1:
        return selected[0]
    if len(selected) > 1:
        raise TargetError("several %s objects are selected (%s); pick one in the PolyPipe panel"
                          % (what, ", ".join(sorted(o.name for o in selected))))
    return None


def _typed(obj, type_, what):
    if obj.type != type_:
        raise TargetError("'%s' is not a %s object" % (obj.name, what))
    return obj


def _named(name, type_, what):
    obj = bpy.data.objects.get(name)
    if obj is None:
        raise TargetError("no object named '%s'" % name)
    return _typed(obj, type_, what)


def resolve_mesh(context, name=""):
    if name:
        return _named(name, 'MESH', "mesh")
    settings = context.scene.polypipe
    if settings.mesh is not None:
        return _typed(settings.mesh, 'MESH', "mesh")
    return _pick(context, 'MESH', "mesh")


def resolve_armature(context, name="", mesh=None):
    if name:
        return _named(name, 'ARMATURE', "armature")
    settings = context.scene.polypipe
    if settings.armature is not None:
        return _typed(settings.armature, 'ARMATURE', "armature")
    arm = _pick(context, 'ARMATURE', "armature")
    if arm is None and mesh is not None:
        # the armature deforming the mesh, if exactly one
        arms = {m.object for m in mesh.modifiers if m.type == 'ARMATURE' and m.object is not None}
        if mesh.parent is not None and mesh.parent.type == 'ARMATURE':
            arms.add(mesh.parent)
        if len(arms) == 1:
            arm = arms.pop()
    return arm


def error_message(exc):
    """A one-line message for the UI."""
    msg = str(exc).strip() or type(exc).__name__
    bone = getattr(exc, "bone", "")
    if bone and bone not in msg:
        msg += " (bone '%s')" % bone
    try:
        mod = native.load() if native.available() else None
    except Exception:  # pragma: no cover - never let message building fail
        mod = None
    if mod is not None and isinstance(exc, getattr(mod, "CancelledError", ())):
        return "PolyPipe: cancelled"
    if isinstance(exc, (engine.InputError, bridge.BridgeError, TargetError, native.NativeModuleError)):
        return msg if msg.startswith("PolyPipe") else "PolyPipe: " + msg
    if mod is not None and isinstance(exc, getattr(mod, "PolyPipeError", ())):
        return "PolyPipe: " + msg
    if isinstance(exc, (OSError, ValueError)):
        return "PolyPipe: " + msg
    return "PolyPipe: internal error (%s: %s); see the system console" % (type(exc).__name__, msg)


def _report_exception(op, exc):
    known = (engine.InputError, bridge.BridgeError, TargetError, native.NativeModuleError, OSError)
    mod = native.load() if native.available() else None
    if not isinstance(exc, known) and not (mod is not None and isinstance(exc, mod.PolyPipeError)):
        traceback.print_exc()
    op.report({'ERROR'}, error_message(exc))
    return {'CANCELLED'}


class _Progress:
    """Progress callback driving the window manager's progress cursor (no-op in background)."""

    STEPS = 1000

    def __init__(self, context):
        self.wm = context.window_manager
        self.active = (self.wm is not None and getattr(context, "window", None) is not None
                       and not bpy.app.background)
        self.stage = ""
        if self.active:
            self.wm.progress_begin(0, self.STEPS)

    def __call__(self, stage, fraction):
        self.stage = stage
        if self.active:
            try:
                f = min(max(float(fraction), 0.0), 1.0)
            except (TypeError, ValueError):
                f = 0.0
            self.wm.progress_update(int(f * self.STEPS))
        return True

    def end(self):
        if self.active:
            self.wm.progress_end()
            self.active = False


class POLYPIPE_OT_build_polypipe(bpy.types.Operator):
    """Inflate the armature's bones inside the mesh into a quad poly-pipe (a new object; the source is
    left unchanged)"""
    bl_idname = "polypipe.build_polypipe"
    bl_label = "Build Poly-Pipe"
    bl_options = {'REGISTER', 'UNDO'}

    mesh_name: StringProperty(name="Mesh", default="", options={'SKIP_SAVE'},
                              description="Mesh object (empty: panel setting, else the active mesh)")
    armature_name: StringProperty(name="Armature", default="", options={'SKIP_SAVE'},
                                  description="Armature object (empty: panel setting, else a selected "
                                              "armature)")

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "polypipe")

    def execute(self, context):
        settings = context.scene.polypipe
        progress = None
        try:
            mesh = resolve_mesh(context, self.mesh_name)
            if mesh is None:
                raise TargetError("no mesh: pick one in the PolyPipe panel or make a mesh active")
            arm = resolve_armature(context, self.armature_name, mesh)
            if arm is None:
                raise TargetError("no armature: pick one in the PolyPipe panel or select an armature")
            V, F = bridge.mesh_to_arrays(mesh, use_modifiers=settings.use_modifiers)
            bones = bridge.armature_to_bones(arm, mesh)
            progress = _Progress(context)
            result = engine.build_polypipe(V, F, bones, model=mesh.name,
                                           merge_tolerance=settings.merge_tolerance, progress=progress)
            obj = bridge.quads_to_object(mesh, result, armature=arm)
        except Exception as exc:  # noqa: BLE001 - everything becomes a report, never a traceback dialog
            return _report_exception(self, exc)
        finally:
            if progress is not None:
                progress.end()
        s = engine.summary(result)
        self.report({'INFO'}, "PolyPipe: %s: %d vertices, %d quads, genus %d, %d ring(s)"
                    % (obj.name, s["vertices"], s["quads"], s["genus"], s["rings"]))
        return {'FINISHED'}


def _default_json_name(context):
    try:
        arm = resolve_armature(context)
    except TargetError:
        arm = None
    mesh = context.scene.polypipe.mesh
    base = (mesh.name if mesh is not None else None) or (arm.name if arm is not None else "skeleton")
    return bpy.path.clean_name(base) + ".json"


class POLYPIPE_OT_export_skeleton_json(bpy.types.Operator, ExportHelper):
    """Write the armature's rest-pose bones as PolyPipe skeleton JSON"""
    bl_idname = "polypipe.export_skeleton_json"
    bl_label = "Export Skeleton JSON"
    bl_options = {'REGISTER'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})
    armature_name: StringProperty(name="Armature", default="",
                                  description="Armature object (empty: panel setting, else the active "
                                              "or selected armature)")
    mesh_name: StringProperty(name="Mesh", default="",
                              description="Mesh whose local frame the coordinates are written in "
                                          "(empty: the panel's mesh)")
    use_mesh_frame: BoolProperty(name="Mesh Coordinates", default=True,
                                 description="Write coordinates in the mesh's local frame (as the mesh "
                                             "file has them); off: world coordinates")
    model: StringProperty(name="Model", default="",
                          description="Model name stored in the file (empty: the mesh's name)")

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = _default_json_name(context)
        return ExportHelper.invoke(self, context, event)

    def execute(self, context):
        try:
            arm = resolve_armature(context, self.armature_name)
            if arm is None:
                raise TargetError("no armature to export: make one active or pick it in the panel")
            mesh = None
            if self.use_mesh_frame:
                mesh = resolve_mesh(context, self.mesh_name) if self.mesh_name else \
                    context.scene.polypipe.mesh
            model = self.model or (mesh.name if mesh is not None else arm.name)
            bones = bridge.armature_to_bones(arm, mesh)
            engine.save_skeleton(self.filepath, bones, model)
        except Exception as exc:  # noqa: BLE001
            return _report_exception(self, exc)
        frame = ("mesh '%s'" % mesh.name) if mesh is not None else "world"
        self.report({'INFO'}, "PolyPipe: wrote %d bones of '%s' (%s coordinates) to %s"
                    % (len(bones), arm.name, frame, self.filepath))
        return {'FINISHED'}


class POLYPIPE_OT_import_skeleton_json(bpy.types.Operator, ImportHelper):
    """Create an armature from a PolyPipe skeleton JSON file"""
    bl_idname = "polypipe.import_skeleton_json"
    bl_label = "Import Skeleton JSON"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})
    use_mesh_frame: BoolProperty(name="Mesh Coordinates", default=True,
                                 description="Read coordinates in the local frame of the mesh (the "
                                             "armature follows the mesh's transform); off: world")
    mesh_name: StringProperty(name="Mesh", default="",
                              description="Mesh whose frame to use (empty: the panel's mesh, else the "
                                          "active mesh)")
    set_as_target: BoolProperty(name="Use for Building", default=True,
                                description="Make the new armature the panel's armature")

    def execute(self, context):
        try:
            data = engine.load_skeleton(self.filepath)
            mesh = resolve_mesh(context, self.mesh_name) if self.use_mesh_frame else None
            stem = os.path.splitext(os.path.basename(self.filepath))[0]
            name = (data.get("model") or stem) + ".skeleton"
            obj = bridge.bones_to_armature(data["bones"], name=name, mesh_obj=mesh, context=context)
        except Exception as exc:  # noqa: BLE001
            return _report_exception(self, exc)
        if self.set_as_target:
            context.scene.polypipe.armature = obj
            if mesh is not None and context.scene.polypipe.mesh is None:
                context.scene.polypipe.mesh = mesh
        frame = ("mesh '%s'" % mesh.name) if mesh is not None else "world"
        self.report({'INFO'}, "PolyPipe: created '%s' with %d bones (%s coordinates)"
                    % (obj.name, len(data["bones"]), frame))
        return {'FINISHED'}


MESH_FILE_EXTENSIONS = (".off", ".obj", ".ply")


class POLYPIPE_OT_import_mesh_file(bpy.types.Operator, ImportHelper):
    """Import an OFF, OBJ or PLY mesh with PolyPipe's own reader (triangulated, in the file's
    coordinates) as a new mesh object"""
    bl_idname = "polypipe.import_mesh_file"
    bl_label = "Import Mesh (PolyPipe)"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".off"
    filter_glob: StringProperty(default="*.off;*.obj;*.ply", options={'HIDDEN'})
    object_name: StringProperty(name="Name", default="", options={'SKIP_SAVE'},
                                description="Name of the new object (empty: the file name without "
                                            "extension)")
    set_as_target: BoolProperty(name="Use for Building", default=True,
                                description="Make the new mesh the panel's mesh")

    def execute(self, context):
        try:
            path = bpy.path.abspath(self.filepath)
            if not path or not os.path.isfile(path):
                raise TargetError("no mesh file '%s'" % self.filepath)
            if os.path.splitext(path)[1].lower() not in MESH_FILE_EXTENSIONS:
                raise TargetError("'%s': unsupported mesh file type (use %s)"
                                  % (os.path.basename(path), ", ".join(MESH_FILE_EXTENSIONS)))
            stem = os.path.splitext(os.path.basename(path))[0]
            name = self.object_name or stem
            V, F = engine.read_mesh(path)
            V, F = engine.check_mesh(V, F, model=name)
            obj = bridge.new_mesh_object(name, V, F, context=context)
        except Exception as exc:  # noqa: BLE001
            return _report_exception(self, exc)
        for o in context.selected_objects or ():
            o.select_set(False)
        context.view_layer.objects.active = obj
        obj.select_set(True)
        if self.set_as_target:
            context.scene.polypipe.mesh = obj
        self.report({'INFO'}, "PolyPipe: imported '%s' (%d vertices, %d triangles) from %s"
                    % (obj.name, len(V), len(F), path))
        return {'FINISHED'}


def _menu_import(self, _context):
    self.layout.operator(POLYPIPE_OT_import_mesh_file.bl_idname, text="PolyPipe Mesh (.off/.obj/.ply)")


_classes = (POLYPIPE_OT_build_polypipe, POLYPIPE_OT_export_skeleton_json, POLYPIPE_OT_import_skeleton_json,
            POLYPIPE_OT_import_mesh_file)


def register():
    for cls in _classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
