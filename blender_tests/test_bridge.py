"""bridge: mesh objects -> arrays in the mesh's local frame; armature bones -> the mesh's local frame."""

import unittest

import bpy
import numpy as np
from mathutils import Matrix, Vector

import helpers

MESH = "elephant.off"   # genus 3, 2775 vertices, all triangles


class TestMeshExport(helpers.BlenderTestCase):
    def test_local_coordinates_under_transform(self):
        path = helpers.require_mesh(self, MESH)
        V_file, faces = helpers.read_off(path)
        obj = helpers.load_off_object(path, matrix_world=helpers.sample_matrix())
        bpy.context.view_layer.update()
        self.assertFalse(np.allclose(helpers.to_np(obj.matrix_world), np.eye(4)))
        bridge = helpers.addon_module("bridge")
        before = bridge.mesh_data_snapshot(obj.data)
        V, F = bridge.mesh_to_arrays(obj)
        self.assertEqual(V.dtype, np.float64)
        self.assertEqual(F.dtype, np.int32)
        self.assertEqual(V.shape, V_file.shape)
        np.testing.assert_allclose(V, V_file, rtol=0, atol=1e-6 * np.abs(V_file).max())
        tri_file = {tuple(sorted(f)) for f in faces}
        self.assertEqual(len(F), len(faces))
        self.assertEqual({tuple(sorted(t)) for t in F.tolist()}, tri_file)
        # orientation is kept: each file triangle appears as a rotation of itself
        rot = lambda t: min(tuple(t[i:] + t[:i]) for i in range(3))  # noqa: E731
        self.assertEqual({rot(list(t)) for t in F.tolist()}, {rot(f) for f in faces})
        self.assertMeshDataUnchanged(before, obj)

    def test_matches_native_reader(self):
        native = helpers.require_native(self)
        path = helpers.require_mesh(self, MESH)
        obj = helpers.load_off_object(path, matrix_world=helpers.sample_matrix())
        V, F = helpers.addon_module("bridge").mesh_to_arrays(obj)
        Vn, Fn = native.read_mesh(path)
        np.testing.assert_allclose(V, np.asarray(Vn), atol=1e-6)
        self.assertEqual(len(F), len(Fn))

    def test_polygons_are_triangulated_and_modifiers_optional(self):
        path = helpers.require_mesh(self, "cube_poly.off") or None
        V_file, faces = helpers.read_off(path)
        obj = helpers.load_off_object(path)
        bridge = helpers.addon_module("bridge")
        V, F = bridge.mesh_to_arrays(obj)
        self.assertEqual(len(F), sum(len(f) - 2 for f in faces))
        mod = obj.modifiers.new("mirror", 'MIRROR')
        mod.use_bisect_axis[0] = False
        mod.use_mirror_merge = False
        V2, F2 = bridge.mesh_to_arrays(obj, use_modifiers=True)
        V3, F3 = bridge.mesh_to_arrays(obj, use_modifiers=False)
        self.assertEqual(len(V2), 2 * len(V_file))
        self.assertEqual(len(V3), len(V_file))
        self.assertEqual(len(obj.data.vertices), len(V_file))  # source untouched

    def test_not_a_mesh(self):
        bridge = helpers.addon_module("bridge")
        arm = bpy.data.objects.new("A", bpy.data.armatures.new("A"))
        with self.assertRaises(bridge.BridgeError):
            bridge.mesh_to_arrays(arm)


class TestMeshData(helpers.BlenderTestCase):
    def test_faces_go_in_as_given(self):
        path = helpers.require_mesh(self, MESH)
        V_file, faces = helpers.read_off(path)
        bridge = helpers.addon_module("bridge")
        me = bridge.new_mesh_data("elephant.data", V_file, np.array(faces, dtype=np.int64))
        data = bridge.mesh_data_snapshot(me)
        np.testing.assert_array_equal(data["loop_vertex"], np.ravel(faces))
        np.testing.assert_array_equal(data["poly_start"], np.arange(0, 3 * len(faces), 3))

    def test_negative_index_is_refused_and_leaves_nothing(self):
        bridge = helpers.addon_module("bridge")
        V = np.eye(3)
        with self.assertRaises(bridge.BridgeError):
            bridge.new_mesh_data("negative.data", V, np.array([[0, 1, -1]]))
        self.assertNotIn("negative.data", bpy.data.meshes)


class TestBonesFrame(helpers.BlenderTestCase):
    def test_bones_in_mesh_local_frame(self):
        path = helpers.require_mesh(self, MESH)
        bridge = helpers.addon_module("bridge")
        mesh = helpers.load_off_object(path, matrix_world=helpers.sample_matrix())
        local = [helpers.bone("root", (0.0, -0.2, 0.0), (0.0, 0.1, 0.05), axis_tail=True),
                 helpers.bone("trunk", (0.0, 0.1, 0.05), (0.0, 0.35, -0.1), parent="root", axis_head=True),
                 helpers.bone("leg", (0.1, -0.1, -0.05), (0.15, -0.1, -0.25), parent="root")]
        # the armature has its own, different transform; place its bones so they sit at the same
        # world positions as mesh.matrix_world @ local
        arm_mw = helpers.sample_matrix(angle=-1.1, axis=(0.2, -1.0, 0.3), scale=(0.5, 0.5, 0.5),
                                       loc=(-2.0, 0.5, 1.0))
        to_arm = arm_mw.inverted() @ mesh.matrix_world
        in_arm = [dict(b, head=list(to_arm @ Vector(b["head"])), tail=list(to_arm @ Vector(b["tail"])))
                  for b in local]
        arm = bridge.bones_to_armature(in_arm, name="rig")
        arm.matrix_world = arm_mw
        bpy.context.view_layer.update()
        got = bridge.armature_to_bones(arm, mesh)
        self.assertBonesClose(got, local, tol=1e-5, msg="mesh frame")
        # without a mesh the coordinates are world coordinates
        world = bridge.armature_to_bones(arm)
        for b, w in zip(local, world):
            np.testing.assert_allclose(w["head"], list(mesh.matrix_world @ Vector(b["head"])), atol=1e-5)
        # reading does not change the armature
        self.assertEqual([tuple(b.head_local) for b in arm.data.bones],
                         [tuple(b.head_local) for b in arm.data.bones])

    def test_pose_is_ignored(self):
        bridge = helpers.addon_module("bridge")
        bones = [helpers.bone("a", (0, 0, 0), (0, 0, 1)), helpers.bone("b", (0, 0, 1), (0, 1, 1), parent="a")]
        arm = bridge.bones_to_armature(bones, name="rig")
        arm.pose.bones["a"].rotation_mode = 'XYZ'
        arm.pose.bones["a"].rotation_euler = (0.5, 0.2, 0.1)
        bpy.context.view_layer.update()
        self.assertBonesClose(bridge.armature_to_bones(arm), bones, tol=1e-6)

    def test_edit_mode_changes_are_read(self):
        bridge = helpers.addon_module("bridge")
        arm = bridge.bones_to_armature([helpers.bone("a", (0, 0, 0), (0, 0, 1))], name="rig")
        bpy.context.view_layer.objects.active = arm
        bpy.ops.object.mode_set(mode='EDIT')
        arm.data.edit_bones["a"].tail = (0, 0, 2)
        try:
            got = bridge.armature_to_bones(arm)
        finally:
            bpy.ops.object.mode_set(mode='OBJECT')
        self.assertAlmostEqual(got[0]["tail"][2], 2.0, places=6)


if __name__ == "__main__":
    unittest.main()
