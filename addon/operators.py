"""PolyPipe operators: build the poly-pipe, quadrangulate, import/export skeleton JSON, import OFF/OBJ/PLY
meshes.

Every failure is reported with ``self.report({'ERROR'}, ...)`` and the operator returns {'CANCELLED'};
the source mesh and armature are only read.
"""

import json
import os
import threading
import traceback

import bpy
import numpy as np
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
        arm = deforming_armature(mesh)
    return arm


def deforming_armature(mesh):
    """The armature deforming (modifier) or parenting ``mesh``, if exactly one, else None."""
    arms = {m.object for m in mesh.modifiers if m.type == 'ARMATURE' and m.object is not None}
    if mesh.parent is not None and mesh.parent.type == 'ARMATURE':
        arms.add(mesh.parent)
    return arms.pop() if len(arms) == 1 else None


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
        traceback.print_exception(type(exc), exc, exc.__traceback__)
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


class _TargetOperator:
    """Mix-in of the operators that read a mesh and an armature: their name properties and poll."""

    mesh_name: StringProperty(name="Mesh", default="", options={'SKIP_SAVE'},
                              description="Mesh object (empty: panel setting, else the active mesh)")
    armature_name: StringProperty(name="Armature", default="", options={'SKIP_SAVE'},
                                  description="Armature object (empty: panel setting, else a selected "
                                              "armature)")

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "polypipe")

    def _targets(self, context, source_only=False):
        """(mesh, armature) to work on; ``source_only``: refuse a quadrangulation result as the mesh."""
        mesh = resolve_mesh(context, self.mesh_name)
        if mesh is None:
            raise TargetError("no mesh: pick one in the PolyPipe panel or make a mesh active")
        if source_only and is_quads_result(mesh):
            raise TargetError("'%s' is a quadrangulation result; pick its source mesh" % mesh.name)
        arm = resolve_armature(context, self.armature_name, mesh)
        if arm is None:
            raise TargetError("no armature: pick one in the PolyPipe panel or select an armature")
        return mesh, arm


def read_targets(mesh, arm, settings):
    """The mesh's (V, F) arrays and the armature's bones in the mesh's frame."""
    V, F = bridge.mesh_to_arrays(mesh, use_modifiers=settings.use_modifiers)
    return V, F, bridge.armature_to_bones(arm, mesh)


class POLYPIPE_OT_build_polypipe(_TargetOperator, bpy.types.Operator):
    """Inflate the armature's bones inside the mesh into a quad poly-pipe (a new object; the source is
    left unchanged)"""
    bl_idname = "polypipe.build_polypipe"
    bl_label = "Build Poly-Pipe"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.polypipe
        progress = None
        try:
            mesh, arm = self._targets(context)
            V, F, bones = read_targets(mesh, arm, settings)
            progress = _Progress(context)
            result = engine.build_polypipe(V, F, bones, model=mesh.name,
                                           options=settings.polypipe_options(), progress=progress)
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


# ------------------------------------------------------------------------------------ quadrangulate

QUADS_SUFFIX = ".quads"
QUADS_KIND = "quads"            # value of the "polypipe_kind" custom property of quadrangulation results
PATCH_ATTRIBUTE = "polypipe_patch"
# custom properties written from engine.quad_metrics (prefixed "polypipe_"); removed before a re-run so
# a run without metrics leaves none of the previous run's figures behind
METRIC_KEYS = ("vertices", "quads", "patches", "genus", "seconds", "parameterization_stretch",
               "quad_mesh_stretch", "hausdorff", "rms", "inverted_quads", "turned_over_quads", "irregular_vertices",
               "min_scaled_jacobian", "mean_angle_deviation", "valid")


def is_cancelled(exc):
    """Whether ``exc`` is the core's CancelledError."""
    try:
        mod = native.load() if native.available() else None
    except Exception:  # noqa: BLE001
        return False
    return mod is not None and isinstance(exc, getattr(mod, "CancelledError", ()))


def quads_result_name(source):
    return source.name + QUADS_SUFFIX


def is_quads_result(obj):
    return obj is not None and obj.get("polypipe_kind") == QUADS_KIND


def find_quads_object(source):
    """The object an earlier quadrangulation of ``source`` made (by name and tag), or None."""
    obj = bpy.data.objects.get(quads_result_name(source))
    if obj is not None and obj.type == 'MESH' and is_quads_result(obj):
        return obj
    return None


def add_patch_attribute(me, quad_patch):
    """The face attribute ``polypipe_patch``: the poly-pipe quad (patch) each quad lies in."""
    if len(quad_patch) != len(me.polygons):
        raise RuntimeError("%d quad_patch entries for %d faces" % (len(quad_patch), len(me.polygons)))
    attr = me.attributes.new(PATCH_ATTRIBUTE, 'INT', 'FACE')
    attr.data.foreach_set("value", np.ascontiguousarray(quad_patch, dtype=np.int32))


def quads_to_object(source, result, armature=None, options=None, context=None):
    """Store an ``engine.quadrangulate`` result as the mesh object ``"<source>.quads"``.

    An earlier result object of ``source`` keeps its identity and gets new mesh data (the old data is
    freed); otherwise a new object is linked to the source's first collection.  The object gets the
    source's world matrix, the face attribute ``polypipe_patch`` (int: the poly-pipe quad each quad lies
    in), and custom properties: ``polypipe_source``, ``polypipe_armature``, ``polypipe_kind`` ("quads"),
    ``polypipe_<key>`` for every key of ``engine.quad_metrics`` (booleans as 0/1), ``polypipe_options``
    and ``polypipe_report`` (JSON text).  Nothing is left behind if this fails."""
    name = quads_result_name(source)
    metrics = engine.quad_metrics(result)
    me = bridge.new_mesh_data(name, result["vertices"], result["quads"])
    try:
        add_patch_attribute(me, result["quad_patch"])
    except BaseException:
        bpy.data.meshes.remove(me)
        raise
    obj = bridge.put_mesh_object(find_quads_object(source), name, me, source, context=context)
    obj[bridge.RESULT_TAG] = source.name
    obj["polypipe_kind"] = QUADS_KIND
    obj["polypipe_armature"] = armature.name if armature is not None else ""
    for key in METRIC_KEYS:
        if ("polypipe_" + key) in obj:
            del obj["polypipe_" + key]
    for key, value in metrics.items():
        obj["polypipe_" + key] = int(value) if isinstance(value, bool) else value
    obj["polypipe_options"] = json.dumps(options or {}, sort_keys=True)
    try:
        obj["polypipe_report"] = json.dumps(result.get("report") or {}, sort_keys=True)
    except (TypeError, ValueError):
        pass
    return obj


def _done_message(obj):
    msg = "PolyPipe: %s: %d vertices, %d quads" % (obj.name, obj["polypipe_vertices"], obj["polypipe_quads"])
    if "polypipe_hausdorff" in obj:
        msg += ", Hausdorff %.2f%%, %d inverted quad(s)" % (100.0 * obj["polypipe_hausdorff"],
                                                           obj["polypipe_inverted_quads"])
    return msg + ", %.1f s" % obj.get("polypipe_seconds", 0.0)


class Job:
    """``work(progress)`` run on a worker thread (it gets plain arrays; no bpy in the thread).

    ``stage``/``fraction`` follow the core's progress; :meth:`cancel` makes the next progress callback
    return False, so the core stops at its next safe point and the job ends with ``CancelledError`` in
    ``error``.  After :meth:`done` is true, exactly one of ``result`` and ``error`` is set."""

    def __init__(self, work, model="", options=None):
        self._work = work
        self.model = model
        self.options = dict(options or {})
        self.stage = "starting"
        self.fraction = 0.0
        self.result = None
        self.error = None
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="polypipe-job", daemon=True)

    def _progress(self, stage, fraction):
        self.stage = str(stage)
        try:
            self.fraction = min(max(float(fraction), 0.0), 1.0)
        except (TypeError, ValueError):
            pass
        return not self._cancel.is_set()

    def _run(self):
        try:
            self.result = self._work(self._progress)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            self.error = exc
        finally:
            self._work = None   # frees the input arrays

    def start(self):
        self._thread.start()
        return self

    def cancel(self):
        self._cancel.set()

    @property
    def cancel_requested(self):
        return self._cancel.is_set()

    @property
    def cancelled(self):
        return self.error is not None and is_cancelled(self.error)

    def done(self):
        return not self._thread.is_alive()

    def join(self, timeout=None):
        self._thread.join(timeout)
        return self.done()


def quad_work(vertices, triangles, bones, model="", options=None, placed_vertices=None):
    """``work(progress)`` of a :class:`Job`: one ``engine.quadrangulate`` run."""
    options = dict(options or {})
    return lambda progress: engine.quadrangulate(vertices, triangles, bones, model=model, options=options,
                                                 progress=progress, placed_vertices=placed_vertices)


class QuadJob(Job):
    """One ``engine.quadrangulate`` run on a worker thread."""

    def __init__(self, vertices, triangles, bones, model="", options=None, placed_vertices=None):
        super().__init__(quad_work(vertices, triangles, bones, model, options, placed_vertices), model, options)


class JobOperator:
    """Mix-in of operators that run the core on a worker thread: modal with progress in the header and
    status bar, Esc or right-click cancels; synchronous from scripts and in background Blender.

    Subclasses define ``_prepare(context) -> (what, work, keep)`` (main thread: read the scene and check;
    ``what`` names the job in messages, ``work(progress)`` is the thread's call, ``keep`` anything
    ``_store`` needs) and ``_store(context, result, keep) -> message`` (main thread: write objects)."""

    TIMER_STEP = 0.1
    PROGRESS_STEPS = 1000
    running = None          # the Job of the modal run in progress (one at a time, for all such operators)

    def _stored(self, context, result, keep):
        try:
            message = self._store(context, result, keep)
        except Exception as exc:  # noqa: BLE001
            return _report_exception(self, exc)
        self.report({'INFO'}, message)
        return {'FINISHED'}

    # -------------------------------------------------------------------------- synchronous (background)
    def execute(self, context):
        progress = None
        try:
            _what, work, keep = self._prepare(context)
            progress = _Progress(context)
            result = work(progress)
        except Exception as exc:  # noqa: BLE001 - everything becomes a report, never a traceback dialog
            if is_cancelled(exc):
                self.report({'WARNING'}, "PolyPipe: cancelled")
                return {'CANCELLED'}
            return _report_exception(self, exc)
        finally:
            if progress is not None:
                progress.end()
        return self._stored(context, result, keep)

    # ------------------------------------------------------------------------------ modal (interactive)
    def invoke(self, context, event):
        if bpy.app.background or getattr(context, "window", None) is None \
                or context.window_manager is None:
            return self.execute(context)
        job = JobOperator.running
        if job is not None and not job.done():
            self.report({'WARNING'}, "PolyPipe: a run is already running (Esc cancels it)")
            return {'CANCELLED'}
        try:
            self._what, work, self._keep = self._prepare(context)
        except Exception as exc:  # noqa: BLE001
            return _report_exception(self, exc)
        self._job = Job(work, self._what).start()
        JobOperator.running = self._job
        wm = context.window_manager
        self._window = context.window
        self._workspace = context.workspace
        self._area = context.area
        self._timer = wm.event_timer_add(self.TIMER_STEP, window=context.window)
        wm.progress_begin(0, self.PROGRESS_STEPS)
        wm.modal_handler_add(self)
        self._show(context)
        return {'RUNNING_MODAL'}

    def _text(self):
        job = self._job
        if job.cancel_requested:
            return "PolyPipe: cancelling %s..." % self._what
        return "PolyPipe: %s: %s %d%%  (Esc/right-click: cancel)" % (
            self._what, job.stage, int(round(100.0 * job.fraction)))

    def _show(self, context):
        text = self._text()
        try:
            context.window_manager.progress_update(int(self._job.fraction * self.PROGRESS_STEPS))
        except (AttributeError, ReferenceError, RuntimeError):
            pass
        for target in (self._workspace, self._area):
            if target is None:
                continue
            try:
                if target is self._area:
                    target.header_text_set(text)
                else:
                    target.status_text_set(text)
            except (AttributeError, ReferenceError, RuntimeError, TypeError):
                pass
        if self._area is not None:
            try:
                self._area.tag_redraw()   # the sidebar shows the stage too
            except (AttributeError, ReferenceError, RuntimeError):
                pass

    def _end_ui(self, context):
        wm = context.window_manager
        if getattr(self, "_timer", None) is not None:
            try:
                wm.event_timer_remove(self._timer)
            except (ReferenceError, RuntimeError, ValueError):
                pass
            self._timer = None
        try:
            wm.progress_end()
        except (AttributeError, ReferenceError, RuntimeError):
            pass
        for target, method in ((getattr(self, "_workspace", None), "status_text_set"),
                               (getattr(self, "_area", None), "header_text_set")):
            if target is None:
                continue
            try:
                getattr(target, method)(None)
            except (AttributeError, ReferenceError, RuntimeError, TypeError):
                pass
        if JobOperator.running is getattr(self, "_job", None):
            JobOperator.running = None

    def modal(self, context, event):
        job = self._job
        if event.type in {'ESC', 'RIGHTMOUSE'} and event.value == 'PRESS':
            if not job.cancel_requested:
                job.cancel()
                self._show(context)
            return {'RUNNING_MODAL'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}   # navigation and the rest of the UI stay usable
        if not job.done():
            self._show(context)
            return {'PASS_THROUGH'}
        job.join()
        self._end_ui(context)
        # cancelled, or asked to cancel after the core's last safe point: either way no object
        if job.cancelled or (job.cancel_requested and job.error is None):
            self.report({'WARNING'}, "PolyPipe: cancelled")
            return {'CANCELLED'}
        if job.error is not None:
            return _report_exception(self, job.error)
        return self._stored(context, job.result, self._keep)

    def cancel(self, context):
        # Blender ends the modal run (window closed, file loaded): stop the worker, leave the scene alone.
        job = getattr(self, "_job", None)
        if job is not None:
            job.cancel()
        self._end_ui(context)


def existing_object(name, type_='MESH'):
    """The object called ``name`` (read again after a modal run: the scene may have changed meanwhile)."""
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != type_:
        raise TargetError("'%s' disappeared while PolyPipe was working on it" % name)
    return obj


def placed_vertices(source, layout=""):
    """The artist's placements on the poly-pipe object of ``source`` made with ``layout`` (the reference
    model's name; "" or ``source``'s own name for its own layout), as ``engine`` takes them; {} if there
    is no such object."""
    pipe = bridge.find_result_object(source)
    if pipe is None or (pipe.get(bridge.LAYOUT_TAG, "") or source.name) != (layout or source.name):
        return {}
    return bridge.placed_vertices(pipe)


def leave_edit_mode(context):
    """Back to Object Mode (edits are kept): result objects get new mesh data, which Edit Mode forbids."""
    obj = context.view_layer.objects.active if context.view_layer else None
    if obj is not None and obj.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')


class POLYPIPE_OT_quadrangulate(JobOperator, _TargetOperator, bpy.types.Operator):
    """Quadrangulate the mesh along the armature's poly-pipe into a semi-regular quad mesh (a new object
    "<mesh>.quads"; the source is left unchanged). Vertices moved on the "<mesh>.polypipe" object are
    kept (snapped onto the surface). Esc or right-click cancels"""
    bl_idname = "polypipe.quadrangulate"
    bl_label = "Quadrangulate"
    bl_options = {'REGISTER', 'UNDO'}

    def _prepare(self, context):
        leave_edit_mode(context)
        settings = context.scene.polypipe
        mesh, arm = self._targets(context, source_only=True)
        options = engine.check_options(settings.quad_options(), mesh.name)
        V, F, bones = read_targets(mesh, arm, settings)
        work = quad_work(V, F, bones, mesh.name, options, placed_vertices(mesh))
        return "quadrangulating %s" % mesh.name, work, (mesh.name, arm.name, options)

    def _store(self, context, result, keep):
        mesh_name, arm_name, options = keep
        obj = quads_to_object(existing_object(mesh_name), result, armature=bpy.data.objects.get(arm_name),
                              options=options, context=context)
        return _done_message(obj)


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


_classes = (POLYPIPE_OT_build_polypipe, POLYPIPE_OT_quadrangulate, POLYPIPE_OT_export_skeleton_json,
            POLYPIPE_OT_import_skeleton_json, POLYPIPE_OT_import_mesh_file)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_classes)


def register():
    _register_classes()
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    _unregister_classes()
