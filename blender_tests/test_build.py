"""The Build Poly-Pipe operator on a real mesh: a new quad-only object, the sources untouched, undo,
re-runs replace the result, and bad skeletons end in an ERROR report (no object, no crash)."""

import unittest

import bpy
import numpy as np

import helpers


def _armature_snapshot(arm):
    return ([b.name for b in arm.data.bones],
            np.array([list(b.head_local) + list(b.tail_local) for b in arm.data.bones]),
            [b.parent.name if b.parent else "" for b in arm.data.bones],
            helpers.to_np(arm.matrix_world))


class BuildCase(helpers.NativeTestCase):
    def setUp(self):
        super().setUp()
        path, self.bones, self.model = helpers.genus0_case(self)
        self.mesh = helpers.load_off_object(path, name=self.model, matrix_world=helpers.sample_matrix())
        self.result_name = self.mesh.name + ".polypipe"

    def rig(self, bones, name="rig"):
        arm = self.bridge.bones_to_armature(bones, name=name, mesh_obj=self.mesh)
        bpy.context.view_layer.update()
        return arm

    def use(self, arm):
        s = bpy.context.scene.polypipe
        s.mesh = self.mesh
        s.armature = arm

    def assertBuildFails(self, arm, bone=None):
        self.use(arm)
        objects = set(bpy.data.objects.keys())
        meshes = len(bpy.data.meshes)
        before = self.bridge.mesh_data_snapshot(self.mesh.data)
        with self.assertRaises(RuntimeError) as cm:   # bpy.ops raises for an ERROR report
            bpy.ops.polypipe.build_polypipe()
        msg = str(cm.exception)
        self.assertIn("PolyPipe", msg)
        self.assertNotIn("Traceback", msg)
        self.assertNotIn("internal error", msg)
        if bone is not None:
            self.assertIn(bone, msg)
        self.assertEqual(set(bpy.data.objects.keys()), objects, "no new object on failure")
        self.assertEqual(len(bpy.data.meshes), meshes)
        self.assertMeshDataUnchanged(before, self.mesh)
        return msg


class TestBuild(BuildCase):
    def test_creates_quad_object_and_leaves_sources(self):
        arm = self.rig(self.bones)
        self.use(arm)
        mesh_before = self.bridge.mesh_data_snapshot(self.mesh.data)
        arm_before = _armature_snapshot(arm)
        mw_before = helpers.to_np(self.mesh.matrix_world)
        self.assertEqual(bpy.ops.polypipe.build_polypipe(), {'FINISHED'})
        obj = bpy.data.objects.get(self.result_name)
        self.assertIsNotNone(obj, "no %s" % self.result_name)
        self.assertEqual(obj.type, 'MESH')
        me = obj.data
        self.assertGreater(len(me.polygons), 0)
        totals = np.empty(len(me.polygons), dtype=np.int32)
        me.polygons.foreach_get("loop_total", totals)
        self.assertTrue((totals == 4).all(), "not quad-only: face sizes %s" % np.unique(totals))
        self.assertEqual(obj["polypipe_quads"], len(me.polygons))
        self.assertEqual(obj["polypipe_vertices"], len(me.vertices))
        self.assertIn("polypipe_genus", obj)
        self.assertIn("polypipe_rings", obj)
        self.assertEqual(obj["polypipe_genus"], 0)
        self.assertIn("polypipe_part", me.attributes)
        np.testing.assert_allclose(helpers.to_np(obj.matrix_world), mw_before, atol=1e-7)
        self.assertEqual(set(obj.users_collection), set(self.mesh.users_collection))
        # sources untouched
        mesh_after = self.bridge.mesh_data_snapshot(self.mesh.data)
        for k in mesh_before:
            self.assertEqual(mesh_before[k].tobytes(), mesh_after[k].tobytes(), k)
        np.testing.assert_array_equal(helpers.to_np(self.mesh.matrix_world), mw_before)
        arm_after = _armature_snapshot(arm)
        self.assertEqual(arm_before[0], arm_after[0])
        np.testing.assert_array_equal(arm_before[1], arm_after[1])
        self.assertEqual(arm_before[2], arm_after[2])
        np.testing.assert_array_equal(arm_before[3], arm_after[3])
        # the poly-pipe wraps the bones: its vertices lie within the mesh's bounding box (local frame)
        V = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.vertices.foreach_get("co", V)
        V = V.reshape(-1, 3)
        src = mesh_before["co"].reshape(-1, 3)
        pad = 1e-3 * np.linalg.norm(src.max(0) - src.min(0))
        self.assertTrue((V >= src.min(0) - pad).all() and (V <= src.max(0) + pad).all())

    def test_rerun_replaces_result(self):
        arm = self.rig(self.bones)
        self.use(arm)
        bpy.ops.polypipe.build_polypipe()
        first = bpy.data.objects[self.result_name]
        first_data = first.data.name
        n_objects, n_meshes = len(bpy.data.objects), len(bpy.data.meshes)
        bpy.ops.polypipe.build_polypipe()
        self.assertEqual(len(bpy.data.objects), n_objects, "a second run stacked a duplicate object")
        self.assertEqual(len(bpy.data.meshes), n_meshes, "the old result mesh was not freed")
        self.assertNotIn(self.result_name + ".001", bpy.data.objects)
        self.assertIs(bpy.data.objects[self.result_name], first)
        self.assertTrue(all(p.loop_total == 4 for p in first.data.polygons))
        self.assertTrue(first_data)

    def test_uses_selection_without_settings(self):
        arm = self.rig(self.bones)
        for o in bpy.context.view_layer.objects:
            o.select_set(False)
        self.mesh.select_set(True)
        arm.select_set(True)
        bpy.context.view_layer.objects.active = self.mesh
        self.assertIsNone(bpy.context.scene.polypipe.mesh)
        self.assertEqual(bpy.ops.polypipe.build_polypipe(), {'FINISHED'})
        self.assertIn(self.result_name, bpy.data.objects)

    def test_undo_removes_result(self):
        arm = self.rig(self.bones)
        self.use(arm)
        self.assertUndoRemovesResult(lambda: bpy.ops.polypipe.build_polypipe('EXEC_DEFAULT', True),
                                     self.mesh, self.result_name)


class TestBuildErrors(BuildCase):
    def _top(self):
        # the joint with the largest z, and a point far outside the mesh beyond it
        heads = [(b["tail"], b["name"]) for b in self.bones]
        tail, name = max(heads, key=lambda t: t[0][2])
        return tail, name

    def test_bone_outside_mesh(self):
        tail, name = self._top()
        far = [tail[0], tail[1], tail[2] + 5.0]
        bones = [dict(b) for b in self.bones] + [helpers.bone("outside", tail, far, parent=name)]
        self.assertBuildFails(self.rig(bones), bone="outside")

    def test_disconnected_armature(self):
        # cut the first bone in two with a gap in the middle: both halves stay inside the mesh, and
        # since a genus-0 skeleton is a tree, the skeleton falls apart into two pieces
        b0 = self.bones[0]
        h, t = np.array(b0["head"]), np.array(b0["tail"])
        d = t - h
        bones = [dict(b) for b in self.bones[1:]] + [
            helpers.bone(b0["name"], h, h + 0.35 * d, axis_head=b0["axis_head"]),
            helpers.bone("floating", h + 0.65 * d, t, axis_tail=b0["axis_tail"]),
        ]
        for b in bones:
            if b["parent"] == b0["name"]:
                b["parent"] = ""
        self.assertBuildFails(self.rig(bones))

    def test_missing_armature(self):
        bpy.context.scene.polypipe.mesh = self.mesh
        bpy.context.view_layer.objects.active = self.mesh
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.build_polypipe()
        self.assertIn("armature", str(cm.exception))
        self.assertNotIn(self.result_name, bpy.data.objects)

    def test_wrong_object_type_in_settings(self):
        arm = self.rig(self.bones)
        s = bpy.context.scene.polypipe
        s.mesh = arm           # Python can bypass the pointer's poll
        s.armature = arm
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.build_polypipe()
        self.assertIn("not a mesh", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
