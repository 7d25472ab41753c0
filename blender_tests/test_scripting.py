"""The scripting API (polypipe_blender.scripting) and the morph logic (polypipe_blender.morph): finding
and importing a folder of models as a group, its errors, the similarity fit and the sequence keyframes."""

import os
import tempfile
import unittest

import bpy
import numpy as np

import helpers


class TestMorphLogic(unittest.TestCase):
    def setUp(self):
        if helpers.INSTALL_ERROR:
            self.fail("add-on not installed: %s" % helpers.INSTALL_ERROR)
        self.morph = helpers.addon_module("morph")

    def test_similarity_recovers_a_known_transform(self):
        rng = np.random.default_rng(3)
        X = rng.normal(size=(200, 3))
        axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + np.sin(1.1) * K + (1 - np.cos(1.1)) * K @ K
        Y = 37.0 * X @ R.T + np.array([5.0, -1.0, 2.0])
        M = self.morph.similarity(X, Y)
        np.testing.assert_allclose(self.morph.apply_matrix(M, X), Y, atol=1e-9)
        np.testing.assert_allclose(M[:3, :3], 37.0 * R, atol=1e-9)
        # a mirror image is fitted by a rotation (never a reflection)
        M = self.morph.similarity(X * np.array([-1.0, 1.0, 1.0]), X)
        self.assertGreater(np.linalg.det(M[:3, :3]), 0.0)

    def test_sequence_keyframes(self):
        keys = self.morph.sequence_keyframes(["a", None, "c"], 1, 41)
        self.assertEqual(keys, {"a": [(1.0, 1.0), (21.0, 0.0), (41.0, 0.0)],
                                "c": [(1.0, 0.0), (21.0, 0.0), (41.0, 1.0)]})
        self.assertEqual(self.morph.sequence_frames(1, 5, 5), [5.0])
        with self.assertRaises(ValueError):
            self.morph.sequence_frames(3, 10, 10)


class TestScripting(helpers.BlenderTestCase):
    def setUp(self):
        super().setUp()
        helpers.require_native(self)
        self.scripting = helpers.addon_module("scripting")

    def tearDown(self):
        bpy.context.scene.polypipe.group.clear()
        super().tearDown()

    def test_automatic_weights_on_a_small_model(self):
        """CGAL's man is 1 unit tall: Blender's bone heat alone gives it no weights at all."""
        mesh_path = helpers.require_mesh(self, "man.off")
        skeleton = os.path.join(helpers.SKELETON_DIR, "humanoid", "man.json")
        mesh, arm = self.scripting.import_model(mesh_path, skeleton, name="man")
        world = helpers.to_np(mesh.matrix_world)
        self.assertEqual(self.scripting.automatic_weights(mesh, arm), 0)
        bpy.context.view_layer.update()
        np.testing.assert_allclose(helpers.to_np(mesh.matrix_world), world, atol=1e-9)
        self.assertIs(mesh.parent, arm)

    def test_find_and_import_a_folder(self):
        folder = os.path.join(helpers.SKELETON_DIR, "humanoid")
        rows = self.scripting.find_models(folder, helpers.MESH_DIR)
        if len(rows) < 2:
            self.skipTest("humanoid meshes not available")
        self.assertEqual([r[0] for r in rows], sorted(r[0] for r in rows))
        with tempfile.TemporaryDirectory() as tmp:
            # a skeleton without a mesh is left out
            open(os.path.join(tmp, "nomesh.json"), "w").close()
            self.assertEqual(self.scripting.find_models(tmp), [])
        pairs = self.scripting.import_models(rows[:2])
        s = bpy.context.scene.polypipe
        self.assertEqual([(r.mesh, r.armature) for r in s.group], pairs)
        a, b = (p[0] for p in pairs)
        bpy.context.view_layer.update()
        # side by side, not overlapping
        ax = max((a.matrix_world @ v.co).x for v in a.data.vertices)
        bx = min((b.matrix_world @ v.co).x for v in b.data.vertices)
        self.assertLess(ax, bx)
        with self.assertRaises(self.scripting.ScriptError) as cm:
            self.scripting.quadrangulate_group(reference="nobody")
        self.assertIn("nobody", str(cm.exception))
        with self.assertRaises(self.scripting.ScriptError):
            self.scripting.quadrangulate_group(target_quad=10)
        # an operator failure comes back as a ScriptError with its message
        b_arm = pairs[1][1]
        b_arm.data.bones[0].name += "_x"
        with self.assertRaises(self.scripting.ScriptError) as cm:
            self.scripting.quadrangulate_group(target_quads=500)
        self.assertIn("'%s'" % b.name, str(cm.exception))


if __name__ == "__main__":
    unittest.main()
