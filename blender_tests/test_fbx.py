"""A third-party rig: import a rigged FBX from Debian's assimp-testmodels and export its armature as
skeleton JSON, then bring it back."""

import json
import os
import unittest

import bpy
import numpy as np

import helpers

RIGS = ("huesitos.fbx", "animation_with_skeleton.fbx")


class TestFbxRig(helpers.NativeTempDirTestCase):
    def _import(self, name):
        path = os.path.join(helpers.FBX_DIR, name)
        if not os.path.isfile(path):
            self.skipTest("%s missing (apt-get install assimp-testmodels)" % path)
        self.assertEqual(bpy.ops.import_scene.fbx(filepath=path), {'FINISHED'})
        arms = [o for o in bpy.data.objects if o.type == 'ARMATURE']
        self.assertEqual(len(arms), 1, "expected one armature in %s" % name)
        return arms[0]

    def test_export_third_party_rig(self):
        bridge = helpers.addon_module("bridge")
        engine = helpers.addon_module("engine")
        for name in RIGS:
            with self.subTest(name):
                helpers.clear_scene()
                arm = self._import(name)
                out = os.path.join(self.tmp.name, name + ".json")
                res = bpy.ops.polypipe.export_skeleton_json(filepath=out, armature_name=arm.name,
                                                            use_mesh_frame=False)
                self.assertEqual(res, {'FINISHED'})
                with open(out, encoding="utf-8") as fh:
                    doc = json.load(fh)
                self.assertEqual(doc["format"], "polypipe-skeleton")
                self.assertEqual(doc["model"], arm.name)
                sk = engine.load_skeleton(out)
                bones = {b["name"]: b for b in sk["bones"]}
                self.assertEqual(set(bones), set(arm.data.bones.keys()))
                mw = helpers.to_np(arm.matrix_world)
                for b in arm.data.bones:
                    world_head = mw[:3, :3] @ np.array(b.head_local) + mw[:3, 3]
                    world_tail = mw[:3, :3] @ np.array(b.tail_local) + mw[:3, 3]
                    scale = 1.0 + np.abs(world_head).max()
                    np.testing.assert_allclose(bones[b.name]["head"], world_head, atol=1e-5 * scale)
                    np.testing.assert_allclose(bones[b.name]["tail"], world_tail, atol=1e-5 * scale)
                    self.assertEqual(bones[b.name]["parent"], b.parent.name if b.parent else "")
                # and back: an armature with the same bones in world space
                before = set(bpy.data.objects.keys())
                self.assertEqual(bpy.ops.polypipe.import_skeleton_json(filepath=out, use_mesh_frame=False),
                                 {'FINISHED'})
                (new,) = set(bpy.data.objects.keys()) - before
                self.assertBonesClose(bridge.armature_to_bones(bpy.data.objects[new]),
                                      bridge.armature_to_bones(arm), tol=1e-5 * max(1.0, _extent(arm)))

    def test_export_in_skinned_mesh_frame(self):
        bridge = helpers.addon_module("bridge")
        arm = self._import(RIGS[0])
        meshes = [o for o in bpy.data.objects if o.type == 'MESH']
        self.assertTrue(meshes)
        mesh = meshes[0]
        out = os.path.join(self.tmp.name, "rig.json")
        res = bpy.ops.polypipe.export_skeleton_json(filepath=out, armature_name=arm.name, mesh_name=mesh.name)
        self.assertEqual(res, {'FINISHED'})
        sk = helpers.addon_module("engine").load_skeleton(out)
        self.assertEqual(sk["model"], mesh.name)
        self.assertBonesClose(sk["bones"], bridge.armature_to_bones(arm, mesh), tol=1e-9)


def _extent(arm):
    pts = np.array([list(b.head_local) for b in arm.data.bones] + [list(b.tail_local) for b in arm.data.bones])
    return float(np.abs(pts).max())


if __name__ == "__main__":
    unittest.main()
