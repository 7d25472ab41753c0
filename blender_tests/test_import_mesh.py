"""polypipe.import_mesh_file: OFF/OBJ/PLY through the core's reader into a new mesh object (Blender 3.4
has no OFF importer); bad files end in an ERROR report, no object."""

import os

import bpy
import numpy as np

import helpers


def _object_arrays(obj):
    me = obj.data
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    me.calc_loop_triangles()
    tri = np.empty(len(me.loop_triangles) * 3, dtype=np.int32)
    me.loop_triangles.foreach_get("vertices", tri)
    return co.reshape(-1, 3).astype(np.float64), tri.reshape(-1, 3)


class TestImportMesh(helpers.NativeTempDirTestCase):
    def test_registered_and_in_import_menu(self):
        self.assertTrue(hasattr(bpy.ops.polypipe, "import_mesh_file"))
        self.assertIn("POLYPIPE_OT_import_mesh_file", dir(bpy.types))
        funcs = getattr(bpy.types.TOPBAR_MT_file_import.draw, "_draw_funcs", ())
        self.assertTrue(any(getattr(f, "__module__", "").startswith(helpers.ADDON) for f in funcs),
                        "no PolyPipe entry in File > Import")

    def test_off_matches_file_and_core_reader(self):
        path = helpers.require_mesh(self, helpers.ELLIPSOID)
        self.assertEqual(bpy.ops.polypipe.import_mesh_file(filepath=path), {'FINISHED'})
        obj = bpy.data.objects.get("ellipsoid")
        self.assertIsNotNone(obj, "no object named after the file")
        self.assertEqual(obj.type, 'MESH')
        self.assertIs(bpy.context.view_layer.objects.active, obj)
        self.assertTrue(obj.select_get())
        self.assertIs(bpy.context.scene.polypipe.mesh, obj)
        V, F = _object_arrays(obj)
        Vf, faces = helpers.read_off(path)           # independent reader: same vertices, same order
        self.assertEqual(V.shape, Vf.shape)
        self.assertLessEqual(np.abs(V - Vf).max(), 1e-6)
        Vc, Fc = self.engine.read_mesh(path)          # the core's triangles, unchanged
        self.assertEqual(sorted(map(tuple, np.sort(F, axis=1))), sorted(map(tuple, np.sort(Fc, axis=1))))
        self.assertEqual(len(F), sum(len(f) - 2 for f in faces))

    def test_obj_and_ply_quads_are_triangulated(self):
        V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
        quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
        obj_path = os.path.join(self.tmp.name, "cube.obj")
        with open(obj_path, "w") as fh:
            fh.writelines("v %g %g %g\n" % v for v in V)
            fh.writelines("f %d %d %d %d\n" % tuple(i + 1 for i in q) for q in quads)
        ply_path = os.path.join(self.tmp.name, "cube.ply")
        with open(ply_path, "w") as fh:
            fh.write("ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n")
            fh.writelines("%g %g %g\n" % v for v in V)
            fh.writelines("4 %d %d %d %d\n" % q for q in quads)
        for path, name in ((obj_path, "cube_obj"), (ply_path, "cube_ply")):
            self.assertEqual(bpy.ops.polypipe.import_mesh_file(filepath=path, object_name=name,
                                                               set_as_target=False), {'FINISHED'})
            obj = bpy.data.objects[name]
            Vb, Fb = _object_arrays(obj)
            self.assertEqual(len(Vb), 8, name)
            self.assertEqual(len(Fb), 12, name)
            self.assertLessEqual(np.abs(Vb - np.array(V, dtype=np.float64)).max(), 1e-6, name)
            self.assertTrue(all(len(p.vertices) == 3 for p in obj.data.polygons), name)
        self.assertIsNone(bpy.context.scene.polypipe.mesh, "set_as_target=False changed the panel mesh")

    def test_bad_files_report_errors(self):
        garbage = os.path.join(self.tmp.name, "garbage.off")
        with open(garbage, "w") as fh:
            fh.write("this is not an OFF file\n")
        txt = os.path.join(self.tmp.name, "mesh.txt")
        with open(txt, "w") as fh:
            fh.write("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
        cases = ((os.path.join(self.tmp.name, "missing.off"), "missing.off"),
                 (garbage, "garbage.off"), (txt, "unsupported"))
        for path, expect in cases:
            before = set(bpy.data.objects.keys())
            with self.assertRaises(RuntimeError) as cm:   # ERROR report
                bpy.ops.polypipe.import_mesh_file(filepath=path)
            msg = str(cm.exception)
            self.assertIn("PolyPipe", msg)
            self.assertIn(expect, msg)
            self.assertNotIn("internal error", msg)
            self.assertEqual(set(bpy.data.objects.keys()), before, path)
