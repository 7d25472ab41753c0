"""Every skeleton fixture in data/skeletons whose mesh is available goes through the add-on's whole path:
mesh object with a transform -> Import Skeleton JSON (mesh frame) -> Build Poly-Pipe -> a quad-only result
whose genus is the mesh's.  Every fixture is ours and must be accepted; a rejection fails the test (after
checking it came as a clean ERROR report, not a crash)."""

import os
import unittest

import bpy
import numpy as np

import helpers

MAX_VERTICES = 60000


class TestFixtures(helpers.BlenderTestCase):
    def test_fixtures_through_the_addon(self):
        helpers.require_native(self)
        pairs = helpers.skeleton_fixtures()
        if not pairs:
            self.skipTest("no fixture in data/skeletons with an available mesh")
        built = 0
        for jp, mp in pairs:
            label = os.path.relpath(jp, helpers.ROOT)
            V_file, faces = helpers.read_off(mp)
            if len(V_file) > MAX_VERTICES:
                continue
            with self.subTest(label):
                helpers.clear_scene()
                mesh = helpers.load_off_object(mp, matrix_world=helpers.sample_matrix())
                bpy.context.scene.polypipe.mesh = mesh
                self.assertEqual(bpy.ops.polypipe.import_skeleton_json(filepath=jp, use_mesh_frame=True),
                                 {'FINISHED'})
                try:
                    bpy.ops.polypipe.build_polypipe()
                except RuntimeError as exc:
                    msg = str(exc)
                    self.assertIn("PolyPipe", msg)
                    self.assertNotIn("internal error", msg)
                    self.fail("%s rejected by the core: %s" % (label, msg))
                obj = bpy.data.objects[mesh.name + ".polypipe"]
                sizes = np.empty(len(obj.data.polygons), dtype=np.int32)
                obj.data.polygons.foreach_get("loop_total", sizes)
                self.assertTrue(len(sizes) and (sizes == 4).all())
                self.assertEqual(obj["polypipe_genus"], helpers._genus(faces), label)
                me = obj.data
                chi = len(me.vertices) - len(me.edges) + len(me.polygons)
                self.assertEqual(chi, 2 - 2 * obj["polypipe_genus"], "%s: result is not closed" % label)
                built += 1
        print("test_fixtures: built %d of %d fixture(s)" % (built, len(pairs)))
        self.assertGreater(built, 0)


if __name__ == "__main__":
    unittest.main()
