"""The demo's Blender part (scripts/demo_blender.py) on a small model, run as its own background Blender in
a fresh sandbox: it saves a .blend with the poly-pipe (checked by a second Blender that opens it), fails
with a non-zero exit code on a bad skeleton, and scripts/render_views.py renders that .blend."""

import json
import os
import subprocess
import tempfile
import unittest

import bpy

import helpers

DEMO = os.path.join(helpers.ROOT, "scripts", "demo_blender.py")
RENDER = os.path.join(helpers.ROOT, "scripts", "render_views.py")
TIMEOUT = 300

# run in the Blender that opens the demo's .blend: print what the checks need as one JSON line
INSPECT = r"""
import bpy, json
out = {"file": bpy.data.filepath, "objects": {}}
for o in bpy.data.objects:
    d = {"type": o.type, "display_type": o.display_type, "show_in_front": o.show_in_front,
         "props": {k: (o[k] if isinstance(o[k], (int, float, str)) else str(o[k])) for k in o.keys()}}
    if o.type == 'MESH':
        d["faces"] = len(o.data.polygons)
        d["face_sizes"] = sorted({len(p.vertices) for p in o.data.polygons})
        d["materials"] = len(o.data.materials)
    if o.type == 'ARMATURE':
        d["bones"] = sorted(b.name for b in o.data.bones)
    out["objects"][o.name] = d
print("INSPECT " + json.dumps(out))
"""


def _sandbox_env(root):
    env = dict(os.environ)
    env.update(BLENDER_USER_SCRIPTS=os.path.join(root, "scripts"),
               BLENDER_USER_CONFIG=os.path.join(root, "config"),
               BLENDER_USER_DATAFILES=os.path.join(root, "datafiles"),
               POLYPIPE_DEMO_SANDBOX="1")
    for k in ("BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG", "BLENDER_USER_DATAFILES"):
        os.makedirs(env[k], exist_ok=True)
    return env


def _blender(args, env=None):
    cmd = [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1"] + args
    return subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=TIMEOUT)


def _run_demo(mesh, skeleton, out, sandbox):
    return _blender(["--python", DEMO, "--", "--zip", helpers.ZIP_PATH, "--mesh", mesh,
                     "--skeleton", skeleton, "--out", out], env=_sandbox_env(sandbox))


def _log(proc):
    return "exit %s\n--- stdout:\n%s\n--- stderr:\n%s" % (proc.returncode, proc.stdout[-4000:], proc.stderr[-4000:])


class TestDemo(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if helpers.INSTALL_ERROR:
            raise unittest.SkipTest("add-on not installed")
        if not helpers.addon_module("native").available(retry=True):
            raise unittest.SkipTest("native module unavailable (see test_addon)")
        cls.mesh = helpers.mesh_path(helpers.ELLIPSOID)
        if cls.mesh is None:
            raise unittest.SkipTest("mesh %s not available" % helpers.ELLIPSOID)
        cls.tmp = tempfile.TemporaryDirectory(prefix="polypipe-demo-test-")
        cls.out = os.path.join(cls.tmp.name, "out")
        cls.skeleton = os.path.join(cls.tmp.name, "ellipsoid.json")
        helpers.addon_module("engine").save_skeleton(cls.skeleton, helpers.ELLIPSOID_BONES, "ellipsoid")
        cls.demo = _run_demo(cls.mesh, cls.skeleton, cls.out, os.path.join(cls.tmp.name, "sandbox"))
        cls.blend = os.path.join(cls.out, "ellipsoid_polypipe.blend")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_demo_writes_blend(self):
        self.assertEqual(self.demo.returncode, 0, _log(self.demo))
        self.assertIn("wrote %s" % self.blend, self.demo.stdout.splitlines(), _log(self.demo))
        self.assertTrue(os.path.isfile(self.blend))

    def test_blend_contains_polypipe(self):
        if not os.path.isfile(self.blend):
            self.skipTest("the demo wrote no .blend (see test_demo_writes_blend)")
        proc = _blender([self.blend, "--python-expr", INSPECT])
        self.assertEqual(proc.returncode, 0, _log(proc))
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("INSPECT ")]
        self.assertEqual(len(lines), 1, _log(proc))
        info = json.loads(lines[0][len("INSPECT "):])
        objs = info["objects"]
        self.assertEqual(sorted(objs), ["ellipsoid", "ellipsoid.polypipe", "ellipsoid.skeleton"])
        pipe = objs["ellipsoid.polypipe"]
        self.assertEqual(pipe["type"], "MESH")
        self.assertEqual(pipe["face_sizes"], [4], "not quad-only")
        self.assertGreater(pipe["faces"], 0)
        self.assertEqual(pipe["props"].get("polypipe_source"), "ellipsoid")
        self.assertEqual(pipe["props"].get("polypipe_armature"), "ellipsoid.skeleton")
        self.assertEqual(pipe["props"].get("polypipe_quads"), pipe["faces"])
        self.assertGreaterEqual(pipe["materials"], 1, "poly-pipe parts not colored")
        self.assertEqual(pipe["display_type"], "WIRE")
        self.assertTrue(pipe["show_in_front"])
        arm = objs["ellipsoid.skeleton"]
        self.assertEqual(arm["type"], "ARMATURE")
        self.assertEqual(arm["bones"], ["body"])
        self.assertTrue(arm["show_in_front"])
        self.assertEqual(objs["ellipsoid"]["type"], "MESH")
        self.assertEqual(objs["ellipsoid"]["display_type"], "SOLID")

    def test_render_views(self):
        if not os.path.isfile(self.blend):
            self.skipTest("the demo wrote no .blend (see test_demo_writes_blend)")
        pics = os.path.join(self.tmp.name, "pics")
        proc = _blender([self.blend, "--python", RENDER, "--", "--out", pics, "--size", "96",
                         "--views", "front,side"])
        self.assertEqual(proc.returncode, 0, _log(proc))
        for view in ("front", "side"):
            path = os.path.join(pics, "ellipsoid_polypipe_%s.png" % view)
            self.assertIn("wrote %s" % path, proc.stdout.splitlines(), _log(proc))
            img = bpy.data.images.load(path)
            try:
                self.assertEqual(max(img.size), 96)
                px = list(img.pixels)
            finally:
                bpy.data.images.remove(img)
            rgb = [tuple(px[i:i + 3]) for i in range(0, len(px), 4)]
            not_white = sum(1 for c in rgb if min(c) < 0.9)
            self.assertGreater(not_white, len(rgb) // 10, "%s view is (nearly) empty" % view)

    def test_bad_skeleton_exits_nonzero(self):
        bad = os.path.join(self.tmp.name, "outside.json")
        bones = [helpers.bone("body", (0.0, 0.0, -0.3), (0.0, 0.0, 0.9))]   # the tail is outside
        helpers.addon_module("engine").save_skeleton(bad, bones, "ellipsoid")
        out = os.path.join(self.tmp.name, "bad_out")
        proc = _run_demo(self.mesh, bad, out, os.path.join(self.tmp.name, "sandbox_bad"))
        self.assertNotEqual(proc.returncode, 0, _log(proc))
        self.assertIn("demo_blender.py: error:", proc.stderr, _log(proc))
        self.assertIn("body", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "ellipsoid_polypipe.blend")))
