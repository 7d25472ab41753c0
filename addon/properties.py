"""Properties PolyPipe stores in the .blend: per-bone axis flags and the scene's build and quadrangulation
settings."""

import bpy
from bpy.props import BoolProperty, CollectionProperty, FloatProperty, IntProperty, PointerProperty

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


class PolyPipeGroupModel(bpy.types.PropertyGroup):
    """One (mesh, armature) pair of a compatible group."""

    mesh: PointerProperty(name="Mesh", type=bpy.types.Object, poll=_poll_mesh,
                          description="A model of the group (closed triangle or polygon mesh)")
    armature: PointerProperty(name="Armature", type=bpy.types.Object, poll=_poll_armature,
                              description="Its skeleton: the same bone names and connectivity on every "
                                          "model of the group")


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
    hinge_corner_turn: FloatProperty(
        name="Corner Turn", default=engine.QUAD_DEFAULTS["hinge_corner_turn"], min=0.0, max=2.0,
        precision=2, step=10,
        description="Turn each branching node's box corners towards the bones that leave its side faces, "
                    "by this share of their mean angle (0: off; about 1.5 where legs leave a body "
                    "sideways and down, as a quadruped's do)")
    use_modifiers: BoolProperty(
        name="Apply Modifiers", default=True,
        description="Use the mesh with its modifiers evaluated (the source is never changed)")

    # Quadrangulate (defaults are the core's: engine.QUAD_DEFAULTS)
    target_quads: IntProperty(
        name="Target Quads", default=engine.QUAD_DEFAULTS["target_quads"], min=1, max=engine.MAX_QUADS,
        soft_min=100, soft_max=200000,
        description="About how many quads the output mesh gets (unless a target edge length is used)")
    use_target_edge_length: BoolProperty(
        name="Use Edge Length", default=False,
        description="Size the output by a target edge length instead of a quad count")
    target_edge_length: FloatProperty(
        name="Edge Length", default=0.01, min=0.0, soft_min=1e-4, soft_max=10.0, precision=4, step=0.1,
        description="Wanted quad edge length in the mesh's own (local, unscaled) coordinates")
    smoothing_iterations: IntProperty(
        name="Smoothing Sweeps", default=engine.QUAD_DEFAULTS["smoothing_iterations"], min=0, max=100000,
        soft_max=500,
        description="Sweeps of cross-patch relaxation of the parameterization (0: per-patch maps only)")
    compute_metrics: BoolProperty(
        name="Compute Metrics", default=True,
        description="Measure stretch, distance to the input and quad quality after the run")
    distance_samples: IntProperty(
        name="Distance Samples", default=engine.QUAD_DEFAULTS["distance_samples"], min=0,
        max=100000000, soft_min=1000, soft_max=2000000,
        description="Random points per surface for the Hausdorff and RMS distances (more: slower, "
                    "more exact)")

    # Compatible group (Quadrangulate Group; density and smoothing are the Quadrangulate settings above)
    group: CollectionProperty(type=PolyPipeGroupModel, name="Group",
                              description="(mesh, armature) pairs quadrangulated with one quad layout")
    group_index: IntProperty(name="Active Model", default=0, min=0,
                             description="The selected row of the group list")
    group_reference: IntProperty(
        name="Reference", default=0, min=0,
        description="Row of the model whose poly-pipe layout the others follow; its quad mesh is the "
                    "morph object's basis")
    adapt_counts: BoolProperty(
        name="Refine Where Missed", default=engine.QUAD_DEFAULTS["adapt_counts"],
        description="Sample the group again with more segments on the chords whose quads missed a "
                    "model's surface, keeping the best sampling (slower; a single model is sampled once)")
    make_morph: BoolProperty(
        name="Morph Object", default=True,
        description="Also make one mesh with the reference's quads as basis and a shape key per model")
    align_morph: BoolProperty(
        name="Align Shapes", default=True,
        description="Bring each model onto the reference by its best similarity (scale, rotation, "
                    "translation) before it becomes a shape key, so the morph blends shapes, not the "
                    "models' sizes and placements in their files")
    transfer_vertex_groups: BoolProperty(
        name="Transfer Vertex Groups", default=True,
        description="Give each quad mesh its source's vertex groups (skin weights) and bind the morph "
                    "object to the reference armature")
    animate_morph: BoolProperty(
        name="Keyframe Sequence", default=False,
        description="Keyframe the morph object's shape keys to go through the models in list order")
    morph_frame_start: IntProperty(name="Start", default=1, description="Frame of the first model")
    morph_frame_end: IntProperty(name="End", default=100, description="Frame of the last model")

    def polypipe_options(self):
        """The engine options of building a poly-pipe (checked by engine.check_options)."""
        return {"merge_tolerance": self.merge_tolerance, "hinge_corner_turn": self.hinge_corner_turn}

    def quad_options(self):
        """The engine options these settings stand for (checked by engine.check_options)."""
        opts = {
            **self.polypipe_options(),
            "target_quads": self.target_quads,
            "smoothing_iterations": self.smoothing_iterations,
            "compute_metrics": self.compute_metrics,
            "adapt_counts": self.adapt_counts,
        }
        if self.use_target_edge_length and self.target_edge_length > 0.0:
            opts["target_edge_length"] = self.target_edge_length
        if self.compute_metrics:
            opts["distance_samples"] = self.distance_samples
        return opts


_classes = (PolyPipeGroupModel, PolyPipeSettings)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_classes)


def register():
    _register_classes()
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
    _unregister_classes()
