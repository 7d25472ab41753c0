"""Armature -> skeleton JSON -> armature keeps names, heads, tails, parents and axis flags (1e-6)."""

import json
import os
import unittest

import bpy
import numpy as np

import helpers

# A hand-drawn skeleton in ellipsoid.off's frame with a branch node (3 bones meet, two marked axis) and a
# ring (a chain whose last tail lands on its first head) - exercises every field of the format.
SAMPLE = [
    helpers.bone("spine", (0.0, 0.0, -0.3), (0.0, 0.0, 0.0)),
    helpers.bone("neck", (0.0, 0.0, 0.0), (0.0, 0.0, 0.3), parent="spine", axis_head=True),
    helpers.bone("arm.L", (0.0, 0.0, 0.0), (0.12, 0.0, 0.05), parent="spine"),
    helpers.bone("ring.1", (0.0, 0.0, 0.3), (0.05, 0.1, 0.35), parent="neck", axis_tail=True),
    helpers.bone("ring.2", (0.05, 0.1, 0.35), (0.0, 0.0, 0.3), parent="ring.1"),
]
SAMPLE[0]["axis_tail"] = True


def _fixture_sets():
    engine = helpers.addon_module("engine")
    sets = [("sample", SAMPLE)]
    for jp, _mp in helpers.skeleton_fixtures():
        sets.append((os.path.basename(jp), engine.load_skeleton(jp)["bones"]))
    return sets


class TestRoundTrip(helpers.NativeTempDirTestCase):
    def _roundtrip(self, bones, mesh=None):
        bridge = helpers.addon_module("bridge")
        arm = bridge.bones_to_armature(bones, name="src", mesh_obj=mesh)
        path = os.path.join(self.tmp.name, "sk.json")
        bpy.context.scene.polypipe.mesh = mesh
        res = bpy.ops.polypipe.export_skeleton_json(filepath=path, armature_name=arm.name,
                                                    use_mesh_frame=mesh is not None, model="m")
        self.assertEqual(res, {'FINISHED'})
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
        self.assertEqual(doc["format"], "polypipe-skeleton")
        self.assertEqual(doc["model"], "m")
        names_before = set(bpy.data.objects.keys())
        res = bpy.ops.polypipe.import_skeleton_json(filepath=path, use_mesh_frame=mesh is not None,
                                                    mesh_name=mesh.name if mesh else "")
        self.assertEqual(res, {'FINISHED'})
        (new,) = set(bpy.data.objects.keys()) - names_before
        new = bpy.data.objects[new]
        self.assertEqual(new.type, 'ARMATURE')
        self.assertIs(bpy.context.scene.polypipe.armature, new)
        return arm, new, doc

    def test_roundtrip_world(self):
        bridge = helpers.addon_module("bridge")
        for label, bones in _fixture_sets():
            with self.subTest(label):
                arm, new, doc = self._roundtrip(bones)
                # Blender keeps bones in single precision: 1e-6 of the skeleton's size.
                pts = np.array([b["head"] for b in bones] + [b["tail"] for b in bones], dtype=float)
                tol = 1e-6 * max(1.0, float(np.linalg.norm(pts.max(0) - pts.min(0))))
                self.assertBonesClose(bridge.armature_to_bones(new), bones, tol=tol, msg=label)
                self.assertBonesClose(bridge.armature_to_bones(new), bridge.armature_to_bones(arm),
                                      tol=tol, msg=label)
                self.assertEqual(len(doc["bones"]), len(bones))

    def test_roundtrip_mesh_frame(self):
        bridge = helpers.addon_module("bridge")
        path = helpers.require_mesh(self, helpers.ELLIPSOID)
        mesh = helpers.load_off_object(path, matrix_world=helpers.sample_matrix())
        arm, new, doc = self._roundtrip(SAMPLE, mesh)
        self.assertBonesClose(bridge.armature_to_bones(new, mesh), SAMPLE, tol=1e-6)
        # the file holds the mesh-frame coordinates (as the mesh file has them), not world ones
        in_file = {d["name"]: d for d in doc["bones"]}
        for b in SAMPLE:
            np.testing.assert_allclose(in_file[b["name"]]["head"], b["head"], atol=1e-6)
            np.testing.assert_allclose(in_file[b["name"]]["tail"], b["tail"], atol=1e-6)
        # the armature follows the mesh's transform
        np.testing.assert_allclose(helpers.to_np(new.matrix_world), helpers.to_np(mesh.matrix_world),
                                   atol=1e-6)

    def test_connected_and_flags(self):
        bridge = helpers.addon_module("bridge")
        arm = bridge.bones_to_armature(SAMPLE, name="rig")
        b = arm.data.bones
        self.assertTrue(b["neck"].use_connect)        # head == parent's tail
        self.assertTrue(b["ring.2"].use_connect)
        self.assertTrue(b["ring.1"].use_connect)
        self.assertFalse(b["spine"].use_connect)
        self.assertTrue(b["neck"].polypipe_axis_head)
        self.assertTrue(b["spine"].polypipe_axis_tail)
        self.assertFalse(b["arm.L"].polypipe_axis_head)
        self.assertEqual(b["arm.L"].parent.name, "spine")

    def test_engine_json_text(self):
        engine = helpers.addon_module("engine")
        text = engine.skeleton_to_json(SAMPLE, "ellipsoid")
        back = engine.skeleton_from_json(text)
        self.assertEqual(back["model"], "ellipsoid")
        self.assertBonesClose(back["bones"], SAMPLE, tol=1e-12)

    def test_import_bad_file_reports_error(self):
        path = os.path.join(self.tmp.name, "bad.json")
        with open(path, "w") as fh:
            fh.write('{"format": "something-else", "bones": []}')
        before = len(bpy.data.objects)
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.import_skeleton_json(filepath=path, use_mesh_frame=False)
        self.assertIn("PolyPipe", str(cm.exception))
        self.assertEqual(len(bpy.data.objects), before)

    def test_export_without_armature_reports_error(self):
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.export_skeleton_json(filepath=os.path.join(self.tmp.name, "x.json"))
        self.assertIn("armature", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
