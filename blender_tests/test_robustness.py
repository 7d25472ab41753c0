"""Bad input in Blender (docs/robustness.md): each defective mesh gives an ERROR report naming the defect,
no new object or data, and the source mesh and armature byte-identical; cancelling a long Quadrangulate
(CGAL's man subdivided to 140k triangles) in the middle leaves the whole scene as it was, an earlier
result included.  Meshes are CGAL data-set files where one has the defect, built from them otherwise."""

import os
import sys
import unittest

import bpy
import numpy as np

import helpers

sys.path.insert(0, os.path.join(helpers.ROOT, "scripts"))
from benchlib import split_triangles  # noqa: E402


def _off(name):
    return helpers.read_off(helpers.mesh_path(name))


def _tri_array(faces):
    return np.array(faces, dtype=np.int64).reshape(-1, 3)


def _two_spheres_touching():
    """Two copies of larger_sphere sharing one vertex (a non-manifold vertex)."""
    V, faces = _off("larger_sphere.off")
    F = _tri_array(faces)
    right, left = int(V[:, 0].argmax()), int(V[:, 0].argmin())
    V2 = V + (V[right] - V[left])
    F2 = F + len(V)
    F2[F2 == left + len(V)] = right
    return np.vstack([V, V2]), np.vstack([F, F2]).tolist()


def _two_tetrahedra_on_an_edge():
    """CGAL's tetrahedron and its half-turn about edge (0, 1): four faces on that edge."""
    V, faces = _off("tetrahedron.off")
    F = _tri_array(faces)
    a, axis = V[0], (V[1] - V[0]) / np.linalg.norm(V[1] - V[0])
    radial = (V - a) - np.outer((V - a) @ axis, axis)
    V2 = V - 2 * radial
    F2 = F + len(V)
    F2[F2 == len(V)] = 0
    F2[F2 == len(V) + 1] = 1
    return np.vstack([V, V2]), np.vstack([F, F2]).tolist()


def _sphere_soup():
    """larger_sphere with every face on its own three vertices (as an STL import without merging)."""
    V, faces = _off("larger_sphere.off")
    F = _tri_array(faces)
    return V[F.ravel()], np.arange(3 * len(F)).reshape(-1, 3).tolist()


def _sphere_with_nan():
    V, faces = _off("larger_sphere.off")
    V = V.copy()
    V[5, 1] = float("nan")
    return V, faces


def _stl_bunny():
    """npm stl-models' Stanford bunny (the scan's holes at its base) as Blender's STL import makes it."""
    path = os.path.join(helpers.NPM_DIR, "stl-models", "objects", "bunny.bin.stl")
    if not os.path.isfile(path):
        raise unittest.SkipTest("%s missing (scripts/install_npm_models.sh)" % path)
    before = set(bpy.data.objects)
    bpy.ops.import_mesh.stl(filepath=path)
    (obj,) = set(bpy.data.objects) - before
    V, F = helpers.addon_module("bridge").mesh_to_arrays(obj)
    bpy.data.objects.remove(obj)
    return V, F.tolist()


# (case, mesh builder -> (V, faces), text the error must contain)
BAD_MESHES = (
    ("open (CGAL lion)", lambda: _off("lion.off"), "not closed: 205 boundary edges around"),
    ("open with holes (CGAL elephant-with-holes)", lambda: _off("elephant-with-holes.off"), "not closed"),
    ("open with holes (npm stl-models bunny through Blender's STL import)", _stl_bunny,
     "not closed: 223 boundary edges around"),
    ("three components (CGAL blobby_3cc)", lambda: _off("blobby_3cc.off"), "3 connected components"),
    ("non-manifold vertex", _two_spheres_touching, "non-manifold vertices where separate sheets touch"),
    ("non-manifold edge", _two_tetrahedra_on_an_edge, "shared by 4 faces"),
    ("duplicate vertices", _sphere_soup, "vertices there duplicate others (merge them"),
    ("zero-area faces (CGAL degtri_sliding)", lambda: _off("degtri_sliding.off"), "zero-area"),
    ("NaN coordinate", _sphere_with_nan, "vertex 5 is not finite"),
    ("empty mesh", lambda: (np.zeros((0, 3)), []), "has no faces"),
)


class RobustCase(helpers.NativeTestCase):
    def target(self, name, V, faces, bones=None):
        """The mesh object and an armature (one bone through the middle unless ``bones``) set as the
        panel's targets."""
        mesh = self.bridge.new_mesh_object(name, V, faces, matrix_world=helpers.sample_matrix())
        if bones is None:
            finite = V[np.isfinite(V).all(axis=1)] if len(V) else np.zeros((1, 3))
            lo, hi = finite.min(axis=0), finite.max(axis=0)
            mid, half = 0.5 * (lo + hi), np.zeros(3)
            half[int(np.argmax(hi - lo))] = 0.1 * float(np.max(hi - lo)) + 1e-3
            bones = [helpers.bone("body", mid - half, mid + half)]
        arm = self.bridge.bones_to_armature(bones, name="rig", mesh_obj=mesh)
        bpy.context.view_layer.update()
        s = bpy.context.scene.polypipe
        s.mesh, s.armature = mesh, arm
        return mesh, arm

    def scene_state(self):
        """Names, transforms and raw data of every object (what a run must not change when it fails)."""
        state = {}
        for obj in bpy.data.objects:
            entry = {"matrix": helpers.to_np(obj.matrix_world).tobytes(), "data": obj.data.name if obj.data else ""}
            if obj.type == 'MESH':
                entry.update({k: v.tobytes() for k, v in self.bridge.mesh_data_snapshot(obj.data).items()})
            elif obj.type == 'ARMATURE':
                bones = obj.data.bones
                heads = np.empty(len(bones) * 3, dtype=np.float32)
                bones.foreach_get("head_local", heads)
                entry["bones"] = heads.tobytes()
            state[obj.name] = entry
        return state, len(bpy.data.meshes), len(bpy.data.armatures)


class TestBadMeshes(RobustCase):
    def test_each_defect_is_named_and_nothing_changes(self):
        for case, build, expected in BAD_MESHES:
            with self.subTest(case=case):
                helpers.clear_scene()
                try:
                    V, faces = build()
                except unittest.SkipTest as skip:
                    self.skipTest(str(skip))
                self.target("bad", np.asarray(V, dtype=np.float64).reshape(-1, 3), faces)
                before = self.scene_state()
                for op in (bpy.ops.polypipe.build_polypipe, bpy.ops.polypipe.quadrangulate):
                    with self.assertRaises(RuntimeError) as cm:    # bpy.ops raises for an ERROR report
                        op()
                    msg = str(cm.exception)
                    self.assertIn("PolyPipe", msg)
                    self.assertIn(expected, msg)
                    self.assertNotIn("Traceback", msg)
                    self.assertNotIn("internal error", msg)
                    self.assertEqual(self.scene_state(), before, "%s changed the scene" % op.idname_py())

    def test_ngons_are_triangulated_and_their_genus_counts(self):
        # CGAL's double-torus-example.off: quads and 5- to 7-gons, closed, genus 2.  Blender triangulates
        # the n-gons; the mesh is accepted, so the one-bone skeleton's ring count is what is refused.
        V, faces = _off("double-torus-example.off")
        self.assertGreater(max(len(f) for f in faces), 4)
        self.target("double_torus", V, faces)
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.build_polypipe()
        self.assertIn("0 ring(s) but the mesh has genus 2", str(cm.exception))


class TestCancelledLongRun(RobustCase):
    def test_cancel_mid_run_leaves_scene_as_it_was(self):
        ops = helpers.addon_module("operators")
        V, faces = _off("man.off")
        bones = self.engine.load_skeleton(os.path.join(helpers.SKELETON_DIR, "man.json"))["bones"]
        mesh, _arm = self.target("man", V, faces, bones)
        s = bpy.context.scene.polypipe
        s.target_quads, s.smoothing_iterations, s.compute_metrics = 1000, 5, False
        self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'FINISHED'})   # an earlier result to keep
        # The same surface with every triangle split in four (140k triangles): a long run.
        big_V, big_F = split_triangles(V, _tri_array(faces), 2)
        old = mesh.data
        mesh.data = self.bridge.new_mesh_data("man_fine", big_V, big_F)
        bpy.data.meshes.remove(old)
        s.target_quads = 8000
        before = self.scene_state()
        stages = []
        original = ops._Progress.__call__

        def cancel_at_parameterize(progress, stage, fraction):
            stages.append(stage)
            original(progress, stage, fraction)
            return stage != "parameterize"

        ops._Progress.__call__ = cancel_at_parameterize
        try:
            self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'CANCELLED'})
        finally:
            ops._Progress.__call__ = original
        self.assertIn("partition", stages, "cancelled before the long stages started")
        self.assertEqual(stages[-1], "parameterize", "the run went on after the cancel")
        self.assertEqual(self.scene_state(), before)


if __name__ == "__main__":
    unittest.main()
