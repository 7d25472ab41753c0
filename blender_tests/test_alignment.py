"""Feature alignment (paper, Fig. 8) in Blender: after a group run, moving one vertex of a model's
"<mesh>.polypipe" object and running again puts a patch corner of that model's quad mesh where the vertex
was moved to (snapped onto the surface), leaves the other poly-pipe vertices where they were, keeps every
model's faces identical, and keeps the vertex pinned on later runs.  Group: CGAL homer and a moved,
scaled copy of it (small, so two runs stay short)."""

import os

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Vector

import helpers

FAST = {"target_quads": 1500, "smoothing_iterations": 5, "compute_metrics": False}
MOVED = 7   # the poly-pipe vertex the artist drags


def _drag_target(pipe_vertices, pipe):
    """Where the artist drags vertex MOVED: a third of the way to the far corner of one of its quads (off
    the surface)."""
    corners = list(next(p for p in pipe.data.polygons if MOVED in p.vertices).vertices)
    far = corners[(corners.index(MOVED) + 2) % 4]
    return pipe_vertices[MOVED] + (pipe_vertices[far] - pipe_vertices[MOVED]) / 3.0


def _faces(me):
    loops = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", loops)
    return loops


class TestFeatureAlignment(helpers.NativeTestCase):
    def setUp(self):
        super().setUp()
        path = helpers.require_mesh(self, "homer.off")
        skeleton = os.path.join(helpers.SKELETON_DIR, "humanoid", "homer.json")
        bones = self.engine.load_skeleton(skeleton)["bones"]
        s = bpy.context.scene.polypipe
        for key, value in FAST.items():
            setattr(s, key, value)
        s.make_morph = False
        self.meshes = []
        for name, matrix in (("homer", Matrix()), ("homer_big", Matrix.Translation((2.0, 0.0, 0.0))
                                                    @ Matrix.Diagonal((1.3, 1.1, 1.2, 1.0)))):
            mesh = helpers.load_off_object(path, name=name)
            mesh.data.transform(matrix)           # a differently shaped model in its own file frame
            moved = [dict(b, head=list(matrix @ Vector(b["head"])), tail=list(matrix @ Vector(b["tail"])))
                     for b in bones]
            arm = self.bridge.bones_to_armature(moved, name=name + ".rig", mesh_obj=mesh)
            row = s.group.add()
            row.mesh, row.armature = mesh, arm
            self.meshes.append(mesh)

    def tearDown(self):
        s = bpy.context.scene.polypipe
        s.group.clear()
        for key in list(FAST) + ["make_morph"]:
            s.property_unset(key)
        super().tearDown()

    def _snapped(self, mesh, point):
        """The closest point of ``mesh``'s surface to ``point`` (its local frame)."""
        V, F = self.bridge.mesh_to_arrays(mesh)
        face, bary = self.engine.locate_on_surface(V, F, point[None, :])
        return bary[0] @ V[F[face[0]]]

    def _run(self):
        self.assertEqual(bpy.ops.polypipe.quadrangulate_group(), {'FINISHED'})
        return [bpy.data.objects[m.name + ".quads"] for m in self.meshes]

    def test_moved_vertex_leads_the_quads_and_stays_pinned(self):
        self._run()
        pipe = bpy.data.objects["homer_big.polypipe"]
        before = self.bridge.mesh_vertices(pipe.data)
        diag = float(np.linalg.norm(before.max(0) - before.min(0)))
        target = _drag_target(before, pipe)
        old_quads = self.bridge.mesh_vertices(bpy.data.objects["homer_big.quads"].data)
        # as the artist does it: in Edit Mode, and rerun from there
        for o in bpy.context.selected_objects:
            o.select_set(False)
        bpy.context.view_layer.objects.active = pipe
        pipe.select_set(True)
        bpy.ops.object.mode_set(mode='EDIT')
        bm = bmesh.from_edit_mesh(pipe.data)
        bm.verts.ensure_lookup_table()
        bm.verts[MOVED].co = target
        bmesh.update_edit_mesh(pipe.data)

        quads = self._run()
        self.assertEqual(bpy.context.object.mode, 'OBJECT')
        pipe = bpy.data.objects["homer_big.polypipe"]
        after = self.bridge.mesh_vertices(pipe.data)
        snapped = self._snapped(self.meshes[1], target)
        self.assertLess(float(np.linalg.norm(after[MOVED] - snapped)), 1e-6 * diag)
        self.assertGreater(float(np.linalg.norm(after[MOVED] - before[MOVED])), 1e-3 * diag)
        others = np.arange(len(after)) != MOVED
        self.assertLess(float(np.abs(after[others] - before[others]).max()), 1e-6 * diag,
                        "the other poly-pipe vertices moved")
        pinned = np.empty(len(after), dtype=np.int32)
        pipe.data.attributes[self.bridge.PINNED_ATTRIBUTE].data.foreach_get("value", pinned)
        self.assertEqual(list(np.flatnonzero(pinned)), [MOVED])
        # a patch corner of the quad mesh sits there now, and did not before
        new_quads = self.bridge.mesh_vertices(quads[1].data)
        self.assertLess(float(np.linalg.norm(new_quads - after[MOVED], axis=1).min()), 1e-5 * diag)
        self.assertGreater(float(np.linalg.norm(old_quads - after[MOVED], axis=1).min()), 1e-3 * diag)
        # still compatible
        np.testing.assert_array_equal(_faces(quads[0].data), _faces(quads[1].data))

        # a third run keeps the placement (the vertex is pinned, not reset to its radial projection)
        self._run()
        again = self.bridge.mesh_vertices(bpy.data.objects["homer_big.polypipe"].data)
        self.assertLess(float(np.abs(again - after).max()), 1e-6 * diag)

    def test_undo_removes_the_group_results(self):
        before = [self.bridge.mesh_data_snapshot(m.data) for m in self.meshes]
        names = [m.name for m in self.meshes]
        objects = set(bpy.data.objects.keys())
        bpy.ops.ed.undo_push(message="before PolyPipe group")
        self.assertEqual(bpy.ops.polypipe.quadrangulate_group('EXEC_DEFAULT', True), {'FINISHED'})
        self.assertIn("homer.quads", bpy.data.objects)
        bpy.ops.ed.undo()
        self.assertEqual(set(bpy.data.objects.keys()), objects)
        for name, snap in zip(names, before):
            self.assertMeshDataUnchanged(snap, bpy.data.objects[name])

    def test_single_model_quadrangulate_follows_a_moved_vertex(self):
        s = bpy.context.scene.polypipe
        mesh = self.meshes[0]
        s.mesh, s.armature = mesh, bpy.data.objects[mesh.name + ".rig"]
        try:
            self.assertEqual(bpy.ops.polypipe.build_polypipe(), {'FINISHED'})
            pipe = bpy.data.objects[mesh.name + ".polypipe"]
            V = self.bridge.mesh_vertices(pipe.data)
            diag = float(np.linalg.norm(V.max(0) - V.min(0)))
            target = _drag_target(V, pipe)
            pipe.data.vertices[MOVED].co = target
            self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'FINISHED'})
        finally:
            s.mesh = s.armature = None
        snapped = self._snapped(mesh, target)
        quads = self.bridge.mesh_vertices(bpy.data.objects[mesh.name + ".quads"].data)
        self.assertLess(float(np.linalg.norm(quads - snapped, axis=1).min()), 1e-5 * diag)

    def test_group_job_cancels_on_its_worker_thread(self):
        """The work of Quadrangulate Group on a worker thread (as the modal run does it) stops when
        cancelled and leaves the scene alone."""
        ops, group = helpers.addon_module("operators"), helpers.addon_module("group")
        _pairs, ref, models = group.read_group(bpy.context.scene.polypipe)
        objects = set(bpy.data.objects.keys())

        def work(progress):
            return self.engine.quadrangulate_compatible(models, ref, target_quads=1000, progress=progress)
        job = ops.Job(work, "group")
        on_main = helpers.run_cancelled_at(job, "partition")
        self.assertTrue(job.done(), "worker did not finish")
        self.assertTrue(on_main and not any(on_main), "progress ran on the main thread")
        self.assertTrue(job.cancelled, "job ended with %r" % (job.error,))
        self.assertIsNone(job.result)
        self.assertEqual(set(bpy.data.objects.keys()), objects)
