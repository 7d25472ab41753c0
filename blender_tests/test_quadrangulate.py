"""The Quadrangulate operator and the engine's quadrangulate facades on a real CGAL mesh (man.off with the
data/skeletons/man.json fixture): a closed quad-only "<mesh>.quads" object with its patch attribute and
metrics, the sources byte-identical, re-runs replace, undo removes; cancelling through the progress
callback (engine and worker thread) and a bone outside the mesh leave no object.  With ``xvfb-run``
installed, the modal (interactive) path is also run in a Blender with a virtual display, cancelled by a
simulated Esc."""

import json
import os
import shutil
import subprocess
import tempfile
import unittest

import bpy
import numpy as np

import helpers

MESH = "man.off"
SKELETON = os.path.join(helpers.SKELETON_DIR, "man.json")
# few relaxation sweeps keep each run ~2 s (the default 50 takes ~7 s on man)
FAST = {"target_quads": 2000, "distance_samples": 20000, "smoothing_iterations": 10}

_cache = {}


def _source():
    """``(V, faces, genus)`` of man.off, read once per run."""
    if "src" not in _cache:
        path = helpers.mesh_path(MESH)
        if path is None:
            return None
        V, faces = helpers.read_off(path)
        _cache["src"] = (V, faces, helpers._genus(faces))
    return _cache["src"]


def _armature_snapshot(arm):
    bones = arm.data.bones
    heads = np.empty(len(bones) * 3, dtype=np.float32)
    tails = np.empty(len(bones) * 3, dtype=np.float32)
    bones.foreach_get("head_local", heads)
    bones.foreach_get("tail_local", tails)
    return {
        "names": "\n".join(b.name for b in bones).encode(),
        "parents": "\n".join(b.parent.name if b.parent else "" for b in bones).encode(),
        "heads": heads.tobytes(), "tails": tails.tobytes(),
        "axes": bytes([int(b.polypipe_axis_head) * 2 + int(b.polypipe_axis_tail) for b in bones]),
        "matrix": helpers.to_np(arm.matrix_world).tobytes(),
    }


def _faces(me):
    n = len(me.polygons)
    totals = np.empty(n, dtype=np.int32)
    me.polygons.foreach_get("loop_total", totals)
    loops = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", loops)
    return totals, loops


class _Layout:
    """Minimal stand-in for UILayout recording labels/props/operators (background Blender has no UI)."""

    def __init__(self, log):
        self.log = log
        self.alert = False
        self.enabled = True
        self.scale_y = 1.0

    def _child(self, *_a, **_k):
        return _Layout(self.log)

    row = column = box = split = grid_flow = _child

    def label(self, text="", **_k):
        self.log.append(("label", text))

    def prop(self, data, name, **_k):
        assert name in data.bl_rna.properties.keys(), name
        self.log.append(("prop", name))

    def operator(self, idname, **_k):
        self.log.append(("operator", idname))


def _draw(panel_cls):
    log = []
    fake = type("P", (), {})()
    fake.layout = _Layout(log)
    panel_cls.draw(fake, bpy.context)
    return log


class QuadCase(helpers.NativeTestCase):
    def setUp(self):
        super().setUp()
        src = _source()
        if src is None or not os.path.isfile(SKELETON):
            self.skipTest("man.off / data/skeletons/man.json not available")
        self.V, self.faces, self.genus = src
        self.bones = self.engine.load_skeleton(SKELETON)["bones"]
        self.mesh = self.bridge.new_mesh_object("man", self.V, self.faces,
                                                matrix_world=helpers.sample_matrix())
        self.result_name = self.mesh.name + ".quads"
        s = bpy.context.scene.polypipe
        s.target_quads = FAST["target_quads"]
        s.distance_samples = FAST["distance_samples"]
        s.compute_metrics = True
        s.use_target_edge_length = False
        s.smoothing_iterations = FAST["smoothing_iterations"]

    def tearDown(self):
        s = bpy.context.scene.polypipe
        for key in ("target_quads", "distance_samples", "compute_metrics", "use_target_edge_length",
                    "target_edge_length", "smoothing_iterations"):
            s.property_unset(key)
        super().tearDown()

    def rig(self, bones=None, name="rig"):
        arm = self.bridge.bones_to_armature(bones or self.bones, name=name, mesh_obj=self.mesh)
        bpy.context.view_layer.update()
        s = bpy.context.scene.polypipe
        s.mesh, s.armature = self.mesh, arm
        return arm


class TestQuadrangulateOperator(QuadCase):
    def test_creates_closed_quad_object_and_leaves_sources(self):
        arm = self.rig()
        mesh_before = self.bridge.mesh_data_snapshot(self.mesh.data)
        arm_before = _armature_snapshot(arm)
        mw_before = helpers.to_np(self.mesh.matrix_world)
        self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'FINISHED'})
        obj = bpy.data.objects.get(self.result_name)
        self.assertIsNotNone(obj, "no %s" % self.result_name)
        self.assertEqual(obj.type, 'MESH')
        me = obj.data

        # quad-only, closed 2-manifold of the source's genus
        totals, loops = _faces(me)
        self.assertGreater(len(totals), 0)
        self.assertTrue((totals == 4).all(), "not quad-only: face sizes %s" % np.unique(totals))
        Q = loops.reshape(-1, 4)
        e = np.stack([Q, np.roll(Q, -1, axis=1)], axis=2).reshape(-1, 2)
        self.assertTrue((e[:, 0] != e[:, 1]).all(), "a quad repeats a vertex")
        und = np.sort(e, axis=1)
        uniq, counts = np.unique(und, axis=0, return_counts=True)
        self.assertTrue((counts == 2).all(), "edges not in exactly two faces: %s"
                        % dict(zip(*np.unique(counts, return_counts=True))))
        directed = np.unique(e, axis=0)
        self.assertEqual(len(directed), len(e), "inconsistent orientation (a directed edge twice)")
        self.assertEqual(len(uniq), len(me.edges))
        V, E, F = len(me.vertices), len(me.edges), len(me.polygons)
        used = np.unique(loops)
        self.assertEqual(len(used), V, "unreferenced vertices")
        self.assertEqual(V - E + F, 2 - 2 * self.genus)
        self.assertEqual(obj["polypipe_genus"], self.genus)

        # patch attribute
        self.assertIn("polypipe_patch", me.attributes)
        attr = me.attributes["polypipe_patch"]
        self.assertEqual((attr.domain, attr.data_type), ('FACE', 'INT'))
        patch = np.empty(F, dtype=np.int32)
        attr.data.foreach_get("value", patch)
        patches = obj["polypipe_patches"]
        self.assertGreater(patches, 0)
        self.assertGreaterEqual(int(patch.min()), 0)
        self.assertLess(int(patch.max()), patches)
        self.assertEqual(len(np.unique(patch)), patches, "a poly-pipe quad got no output quad")

        # custom properties
        self.assertEqual(obj["polypipe_kind"], "quads")
        self.assertEqual(obj["polypipe_source"], self.mesh.name)
        self.assertEqual(obj["polypipe_armature"], arm.name)
        self.assertEqual(obj["polypipe_quads"], F)
        self.assertEqual(obj["polypipe_vertices"], V)
        self.assertGreater(F, FAST["target_quads"] / 2)
        self.assertLess(F, FAST["target_quads"] * 2)
        self.assertTrue(0.0 < obj["polypipe_hausdorff"] < 0.05, obj["polypipe_hausdorff"])
        self.assertTrue(0.0 < obj["polypipe_rms"] <= obj["polypipe_hausdorff"], obj["polypipe_rms"])
        self.assertGreaterEqual(obj["polypipe_parameterization_stretch"], 1.0 - 1e-9)
        self.assertLess(obj["polypipe_parameterization_stretch"], 100.0)
        self.assertGreaterEqual(obj["polypipe_quad_mesh_stretch"], 1.0 - 1e-9)
        self.assertLess(obj["polypipe_quad_mesh_stretch"], 100.0)
        self.assertTrue(0 <= obj["polypipe_inverted_quads"] < F / 10, obj["polypipe_inverted_quads"])
        self.assertTrue(0 <= obj["polypipe_irregular_vertices"] < V / 2)
        self.assertTrue(-1.0 <= obj["polypipe_min_scaled_jacobian"] <= 1.0)
        self.assertGreater(obj["polypipe_seconds"], 0.0)
        report = json.loads(obj["polypipe_report"])
        self.assertEqual(report["quad_mesh"]["quads"], F)
        self.assertEqual(json.loads(obj["polypipe_options"])["target_quads"], FAST["target_quads"])

        # frame and place
        np.testing.assert_allclose(helpers.to_np(obj.matrix_world), mw_before, atol=1e-7)
        self.assertEqual(set(obj.users_collection), set(self.mesh.users_collection))
        co = np.empty(V * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)
        diag = float(np.linalg.norm(self.V.max(0) - self.V.min(0)))
        pad = 0.05 * diag
        self.assertTrue((co >= self.V.min(0) - pad).all() and (co <= self.V.max(0) + pad).all())

        # sources byte-identical
        mesh_after = self.bridge.mesh_data_snapshot(self.mesh.data)
        for k in mesh_before:
            self.assertEqual(mesh_before[k].tobytes(), mesh_after[k].tobytes(), k)
        self.assertEqual(helpers.to_np(self.mesh.matrix_world).tobytes(), mw_before.tobytes())
        self.assertEqual(arm_before, _armature_snapshot(arm))

    def test_rerun_replaces_result_and_drops_stale_metrics(self):
        self.rig()
        self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'FINISHED'})
        first = bpy.data.objects[self.result_name]
        q1 = first["polypipe_quads"]
        n_objects, n_meshes = len(bpy.data.objects), len(bpy.data.meshes)
        s = bpy.context.scene.polypipe
        s.target_quads = 1000
        s.compute_metrics = False
        self.assertEqual(bpy.ops.polypipe.quadrangulate(), {'FINISHED'})
        self.assertEqual(len(bpy.data.objects), n_objects, "a second run stacked a duplicate object")
        self.assertEqual(len(bpy.data.meshes), n_meshes, "the old result mesh was not freed")
        self.assertNotIn(self.result_name + ".001", bpy.data.objects)
        obj = bpy.data.objects[self.result_name]
        self.assertIs(obj, first)
        self.assertEqual(obj["polypipe_quads"], len(obj.data.polygons))
        self.assertLess(obj["polypipe_quads"], q1)
        self.assertIn("polypipe_patch", obj.data.attributes)
        for key in ("polypipe_hausdorff", "polypipe_rms", "polypipe_inverted_quads"):
            self.assertNotIn(key, obj, "stale metric %s after a run without metrics" % key)
        self.assertIn("polypipe_seconds", obj)

    def test_undo_removes_result(self):
        self.rig()
        self.assertUndoRemovesResult(lambda: bpy.ops.polypipe.quadrangulate('EXEC_DEFAULT', True),
                                     self.mesh, self.result_name)

    def test_invoke_in_background_runs_synchronously_and_panel_shows_result(self):
        self.rig()
        self.assertTrue(bpy.app.background)   # (background Blender still has a context.window)
        self.assertEqual(bpy.ops.polypipe.quadrangulate('INVOKE_DEFAULT'), {'FINISHED'})
        obj = bpy.data.objects[self.result_name]
        self.assertIsNone(helpers.addon_module("operators").POLYPIPE_OT_quadrangulate.running)
        # the Result box reads the active object's properties
        bpy.context.view_layer.objects.active = obj
        log = _draw(bpy.types.POLYPIPE_PT_quadrangulate)
        self.assertIn(("operator", "polypipe.quadrangulate"), log)
        props = [x[1] for x in log if x[0] == "prop"]
        for p in ("target_quads", "target_edge_length", "smoothing_iterations", "compute_metrics"):
            self.assertIn(p, props)
        labels = [x[1] for x in log if x[0] == "label"]
        self.assertIn("Result: " + obj.name, labels)
        for label, value in (("Quads", str(obj["polypipe_quads"])),
                             ("Vertices", str(obj["polypipe_vertices"])),
                             ("Hausdorff", "%.3f %%" % (100 * obj["polypipe_hausdorff"])),
                             ("Inverted Quads", str(obj["polypipe_inverted_quads"]))):
            self.assertIn(label, labels)
            self.assertEqual(labels[labels.index(label) + 1], value, label)
        for label in ("Genus", "Param. Stretch (L2)", "Quad Stretch (L2)", "RMS Distance",
                      "Irregular Vertices", "Min Scaled Jacobian", "Total Time"):
            self.assertIn(label, labels)
        # the main panel still draws (a quads result is not a poly-pipe result)
        main = [x[1] for x in _draw(bpy.types.POLYPIPE_PT_main) if x[0] == "label"]
        self.assertNotIn(obj.name, main)
        # with the source active, the box shows that source's result
        bpy.context.view_layer.objects.active = self.mesh
        bpy.context.scene.polypipe.mesh = None
        labels = [x[1] for x in _draw(bpy.types.POLYPIPE_PT_quadrangulate) if x[0] == "label"]
        self.assertIn("Result: " + obj.name, labels)

    def test_bone_outside_mesh_is_an_error_without_object(self):
        top = max(self.bones, key=lambda b: b["tail"][2])
        diag = float(np.linalg.norm(self.V.max(0) - self.V.min(0)))
        far = [top["tail"][0], top["tail"][1], top["tail"][2] + 2.0 * diag]
        arm = self.rig([dict(b) for b in self.bones] + [helpers.bone("outside", top["tail"], far,
                                                                      parent=top["name"])])
        objects, meshes = set(bpy.data.objects.keys()), len(bpy.data.meshes)
        before = self.bridge.mesh_data_snapshot(self.mesh.data)
        arm_before = _armature_snapshot(arm)
        with self.assertRaises(RuntimeError) as cm:   # bpy.ops raises for an ERROR report
            bpy.ops.polypipe.quadrangulate()
        msg = str(cm.exception)
        self.assertIn("Error", msg)
        self.assertIn("PolyPipe", msg)
        self.assertIn("outside", msg)
        self.assertNotIn("Traceback", msg)
        self.assertNotIn("internal error", msg)
        self.assertEqual(set(bpy.data.objects.keys()), objects, "no new object on failure")
        self.assertEqual(len(bpy.data.meshes), meshes, "no leftover mesh data on failure")
        self.assertMeshDataUnchanged(before, self.mesh)
        self.assertEqual(arm_before, _armature_snapshot(arm))

    def test_bad_setting_is_an_error(self):
        self.rig()
        s = bpy.context.scene.polypipe
        s.use_target_edge_length = True
        s.target_edge_length = 1e-6   # would be billions of quads: rejected before the core runs
        with self.assertRaises(RuntimeError) as cm:
            bpy.ops.polypipe.quadrangulate()
        self.assertIn("target_edge_length", str(cm.exception))
        self.assertNotIn(self.result_name, bpy.data.objects)


class TestQuadrangulateEngine(QuadCase):
    def arrays(self):
        return self.engine.read_mesh(helpers.mesh_path(MESH))

    def test_cancel_raises_cancelled_error_and_leaves_no_object(self):
        V, F = self.arrays()
        objects, meshes = set(bpy.data.objects.keys()), len(bpy.data.meshes)
        calls = []

        def progress(stage, fraction):
            calls.append((stage, fraction))
            return len(calls) < 3

        with self.assertRaises(self.engine.CancelledError):
            self.engine.quadrangulate(V, F, self.bones, model="man", options=FAST, progress=progress)
        self.assertEqual(len(calls), 3, "the core went on after the callback returned False")
        self.assertEqual(set(bpy.data.objects.keys()), objects)
        self.assertEqual(len(bpy.data.meshes), meshes)

    def test_worker_thread_job_cancels(self):
        ops = helpers.addon_module("operators")
        V, F = self.arrays()
        job = ops.QuadJob(V, F, self.bones, model="man", options=dict(FAST))
        seen = helpers.run_cancelled_at(job, "partition", timeout=60.0)
        self.assertTrue(job.done(), "worker did not finish")
        self.assertTrue(job.cancelled, "job ended with %r" % (job.error,))
        self.assertIsNone(job.result)
        self.assertEqual(job.stage, "partition")
        self.assertTrue(seen and not any(seen), "progress ran on the main thread")
        self.assertNotIn(self.result_name, bpy.data.objects)

    def test_worker_thread_job_finishes(self):
        ops = helpers.addon_module("operators")
        V, F = self.arrays()
        job = ops.QuadJob(V, F, self.bones, model="man", options=dict(FAST, compute_metrics=False))
        job.start()
        self.assertTrue(job.join(120.0))
        self.assertIsNone(job.error)
        self.assertEqual(job.stage, "done")
        self.assertEqual(job.fraction, 1.0)
        self.assertEqual(job.result["quads"].shape[1], 4)

    def test_quad_mesh_metrics_score_any_quad_mesh_as_the_report_does(self):
        e = self.engine
        V, F = self.arrays()
        res = e.quadrangulate(V, F, self.bones, model="man", options=FAST)
        scored = e.quad_mesh_metrics(V, F, res["vertices"], res["quads"],
                                     distance_samples=FAST["distance_samples"])
        report = res["report"]["metrics"]
        self.assertNotIn("parameterization_stretch", scored)
        for key in ("quad_mesh_stretch", "quads", "validity"):
            self.assertEqual(scored[key], report[key], key)
        for key in ("hausdorff_relative", "rms_relative"):
            self.assertAlmostEqual(scored["distance"][key], report["distance"][key], places=12)
        self.assertEqual(e.metric_figures(scored)["hausdorff"], e.quad_metrics(res)["hausdorff"])
        holed = e.quad_mesh_metrics(V, F, res["vertices"], res["quads"][1:], distance_samples=1000)
        self.assertFalse(holed["validity"]["closed"])
        self.assertFalse(holed["validity"]["valid"])
        with self.assertRaises(e.InputError):
            e.quad_mesh_metrics(V, F, res["vertices"], res["quads"][:0])

    def test_option_checks(self):
        e = self.engine
        V, F = self.arrays()
        for bad in ({"target_quads": 0}, {"target_quads": True}, {"target_quads": 2.5},
                    {"smoothing_iterations": -1}, {"target_edge_length": -1.0},
                    {"target_edge_length": float("nan")}, {"compute_metrics": 1},
                    {"distance_samples": -5}, {"min_h": 0.9, "max_h": 0.5}, {"hinge_box_aspect": 0},
                    {"max_subdivision_depth": 100}, {"hinge_corner_turn": -0.5}, {"guide_weight": -1},
                    {"target_quad": 10}):
            with self.subTest(bad=bad):
                with self.assertRaises(e.InputError) as cm:
                    e.quadrangulate(V, F, self.bones, model="man", options=bad)
                self.assertIn("model 'man'", str(cm.exception))
        with self.assertRaises(e.InputError) as cm:
            e.quadrangulate(V, F, self.bones, model="man", target_edge_length=1e-7)
        self.assertIn("too small", str(cm.exception))
        ok = e.check_options({"target_quads": np.int64(500), "smoothing_iterations": 0,
                              "target_edge_length": 0, "compute_metrics": np.bool_(False)})
        self.assertEqual(ok, {"target_quads": 500, "smoothing_iterations": 0, "target_edge_length": 0.0,
                              "compute_metrics": False})
        with self.assertRaises(e.InputError):
            e.quadrangulate_compatible([{"name": "a", "vertices": V, "triangles": F, "bones": self.bones}],
                                       reference=1)

    def test_compatible_results_share_quads(self):
        V, F = self.arrays()
        R = np.array([[0.8, -0.6, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 1.0]])
        s, t = 1.7, np.array([0.5, -2.0, 1.0])

        def move(p):
            return (s * (np.asarray(p, dtype=np.float64) @ R.T) + t).tolist()

        moved = [dict(b, head=move(b["head"]), tail=move(b["tail"])) for b in self.bones]
        models = [{"name": "man", "vertices": V, "triangles": F, "bones": self.bones},
                  {"name": "moved", "vertices": np.asarray(move(V)), "triangles": F, "bones": moved}]
        a, b = self.engine.quadrangulate_compatible(models, reference=0,
                                                    options=dict(FAST, compute_metrics=False))
        np.testing.assert_array_equal(a["quads"], b["quads"])
        np.testing.assert_array_equal(a["quad_patch"], b["quad_patch"])
        self.assertEqual(a["vertices"].shape, b["vertices"].shape)
        self.assertGreater(float(np.abs(a["vertices"] - b["vertices"]).max()), 0.1)
        m = self.engine.quad_metrics(a)
        self.assertEqual(m["quads"], len(a["quads"]))
        self.assertNotIn("hausdorff", m)


# Runs in a windowed Blender (under xvfb-run): invoke the operator modally, wait for the object, invoke
# again, check a third invoke is refused while it runs, press Esc, check nothing changed.
_MODAL_SCRIPT = r"""
import os, sys, time, traceback
import bpy
zip_path, tests_dir = sys.argv[sys.argv.index("--") + 1:][:2]
sys.path.insert(0, tests_dir)
import helpers
os.makedirs(os.path.join(os.environ["BLENDER_USER_SCRIPTS"], "addons"), exist_ok=True)
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
import addon_utils
addon_utils.enable("polypipe_blender", default_set=True)
helpers.clear_scene()
bridge, engine = helpers.addon_module("bridge"), helpers.addon_module("engine")
ops = helpers.addon_module("operators")
V, faces = helpers.read_off(helpers.mesh_path("man.off"))
mesh = bridge.new_mesh_object("man", V, faces)
arm = bridge.bones_to_armature(engine.load_skeleton(os.path.join(helpers.SKELETON_DIR, "man.json"))["bones"],
                               name="rig", mesh_obj=mesh)
s = bpy.context.scene.polypipe
s.mesh, s.armature = mesh, arm
s.target_quads, s.distance_samples, s.smoothing_iterations = 2000, 20000, 10
state = {"phase": "start", "t": time.time()}

def out(*a):
    print("MODAL:", *a, flush=True)

def view3d():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'WINDOW')
    return win, area, region

def tick():
    try:
        P = ops.POLYPIPE_OT_quadrangulate
        win, area, region = view3d()
        ph = state["phase"]
        if ph == "start":
            with bpy.context.temp_override(window=win, area=area, region=region):
                out("invoke", sorted(bpy.ops.polypipe.quadrangulate('INVOKE_DEFAULT')))
            out("running", P.running is not None, "objects", sorted(bpy.data.objects.keys()))
            state["phase"] = "wait"
        elif ph == "wait" and P.running is None:
            o = bpy.data.objects.get("man.quads")
            out("finished", o is not None and o["polypipe_quads"] == len(o.data.polygons) > 0)
            state["data"] = o.data.name if o is not None else ""
            with bpy.context.temp_override(window=win, area=area, region=region):
                out("invoke2", sorted(bpy.ops.polypipe.quadrangulate('INVOKE_DEFAULT')))
                out("invoke3", sorted(bpy.ops.polypipe.quadrangulate('INVOKE_DEFAULT')))
            state["phase"] = "esc"
        elif ph == "esc":
            x, y = area.x + area.width // 2, area.y + area.height // 2
            win.event_simulate(type='MOUSEMOVE', value='NOTHING', x=x, y=y)
            win.event_simulate(type='ESC', value='PRESS', x=x, y=y)
            win.event_simulate(type='ESC', value='RELEASE', x=x, y=y)
            state["phase"] = "wait2"
        elif ph == "wait2" and P.running is None:
            o = bpy.data.objects.get("man.quads")
            out("after-cancel", sorted(bpy.data.objects.keys()), o is not None and o.data.name == state["data"])
            bpy.ops.wm.quit_blender()
            return None
        if time.time() - state["t"] > 150:
            out("timeout in phase", ph)
            bpy.ops.wm.quit_blender()
            return None
    except Exception:
        traceback.print_exc()
        out("exception")
        bpy.ops.wm.quit_blender()
        return None
    return 0.25

bpy.app.timers.register(tick, first_interval=1.0)
"""


class TestQuadrangulateModal(QuadCase):
    def test_modal_run_and_esc_cancel_in_virtual_display(self):
        xvfb = shutil.which("xvfb-run")
        if xvfb is None:
            self.skipTest("xvfb-run not installed (apt-get install xvfb): modal path not exercised")
        if not helpers.ZIP_PATH or not os.path.isfile(helpers.ZIP_PATH):
            self.skipTest("no packaged add-on zip")
        tmp = tempfile.mkdtemp(prefix="polypipe-modal-")
        try:
            script = os.path.join(tmp, "modal.py")
            with open(script, "w") as fh:
                fh.write(_MODAL_SCRIPT)
            env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(tmp, "scripts"),
                       BLENDER_USER_CONFIG=os.path.join(tmp, "config"),
                       BLENDER_USER_DATAFILES=os.path.join(tmp, "datafiles"))
            cmd = [xvfb, "-a", "-s", "-screen 0 1280x1024x24", bpy.app.binary_path, "--factory-startup",
                   "--enable-event-simulate", "--python", script, "--", helpers.ZIP_PATH, helpers.HERE]
            try:
                proc = subprocess.run(cmd, env=env, cwd=tmp, stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, timeout=240)
            except subprocess.TimeoutExpired:
                self.fail("windowed Blender did not finish in 240 s")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        text = proc.stdout.decode("utf-8", "replace")
        lines = [ln[len("MODAL: "):] for ln in text.splitlines() if ln.startswith("MODAL: ")]
        if not lines or "exception" in lines or any(ln.startswith("timeout") for ln in lines):
            self.fail("modal run failed:\n" + text[-3000:])
        self.assertIn("invoke ['RUNNING_MODAL']", lines, text[-3000:])
        # the object appears only when the worker is done
        self.assertIn("running True objects ['man', 'rig']", lines)
        self.assertIn("finished True", lines)
        self.assertIn("invoke2 ['RUNNING_MODAL']", lines)
        self.assertIn("invoke3 ['CANCELLED']", lines)         # one run at a time
        self.assertIn("already running", text)
        # Esc: the earlier result is untouched, nothing added
        self.assertIn("after-cancel ['man', 'man.quads', 'rig'] True", lines)


if __name__ == "__main__":
    unittest.main()
