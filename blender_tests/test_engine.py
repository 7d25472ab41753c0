"""engine: the checked scripting API - argument checks name model/bone, progress and cancellation,
native errors passed through, compatible builds."""

import unittest

import numpy as np

import helpers


def _engine():
    return helpers.addon_module("engine")


class TestChecks(unittest.TestCase):
    """Rejected before the core is called (no native module needed)."""

    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int32)
    B = [helpers.bone("a", (0.1, 0.1, 0.1), (0.2, 0.2, 0.2))]

    def setUp(self):
        if helpers.INSTALL_ERROR:
            self.fail("add-on not installed")

    def assertInputError(self, fn, *texts, bone=None):
        e = _engine()
        with self.assertRaises(e.InputError) as cm:
            fn()
        for t in texts:
            self.assertIn(t, str(cm.exception))
        if bone is not None:
            self.assertEqual(cm.exception.bone, bone)
        return cm.exception

    def test_mesh_checks(self):
        e = _engine()
        V = self.V.copy()
        V[2, 1] = np.nan
        self.assertInputError(lambda: e.build_polypipe(V, self.F, self.B, model="tet"), "model 'tet'", "vertex 2")
        self.assertInputError(lambda: e.build_polypipe(self.V[:, :2], self.F, self.B, model="tet"), "(n, 3)")
        self.assertInputError(lambda: e.build_polypipe(self.V, self.F.astype(float), self.B), "integer")
        F = self.F.copy()
        F[1, 2] = 9
        self.assertInputError(lambda: e.build_polypipe(self.V, F, self.B, model="tet"), "triangle 1", "range")
        F = self.F.copy()
        F[3] = [1, 1, 2]
        self.assertInputError(lambda: e.build_polypipe(self.V, F, self.B), "triangle 3", "repeats")
        V, F = e.check_mesh(self.V.astype(np.float32).T.copy().T, self.F.astype(np.int64))
        self.assertTrue(V.flags.c_contiguous and V.dtype == np.float64)
        self.assertTrue(F.flags.c_contiguous and F.dtype == np.int32)

    def test_bone_checks(self):
        e = _engine()
        b = helpers.bone
        cases = [
            ([], ("no bones",), None),
            ([b("a", (0, 0, 0), (0, 0, 1)), b("a", (0, 0, 1), (0, 0, 2))], ("bone 'a'", "duplicate"), "a"),
            ([b("a", (0, 0, 0), (0, 0, 0))], ("zero-length",), "a"),
            ([b("a", (0, 0, 0), (0, 0, float("inf")))], ("tail", "finite"), "a"),
            ([dict(b("a", (0, 0, 0), (0, 0, 1)), head=[0, 0])], ("head", "3 numbers"), "a"),
            ([b("a", (0, 0, 0), (0, 0, 1), parent="nobody")], ("parent 'nobody'",), "a"),
            ([b("a", (0, 0, 0), (0, 0, 1), parent="a")], ("own parent",), "a"),
            ([dict(b("a", (0, 0, 0), (0, 0, 1)), axis_head="yes")], ("axis_head",), "a"),
            ([dict(b("a", (0, 0, 0), (0, 0, 1)), roll=0.5)], ("unknown key", "roll"), "a"),
            ([{"head": [0, 0, 0], "tail": [0, 0, 1]}], ("no name",), None),
        ]
        for bones, texts, bone in cases:
            with self.subTest(texts=texts):
                err = self.assertInputError(lambda: e.build_polypipe(self.V, self.F, bones, model="tet"),
                                            "model 'tet'", *texts, bone=bone)
                self.assertEqual(err.model, "tet")

    def test_option_checks(self):
        e = _engine()
        self.assertInputError(lambda: e.build_polypipe(self.V, self.F, self.B, options={"merge_tol": 0.1}),
                              "unknown option", "merge_tolerance")
        self.assertInputError(lambda: e.build_polypipe(self.V, self.F, self.B, merge_tolerance=0.0), "(0, 1)")
        self.assertInputError(lambda: e.build_polypipe(self.V, self.F, self.B, merge_tolerance="x"), "number")
        self.assertEqual(e.check_options({"merge_tolerance": 0.01}), {"merge_tolerance": 0.01})
        self.assertEqual(e.check_options({"hinge_corner_turn": 1.5}), {"hinge_corner_turn": 1.5})
        self.assertInputError(lambda: e.check_options({"hinge_corner_turn": 3}), "[0, 2]")
        self.assertEqual(e.check_options({"merge_tolerance": 0.01}, merge_tolerance=0.02),
                         {"merge_tolerance": 0.02})
        self.assertInputError(lambda: e.build_polypipe(self.V, self.F, self.B, progress=5), "callable")

    def test_compatible_checks(self):
        e = _engine()
        m1 = {"name": "one", "vertices": self.V, "triangles": self.F, "bones": self.B}
        m2 = dict(m1, name="two", bones=[helpers.bone("z", (0.1, 0.1, 0.1), (0.2, 0.2, 0.2))])
        self.assertInputError(lambda: e.build_compatible_polypipes([m1, m2]), "model 'two'", "missing: a",
                              bone="a")
        self.assertInputError(lambda: e.build_compatible_polypipes([m1, m1]), "duplicate model")
        self.assertInputError(lambda: e.build_compatible_polypipes([m1], reference=3), "reference")


class NativeCase(unittest.TestCase):
    def setUp(self):
        if helpers.INSTALL_ERROR:
            self.fail("add-on not installed")
        self.native = helpers.require_native(self)
        self.e = _engine()
        path, self.bones, self.model = helpers.genus0_case(self)
        self.V, self.F = self.e.read_mesh(path)
        self.path = path


class TestNative(NativeCase):
    def test_read_mesh_matches_file(self):
        V_file, faces = helpers.read_off(self.path)
        np.testing.assert_allclose(self.V, V_file, atol=1e-9)
        self.assertEqual(len(self.F), sum(len(f) - 2 for f in faces))
        self.assertEqual(self.V.dtype, np.float64)
        self.assertEqual(self.F.dtype, np.int32)

    def test_build_and_progress(self):
        calls = []

        def progress(stage, fraction):
            calls.append((stage, fraction))
            return None          # None means "go on"

        res = self.e.build_polypipe(self.V, self.F, self.bones, model=self.model, progress=progress)
        self.assertTrue(calls, "progress was never called")
        for stage, f in calls:
            self.assertIsInstance(stage, str)
            self.assertTrue(0.0 <= f <= 1.0, (stage, f))
        Q, P = res["quads"], res["vertices"]
        self.assertEqual(Q.ndim, 2)
        self.assertEqual(Q.shape[1], 4)
        self.assertEqual(P.shape[1], 3)
        self.assertEqual(res["genus"], 0)
        self.assertEqual(len(res["face_part"]), len(Q))
        self.assertEqual(res["centers"].shape, P.shape)
        self.assertEqual(set(res["arc_bones"]), {b["name"] for b in self.bones})
        # a closed genus-0 quad surface: V - E + F = 2
        E = {tuple(sorted((int(q[i]), int(q[(i + 1) % 4])))) for q in Q for i in range(4)}
        self.assertEqual(len(P) - len(E) + len(Q), 2)
        self.assertEqual(self.e.summary(res)["quads"], len(Q))

    def test_cancel_via_progress(self):
        seen = []

        def stop(stage, fraction):
            seen.append(stage)
            return False

        with self.assertRaises(self.e.CancelledError):
            self.e.build_polypipe(self.V, self.F, self.bones, model=self.model, progress=stop)
        self.assertEqual(len(seen), 1, "the core went on calling progress after a cancel")
        self.assertTrue(issubclass(self.e.CancelledError, self.e.PolyPipeError))

    def test_cancel_later_stage(self):
        stages = []
        self.e.build_polypipe(self.V, self.F, self.bones, model=self.model,
                              progress=lambda s, f: stages.append(s) or True)
        n = len(stages)
        count = [0]

        def stop_at_last(stage, fraction):
            count[0] += 1
            return count[0] < n

        with self.assertRaises(self.e.CancelledError):
            self.e.build_polypipe(self.V, self.F, self.bones, model=self.model, progress=stop_at_last)

    def test_progress_exception_propagates(self):
        class Boom(Exception):
            pass

        def boom(stage, fraction):
            raise Boom("from the callback")

        with self.assertRaises(Boom):
            self.e.build_polypipe(self.V, self.F, self.bones, model=self.model, progress=boom)

    def test_skeleton_error_names_bone(self):
        top = max(self.bones, key=lambda b: b["tail"][2])
        far = [top["tail"][0], top["tail"][1], top["tail"][2] + 5.0]
        bones = self.bones + [helpers.bone("outside", top["tail"], far, parent=top["name"])]
        with self.assertRaises(self.e.SkeletonError) as cm:
            self.e.build_polypipe(self.V, self.F, bones, model=self.model)
        self.assertEqual(cm.exception.bone, "outside")
        self.assertIn("outside", str(cm.exception))

    def test_mesh_error(self):
        # an open mesh: drop one triangle
        with self.assertRaises(self.e.PolyPipeError):
            self.e.build_polypipe(self.V, self.F[1:], self.bones, model=self.model)

    def test_json_via_core(self):
        text = self.e.skeleton_to_json(self.bones, self.model)
        back = self.e.skeleton_from_json(text)
        self.assertEqual(back["model"], self.model)
        self.assertEqual([b["name"] for b in back["bones"]], [b["name"] for b in self.bones])
        for a, b in zip(back["bones"], self.bones):
            np.testing.assert_allclose(a["head"], b["head"], atol=1e-12)
            self.assertEqual(a["parent"], b["parent"])
            self.assertEqual((a["axis_head"], a["axis_tail"]), (b["axis_head"], b["axis_tail"]))


class TestCompatible(NativeCase):
    def test_two_poses_same_connectivity(self):
        # the same mesh twice, the second rotated/scaled with its skeleton: connectivity must agree
        R = helpers.to_np(helpers.sample_matrix())
        V2 = self.V @ R[:3, :3].T + R[:3, 3]
        bones2 = [dict(b, head=list(R[:3, :3] @ b["head"] + R[:3, 3]),
                       tail=list(R[:3, :3] @ b["tail"] + R[:3, 3])) for b in self.bones]
        res = self.e.build_compatible_polypipes(
            [{"name": "a", "vertices": self.V, "triangles": self.F, "bones": self.bones},
             {"name": "b", "vertices": V2, "triangles": self.F, "bones": bones2}], reference=0)
        self.assertEqual(len(res), 2)
        np.testing.assert_array_equal(res[0]["quads"], res[1]["quads"])
        self.assertEqual(len(res[0]["vertices"]), len(res[1]["vertices"]))


if __name__ == "__main__":
    unittest.main()
