"""Properties PolyPipe stores in the .blend: per-bone axis flags and the scene's build settings."""

import bpy
from bpy.props import BoolProperty, FloatProperty, PointerProperty

from . import engine

AXIS_HEAD_DESCRIPTION = ("This bone is one of the two axis arcs of the node at its head. At a node where "
                         "three or more bones meet, mark either no bone end (the most collinear pair is "
                         "the axis) or exactly two")
AXIS_TAIL_DESCRIPTION = ("This bone is one of the two axis arcs of the node at its tail. At a node where "
                         "three or more bones meet, mark either no bone end (the most collinear pair is "
                         "the axis) or exactly two")

# Bones and edit bones share their ID properties (copied when entering/leaving edit mode), so the
# same properties are registered on both: the toggles then work in every mode.
_BONE_TYPES = (bpy.types.Bone, bpy.types.EditBone)


def _poll_mesh(_self, obj):
    return obj.type == 'MESH'


def _poll_armature(_self, obj):
    return obj.type == 'ARMATURE'


class PolyPipeSettings(bpy.types.PropertyGroup):
    """Scene settings of the PolyPipe panel (saved with the .blend)."""

    mesh: PointerProperty(
        name="Mesh", type=bpy.types.Object, poll=_poll_mesh,
        description="Mesh to build the poly-pipe for (empty: the active mesh object)")
    armature: PointerProperty(
        name="Armature", type=bpy.types.Object, poll=_poll_armature,
        description="Armature whose rest-pose bones are the curve skeleton (empty: a selected armature)")
    merge_tolerance: FloatProperty(
        name="Merge Tolerance", default=engine.DEFAULT_MERGE_TOLERANCE, min=1e-6, max=0.1,
        soft_min=1e-4, soft_max=0.05, precision=4, step=0.01,
        description="Bone joints closer than this fraction of the mesh's bounding-box diagonal are one node")
    use_modifiers: BoolProperty(
        name="Apply Modifiers", default=True,
        description="Use the mesh with its modifiers evaluated (the source is never changed)")


_classes = (PolyPipeSettings,)


def register():
    for cls in _classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.polypipe = PointerProperty(type=PolyPipeSettings)
    for t in _BONE_TYPES:
        t.polypipe_axis_head = BoolProperty(name="Axis at Head", default=False,
                                            description=AXIS_HEAD_DESCRIPTION)
        t.polypipe_axis_tail = BoolProperty(name="Axis at Tail", default=False,
                                            description=AXIS_TAIL_DESCRIPTION)


def unregister():
    for t in _BONE_TYPES:
        for name in ("polypipe_axis_head", "polypipe_axis_tail"):
            if hasattr(t, name):
                delattr(t, name)
    if hasattr(bpy.types.Scene, "polypipe"):
        del bpy.types.Scene.polypipe
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
