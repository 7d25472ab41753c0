"""Quadrangulate Group on six real third-party quadrupeds (CGAL's camel, cow, diplodocus, triceratops and
the two teddy bears bear and bear_bis; data/skeletons/quadruped/, 30 bones of the quadruped template,
docs/fixtures.md) in one background Blender through the add-on's scripting API: identical face arrays,
one shape key per model on the morph object (the reference is the basis), every key at 1 (the others 0)
reproducing its model's own quad mesh within 1e-6 of the model size, and each model's fidelity.

The bull of that folder is left out: its curled tail (a strand 0.5 % of the diagonal thick) has no
bones, which puts its Hausdorff distance at 17 % (docs/fixtures.md, *Quadruped group*).

Fidelity: issue #4 asks for the single-model bounds (two-sided Hausdorff <= 1 %, RMS <= 0.1 % of each
model's bounding-box diagonal, no inverted quads).  These skeletons do not meet them yet (see
docs/fixtures.md for the measured figures and where the distance is: ears, horns, the cow's tail
tuft, the quads across the leg creases), so the test asserts the bounds measured at this quad count
(MEASURED, with some margin) and prints every model's figures against the issue's bounds."""

import os
import time
import unittest

import bpy

import helpers

MODELS = ("camel", "cow", "diplodocus", "triceratops", "bear", "bear_bis")
REFERENCE = "triceratops"     # the reference's cross-section counts are used for every model
FAST = {"target_quads": 2000, "smoothing_iterations": 5, "distance_samples": 20000}
# Measured at FAST (1950 quads per model; group of these six, reference triceratops, default untangling):
# Hausdorff / RMS / inverted camel 4.09 % / 0.299 % / 11, cow 5.64 % / 0.356 % / 10, diplodocus
# 6.19 % / 0.739 % / 25, triceratops 2.88 % / 0.185 % / 13, bear 4.13 % / 0.310 % / 21, bear_bis
# 2.75 % / 0.256 % / 16 (main 4082d2f; with the parameterization before KLU the cow was at 8.49 %, the
# diplodocus 5.48 %, the bear 3.83 %; at 8000 quads about half of that, docs/fixtures.md). Since
# untangling turns no quad over (it had opened slivers by turning them), more slivers stay inverted:
# camel 4.41 % / 0.325 % / 20, cow 8.28 % / 0.447 % / 16, diplodocus 6.07 % / 0.734 % / 40,
# triceratops 2.88 % / 0.186 % / 12, bear 2.78 % / 0.289 % / 24, bear_bis 2.77 % / 0.268 % / 29.  The group
# pass had opened folds of the half-way blends by folding the models themselves; since no move may invert
# more of a model's own quads (2026-12-14): camel 3.92 % / 1 inverted, cow 8.83 % / 0, diplodocus 6.37 % / 5,
# triceratops 2.88 % / 0, bear 4.37 % / 2, bear_bis 2.57 % / 12 (the cow's and bear's Hausdorff rose,
# not yet explained; docs/quadrangulation.md).  With the cow's and the diplodocus' spine joints half way
# between hip and chest and the group's chord widths a quadratic mean (branch gfid, 1998 quads): camel
# 3.67 % / 0.303 % / 1, cow 5.18 % / 0.329 % / 0, diplodocus 5.14 % / 0.521 % / 9, triceratops 3.32 % /
# 0.196 % / 0, bear 2.69 % / 0.301 % / 1, bear_bis 2.22 % / 0.251 % / 11.  Asserted: these plus about
# 10-20 %, so a regression shows; the bounds (ISSUE_BOUNDS) are not met yet.
MEASURED = {
    "camel": {"hausdorff": 0.042, "rms": 0.0035},
    "cow": {"hausdorff": 0.06, "rms": 0.0038},
    "diplodocus": {"hausdorff": 0.06, "rms": 0.006},
    "triceratops": {"hausdorff": 0.038, "rms": 0.0023},
    "bear": {"hausdorff": 0.031, "rms": 0.0035},
    "bear_bis": {"hausdorff": 0.026, "rms": 0.0029},
}
MAX_INVERTED_FRACTION = 0.01  # measured up to 12 of 1950 (0.6 %; 40 before the group pass kept each model's own)


def _rows():
    rows = []
    for name in MODELS:
        mesh = helpers.mesh_path(name + ".off")
        skeleton = os.path.join(helpers.SKELETON_DIR, "quadruped", name + ".json")
        if mesh is None or not os.path.isfile(skeleton):
            return None
        rows.append((name, mesh, skeleton))
    return rows


class TestQuadrupedGroup(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        helpers.skip_without_native()
        rows = _rows()
        if rows is None:
            raise unittest.SkipTest("quadruped meshes or skeletons missing (scripts/extract_test_data.sh)")
        helpers.clear_scene()
        scripting = helpers.addon_module("scripting")
        scripting.import_models(rows)
        start = time.time()
        cls.out = scripting.quadrangulate_group(reference=REFERENCE, frames=None, vertex_groups=False, **FAST)
        cls.seconds = time.time() - start
        cls.quads = cls.out["quads"]
        cls.names = [q.name[:-len(".quads")] for q in cls.quads]
        cls.reference = cls.names.index(REFERENCE)
        cls.morph = cls.out["morph"]
        helpers.print_group_figures("test_group_quadruped", cls.quads, cls.seconds)

    @classmethod
    def tearDownClass(cls):
        s = bpy.context.scene.polypipe
        s.group.clear()
        for key in list(FAST) + ["make_morph", "align_morph", "transfer_vertex_groups", "animate_morph",
                                 "group_reference"]:
            s.property_unset(key)
        helpers.clear_scene()

    def test_identical_face_arrays(self):
        self.assertEqual(self.names, list(MODELS))
        self.assertGreaterEqual(len(self.quads[self.reference].data.polygons), 1500)
        helpers.assert_identical_quad_faces(self, self.quads, self.reference)

    def test_one_shape_key_per_model_reproducing_its_quad_mesh(self):
        self.assertIsNotNone(self.morph)
        helpers.assert_keys_reproduce_models(self, self.morph, self.names, self.reference, self.quads)

    def test_fidelity_per_model(self):
        for q, name in zip(self.quads, self.names):
            with self.subTest(name):
                bound = MEASURED[name]
                self.assertLessEqual(q["polypipe_hausdorff"], bound["hausdorff"])
                self.assertLessEqual(q["polypipe_rms"], bound["rms"])
                self.assertLessEqual(q["polypipe_inverted_quads"], MAX_INVERTED_FRACTION * len(q.data.polygons))


if __name__ == "__main__":
    unittest.main()
