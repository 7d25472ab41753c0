"""Quadrangulate Group on real models of one kind (the humanoid group armadillo/homer/irrlicht_human/
makehuman/man, reference homer; the
quadrupeds have test_group_quadruped.py) at 10,000 quads: identical face arrays, the quad count within 3 % of
the target, each model within the
single-model fidelity bounds (or, where not yet, its measured bound), one shape key per
model on the morph object, each key at 1 reproducing its model's quad mesh, the morph at 0.5 with
no inverted quad, the keyframed sequence, skin weights transferred from the reference (Blender's automatic
weights) deforming the morph object with the reference armature, sources byte-identical, settings saved
with the .blend; errors name the model and bone."""

import os
import tempfile
import time
import unittest

import bpy
import numpy as np
from mathutils import Matrix

import helpers

# Within issue #4's must-show range (the single-model bounds from about 5000 to 10,000 quads), with the default
# relaxation, untangling, tips and 200,000 distance samples per surface. With the quad count held at the
# target (adapt.h), from Blender's float32 coordinates: at 10,000, 9902 quads, armadillo 0.809 % / 0.0936 %,
# no inverted quad in any model, the half-way morph's smallest scaled Jacobian 0.041. 9000 is the lowest
# density measured where all five meet the bounds (9142 quads), but by thin margins (armadillo RMS 0.0989 %,
# the morph's scaled Jacobian 0.001) that any change to the maps could tip; at 8000 (7918 quads) the armadillo
# misses by 1.170 % with RMS 0.1080 % and makehuman and the man keep one inverted quad each; at 8500 (8444)
# the armadillo's RMS is 0.1040 % and the man keeps one (docs/fixtures.md, *Holding the quad count*).
FAST = {"target_quads": 10000}
# Where a model is not yet within helpers.ISSUE_BOUNDS, the bound measured at FAST, with a margin. None now.
NOT_YET_WITHIN = {}
FRAMES = (1, 41)
POSED_BONE_ANGLE = 0.6   # radians


def _rig(rows, settings, bridge, engine):
    """Mesh and armature objects for ``rows`` (placed side by side), listed in the group settings."""
    pairs = []
    for i, (name, mesh_path, skeleton_path) in enumerate(rows):
        place = Matrix.Translation((3.0 * i, 0.0, 0.0))
        mesh = helpers.load_off_object(mesh_path, name=name, matrix_world=place)
        bones = engine.load_skeleton(skeleton_path)["bones"]
        arm = bridge.bones_to_armature(bones, name=name + ".rig", mesh_obj=mesh)
        row = settings.group.add()
        row.mesh, row.armature = mesh, arm
        pairs.append((mesh, arm))
    return pairs


class TestGroupRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if helpers.INSTALL_ERROR:
            raise unittest.SkipTest("add-on not installed")
        native = helpers.addon_module("native")
        if not native.available(retry=True):
            raise unittest.SkipTest("native module unavailable (see test_addon)")
        helpers.clear_scene()
        cls.bridge = helpers.addon_module("bridge")
        cls.engine = helpers.addon_module("engine")
        cls.group = helpers.addon_module("group")
        cls.folder, rows = helpers.group_fixture(3)
        if len(rows) < 2:
            raise unittest.SkipTest("no group fixture with meshes available")
        print("test_group: group '%s' of %d models: %s" % (cls.folder, len(rows),
                                                          ", ".join(r[0] for r in rows)))
        s = bpy.context.scene.polypipe
        for key, value in FAST.items():
            setattr(s, key, value)
        s.make_morph = s.transfer_vertex_groups = s.animate_morph = True
        s.morph_frame_start, s.morph_frame_end = FRAMES
        cls.pairs = _rig(rows, s, cls.bridge, cls.engine)
        # The reference's cross-section counts are used for every model: the quadrupeds need the
        # triceratops (camel's thin legs give the coarse cow and bull so many corners that the
        # partition stalls; docs/fixtures.md, "Quadruped group").
        names = [m.name for m, _ in cls.pairs]
        cls.reference = names.index("triceratops") if "triceratops" in names else 1
        s.group_reference = cls.reference
        cls.unweighted = helpers.addon_module("scripting").automatic_weights(*cls.pairs[cls.reference])
        cls.snapshots = [cls.bridge.mesh_data_snapshot(m.data) for m, _ in cls.pairs]
        cls.weights = cls.bridge.vertex_group_weights(cls.pairs[cls.reference][0])
        cls.names = names
        start = time.time()
        cls.status = bpy.ops.polypipe.quadrangulate_group()
        seconds = time.time() - start
        cls.quads = [bpy.data.objects.get(n + ".quads") for n in cls.names]
        cls.morph = bpy.data.objects.get(cls.names[cls.reference] + ".morph")
        if all(q is not None for q in cls.quads):
            helpers.print_group_figures("test_group", cls.quads, seconds)

    @classmethod
    def tearDownClass(cls):
        s = bpy.context.scene.polypipe
        s.group.clear()
        for key in list(FAST) + ["make_morph", "transfer_vertex_groups", "animate_morph",
                                 "morph_frame_start", "morph_frame_end", "group_reference"]:
            s.property_unset(key)
        helpers.clear_scene()

    def setUp(self):
        self.assertEqual(self.status, {'FINISHED'})
        self.assertTrue(all(q is not None for q in self.quads))
        self.assertIsNotNone(self.morph)
        helpers.set_shape_keys(self.morph, {})

    def test_identical_face_arrays_and_valid_meshes(self):
        helpers.assert_identical_quad_faces(self, self.quads, self.reference)
        # the adapted samplings hold the artist's count (main's overshot: 8000 -> 9130 quads)
        self.assertLessEqual(abs(len(self.quads[0].data.polygons) - FAST["target_quads"]),
                             0.03 * FAST["target_quads"])

    def test_each_model_within_the_single_model_bounds(self):
        for q, name in zip(self.quads, self.names):
            with self.subTest(name):
                bound = dict(helpers.ISSUE_BOUNDS, **NOT_YET_WITHIN.get(name, {}))
                self.assertLessEqual(q["polypipe_hausdorff"], bound["hausdorff"])
                self.assertLessEqual(q["polypipe_rms"], bound["rms"])
                self.assertLessEqual(q["polypipe_inverted_quads"], bound["inverted"])

    def test_sources_unchanged_and_poly_pipes_made(self):
        for (mesh, arm), before in zip(self.pairs, self.snapshots):
            with self.subTest(mesh.name):
                after = self.bridge.mesh_data_snapshot(mesh.data)
                for k in before:
                    self.assertEqual(before[k].tobytes(), after[k].tobytes(), k)
                pipe = bpy.data.objects[mesh.name + ".polypipe"]
                self.assertEqual(pipe["polypipe_layout"], self.names[self.reference])

    def _check_keys_reproduce_models(self, morph, aligned):
        """Each key at 1 (the others 0) gives its model's quad mesh (after its stored similarity when
        ``aligned``; exactly otherwise) within 1e-6 of the model size."""
        def check_alignment(name, M):
            if aligned and name != self.names[self.reference]:
                L = M[:3, :3] / np.cbrt(np.linalg.det(M[:3, :3]))
                np.testing.assert_allclose(L @ L.T, np.eye(3), atol=1e-9)   # a similarity
            else:
                np.testing.assert_array_equal(M, np.eye(4))
        helpers.assert_keys_reproduce_models(self, morph, self.names, self.reference, self.quads, check_alignment)

    def test_one_shape_key_per_model_reproducing_its_quad_mesh(self):
        self._check_keys_reproduce_models(self.morph, aligned=True)
        # without alignment the keys are the models' own quad meshes as they are
        arm = self.pairs[self.reference][1]
        try:
            plain = self.group.morph_object(bpy.context, self.quads, self.reference, armature=arm, align=False)
            self._check_keys_reproduce_models(plain, aligned=False)
        finally:
            type(self).morph = self.group.morph_object(bpy.context, self.quads, self.reference, armature=arm)
            self.group.animate_morph(self.morph, *FRAMES)

    def test_half_way_morph_has_no_inverted_quads(self):
        """The morph at 0.5 (aligned shapes, as the sequence shows it) between the reference and another
        model has no inverted quad (issue #4), nor has either model: the core untangles each model's quads
        and then each model again with its half-way blends with the others (docs/quadrangulation.md,
        *Untangling*; before it, 11 quads of 2008 were newly inverted in the blend).  The counts and the
        bones any inverted quads lie near are printed."""
        other = 0 if self.reference != 0 else 1
        blocks = self.morph.data.shape_keys.key_blocks
        A = self.bridge.mesh_vertices(blocks[0])          # the reference (basis)
        B = self.bridge.mesh_vertices(blocks[self.names[other]])
        Q = helpers.faces(self.quads[0].data)[1].reshape(-1, 4)
        sj = [self.engine.quad_quality(V, Q)["per_quad_scaled_jacobian"] for V in (A, B, 0.5 * (A + B))]
        bad = np.flatnonzero(sj[2] < 0)
        print("test_group: inverted quads %s %d, %s %d, half-way morph %d of %d (min scaled Jacobian %.3f), "
              "near bones %s" % (self.names[self.reference], int((sj[0] < 0).sum()), self.names[other],
                                 int((sj[1] < 0).sum()), len(bad), len(Q), float(sj[2].min()),
                                 self._nearest_bones(A[Q[bad]].mean(axis=1))))
        for values in sj:
            self.assertEqual(int((values < 0).sum()), 0)

    def _nearest_bones(self, points):
        """For points in the reference's frame: the name of the nearest bone of its armature."""
        mesh, arm = self.pairs[self.reference]
        bones = self.bridge.armature_to_bones(arm, mesh)
        heads = np.array([b["head"] for b in bones])
        d = np.array([b["tail"] for b in bones]) - heads
        t = np.clip(np.einsum("pbk,bk->pb", points[:, None, :] - heads[None], d) / (d * d).sum(axis=1), 0, 1)
        dist = np.linalg.norm(points[:, None, :] - (heads[None] + t[..., None] * d[None]), axis=2)
        return [bones[k]["name"] for k in dist.argmin(axis=1)]

    def test_keyframed_sequence_visits_models_in_order(self):
        scene = bpy.context.scene
        start, end = FRAMES
        step = (end - start) / (len(self.names) - 1)

        def keys_at(frame):
            scene.frame_set(int(frame), subframe=frame - int(frame))
            return {kb.name: kb.value for kb in self.morph.data.shape_keys.key_blocks[1:]}
        try:
            for i, name in enumerate(self.names):
                for key, value in keys_at(start + i * step).items():
                    self.assertAlmostEqual(value, 1.0 if key == name else 0.0, places=5, msg=(i, key))
            half = keys_at(start + 0.5 * step)
            for key, value in half.items():
                self.assertAlmostEqual(value, 0.5 if key in self.names[:2] else 0.0, places=4, msg=key)
        finally:
            scene.frame_set(1)

    def test_reference_weights_deform_the_morph_object(self):
        groups, W = self.weights
        self.assertTrue(groups, "automatic weights gave the reference no vertex groups")
        self.assertEqual(self.unweighted, 0, "reference vertices without any weight")
        mod = self.morph.modifiers.get("PolyPipe Armature")
        arm = self.pairs[self.reference][1]
        self.assertIsNotNone(mod)
        self.assertIs(mod.object, arm)
        self.assertEqual(sorted(g.name for g in self.morph.vertex_groups), sorted(groups))
        key_anim = self.morph.data.shape_keys.animation_data
        action = key_anim.action
        key_anim.action = None
        helpers.set_shape_keys(self.morph, {})
        rest = helpers.evaluated_vertices(self.morph)
        # the bone that alone moves most morph vertices; rotating it must carry them rigidly
        names = [g.name for g in self.morph.vertex_groups]
        morph_w = np.zeros((len(rest), len(names)))
        for v in self.morph.data.vertices:
            for g in v.groups:
                morph_w[v.index, g.group] = g.weight
        # the Armature modifier normalizes the weights of each vertex
        total = morph_w.sum(axis=1, keepdims=True)
        full = morph_w > 0.999 * np.maximum(total, 1e-12)
        k = int(np.argmax(full.sum(axis=0)))
        bone = names[k]
        owned = full[:, k]
        untouched = total[:, 0] > 0.0
        pb = arm.pose.bones[bone]
        chain = {bone} | {c.name for c in pb.children_recursive}
        untouched &= morph_w[:, [names.index(c) for c in chain if c in names]].sum(axis=1) == 0.0
        self.assertGreater(int(owned.sum()), 20, bone)
        try:
            pb.rotation_mode = 'XYZ'
            pb.rotation_euler = (POSED_BONE_ANGLE, 0.0, 0.0)
            posed = helpers.evaluated_vertices(self.morph)
            # the bone's skinning matrix taken to the morph object's frame
            to_arm = np.linalg.inv(np.array(arm.matrix_world)) @ np.array(self.morph.matrix_world)
            M = np.linalg.inv(to_arm) @ np.array(pb.matrix) @ np.linalg.inv(np.array(pb.bone.matrix_local)) \
                @ to_arm
        finally:
            pb.rotation_euler = (0.0, 0.0, 0.0)
            key_anim.action = action
        want = rest[owned] @ M[:3, :3].T + M[:3, 3]
        diag = helpers.diagonal(rest)
        moved = np.linalg.norm(posed[owned] - rest[owned], axis=1)
        print("test_group: bone %s owns %d morph vertices, moved up to %.3g (diagonal %.3g)"
              % (bone, int(owned.sum()), float(moved.max()), diag))
        self.assertGreater(float(moved.max()), 1e-3 * diag)
        self.assertLess(float(np.abs(posed[owned] - want).max()), 1e-4 * diag)
        if untouched.any():
            self.assertLess(float(np.abs(posed[untouched] - rest[untouched]).max()), 1e-6 * diag)

    def test_settings_saved_with_the_blend(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "group.blend")
            bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
            with bpy.data.libraries.load(path, link=True) as (src, dst):
                dst.scenes = list(src.scenes)
            try:
                settings = dst.scenes[0].polypipe
                self.assertEqual([r.mesh.name for r in settings.group], self.names)
                self.assertEqual([r.armature.name for r in settings.group], [a.name for _, a in self.pairs])
                self.assertEqual(settings.group_reference, self.reference)
                self.assertEqual((settings.morph_frame_start, settings.morph_frame_end), FRAMES)
            finally:
                bpy.data.libraries.remove(bpy.data.libraries[os.path.basename(path)])


class TestGroupErrors(helpers.NativeTestCase):
    def setUp(self):
        super().setUp()
        _folder, rows = helpers.group_fixture(2)
        if len(rows) < 2:
            self.skipTest("no group fixture with meshes available")
        self.settings = bpy.context.scene.polypipe
        self.pairs = _rig(rows[:2], self.settings, self.bridge, self.engine)

    def tearDown(self):
        self.settings.group.clear()
        super().tearDown()

    def test_renamed_bone_names_model_and_bone(self):
        mesh, arm = self.pairs[1]
        bone = arm.data.bones[0]
        old = bone.name
        bone.name = old + "_renamed"
        objects = set(bpy.data.objects.keys())
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.quadrangulate_group()
        msg = str(cm.exception)
        self.assertIn("PolyPipe", msg)
        self.assertIn("'%s'" % mesh.name, msg)
        self.assertIn(old, msg)
        self.assertNotIn("internal error", msg)
        self.assertEqual(set(bpy.data.objects.keys()), objects)

    def test_too_few_and_incomplete_rows(self):
        self.settings.group[1].armature = None
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.quadrangulate_group()
        self.assertIn("'%s' (group row 2) has no armature" % self.pairs[1][0].name, str(cm.exception))
        self.settings.group.remove(1)
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.quadrangulate_group()
        self.assertIn("at least two", str(cm.exception))

    def test_group_list_operators(self):
        s = self.settings
        s.group.clear()
        for o in bpy.context.selected_objects:
            o.select_set(False)
        for mesh, _ in self.pairs:
            mesh.select_set(True)
        arm = self.pairs[0][1]
        arm.select_set(True)
        self.assertEqual(bpy.ops.polypipe.group_add(), {'FINISHED'})
        self.assertEqual(sorted(r.mesh.name for r in s.group), sorted(m.name for m, _ in self.pairs))
        self.assertTrue(all(r.armature == arm for r in s.group))   # the one selected armature
        s.group_index = 1
        self.assertEqual(bpy.ops.polypipe.group_set_reference(), {'FINISHED'})
        self.assertEqual(s.group_reference, 1)
        s.group_index = 0
        self.assertEqual(bpy.ops.polypipe.group_remove(), {'FINISHED'})
        self.assertEqual(len(s.group), 1)
        self.assertEqual(s.group_reference, 0)   # the reference row moved up with its model


if __name__ == "__main__":
    unittest.main()
