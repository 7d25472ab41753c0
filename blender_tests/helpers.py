"""Shared helpers of the Blender tests (not a test module).

Test data: meshes come from Debian's libcgal-demo/libcgal-dev data and two humanoids of its assimp-testmodels
(``data/meshes/`` after ``scripts/extract_test_data.sh``; if that folder lacks a file it is extracted from
``/usr/share/doc/libcgal-dev/data.tar.gz`` or converted by ``scripts/convert_assimp_models.py`` into a temporary
cache), skeletons from ``data/skeletons/*.json``.
"""

import functools
import glob
import json
import os
import subprocess
import tarfile
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MESH_DIR = os.path.join(ROOT, "data", "meshes")
SKELETON_DIR = os.path.join(ROOT, "data", "skeletons")
NPM_DIR = os.path.join(ROOT, "data", "npm", "node_modules")   # scripts/install_npm_models.sh
CGAL_TARBALLS = ("/usr/share/doc/libcgal-dev/data.tar.gz", "/usr/share/doc/libcgal-demo/data.tar.gz",
                 "/usr/share/doc/libcgal-demo/demo.tar.gz")
FBX_DIR = "/usr/share/assimp/models/FBX"
ADDON = "polypipe_blender"

# set by run.py
ZIP_PATH = None
INSTALL_ERROR = None

_cache_dir = None


# ------------------------------------------------------------------------------------------ add-on

def addon_module(name=None):
    """The installed add-on package (or one of its submodules)."""
    import importlib
    mod = importlib.import_module(ADDON if name is None else ADDON + "." + name)
    return mod


def native_status():
    try:
        return addon_module("native").status()
    except Exception as exc:  # noqa: BLE001
        return "add-on not importable: %s" % exc


def skip_without_native():
    """For setUpClass: raise SkipTest when the add-on is not installed or its native module is missing."""
    if INSTALL_ERROR:
        raise unittest.SkipTest("add-on not installed")
    if not addon_module("native").available(retry=True):
        raise unittest.SkipTest("native module unavailable (see test_addon)")


def faces(me):
    """``(loop totals, loop vertex indices)`` of a Blender mesh."""
    totals = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("loop_total", totals)
    loops = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", loops)
    return totals, loops


def assert_identical_quad_faces(test, quads, reference):
    """Every object of ``quads`` is all quads, has the face array of ``quads[reference]`` and genus 0."""
    ref = faces(quads[reference].data)
    for q in quads:
        with test.subTest(q.name):
            totals, loops = faces(q.data)
            test.assertTrue((totals == 4).all())
            np.testing.assert_array_equal(totals, ref[0])
            np.testing.assert_array_equal(loops, ref[1])
            test.assertEqual(q["polypipe_genus"], 0)


def evaluated_vertices(obj):
    """Vertex positions of ``obj`` after shape keys and modifiers (local frame)."""
    import bpy
    dg = bpy.context.evaluated_depsgraph_get()
    dg.update()
    ev = obj.evaluated_get(dg)
    me = ev.to_mesh()
    try:
        return addon_module("bridge").mesh_vertices(me)
    finally:
        ev.to_mesh_clear()


def diagonal(V):
    """Bounding-box diagonal of the points ``V``."""
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def set_shape_keys(obj, values):
    """Each shape key of ``obj`` but the basis to ``values[name]``, 0 where not given."""
    for kb in obj.data.shape_keys.key_blocks[1:]:
        kb.value = values.get(kb.name, 0.0)


ISSUE_BOUNDS = {"hausdorff": 0.01, "rms": 0.001, "inverted": 0}   # issue #4: the single-model bounds


def print_group_figures(prefix, quads, seconds):
    """One line per quad object of a group run: its fidelity and quad counts against ISSUE_BOUNDS."""
    print("%s: %d models, %d quads each, %.1f s" % (prefix, len(quads), len(quads[0].data.polygons), seconds))
    for q in quads:
        print("%s: %-22s Hausdorff %.3f %% RMS %.4f %% inverted %d turned over %d (issue: <= %g %%, <= %g %%, %d)"
              % (prefix, q.name, 100 * q["polypipe_hausdorff"], 100 * q["polypipe_rms"], q["polypipe_inverted_quads"],
                 q.get("polypipe_turned_over_quads", -1),
                 100 * ISSUE_BOUNDS["hausdorff"], 100 * ISSUE_BOUNDS["rms"], ISSUE_BOUNDS["inverted"]))


def assert_keys_reproduce_models(test, morph, names, reference, quads, check_alignment=None):
    """The morph object has one shape key per model but the reference (its basis), in order, the faces of
    the quad meshes, and each model's key at 1 (the others 0) gives that model's quad mesh after its
    stored alignment within 1e-6 of the model size.  ``check_alignment(name, M)``, if given, asserts
    what each stored 4x4 alignment must be.  A keyframed sequence is set aside meanwhile (it would drive
    the values)."""
    blocks = morph.data.shape_keys.key_blocks
    others = [n for i, n in enumerate(names) if i != reference]
    test.assertEqual([kb.name for kb in blocks][1:], others)
    np.testing.assert_array_equal(faces(morph.data)[1], faces(quads[0].data)[1])
    alignments = addon_module("group").morph_alignments(morph)
    apply_matrix = addon_module("morph").apply_matrix
    mesh_vertices = addon_module("bridge").mesh_vertices
    key_anim = morph.data.shape_keys.animation_data
    action = key_anim.action if key_anim else None
    if key_anim:
        key_anim.action = None
    try:
        for name, q in zip(names, quads):
            with test.subTest(name=name):
                set_shape_keys(morph, {name: 1.0})
                got = evaluated_vertices(morph)
                M = alignments[name]
                if check_alignment:
                    check_alignment(name, M)
                want = apply_matrix(M, mesh_vertices(q.data))
                test.assertLessEqual(float(np.abs(got - want).max()), 1e-6 * diagonal(want))
    finally:
        set_shape_keys(morph, {})
        if key_anim:
            key_anim.action = action


def require_native(test):
    """Skip the calling test if the native module is missing (test_addon reports that as a failure)."""
    if INSTALL_ERROR:
        test.skipTest("add-on not installed")
    native = addon_module("native")
    if not native.available(retry=True):
        test.skipTest("native module unavailable (see test_addon)")
    return native.load()


# -------------------------------------------------------------------------------------------- data

def _cache():
    global _cache_dir
    if _cache_dir is None:
        _cache_dir = os.path.join(tempfile.gettempdir(), "polypipe-test-meshes")
        os.makedirs(_cache_dir, exist_ok=True)
    return _cache_dir


@functools.lru_cache(maxsize=None)
def _assimp_conversions():
    """scripts/convert_assimp_models.py (the humanoids converted from Debian's assimp-testmodels), loaded
    once."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("convert_assimp_models",
                                                  os.path.join(ROOT, "scripts", "convert_assimp_models.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def mesh_path(name):
    """Path of a CGAL sample mesh (e.g. "ellipsoid.off") or of a mesh that scripts/convert_assimp_models.py
    makes (e.g. "makehuman.off"), or None if it cannot be found."""
    p = os.path.join(MESH_DIR, name)
    if os.path.isfile(p):
        return p
    cached = os.path.join(_cache(), name)
    if os.path.isfile(cached):
        return cached
    convert = _assimp_conversions()
    if name in convert.CONVERSIONS:
        try:
            return convert.convert(name, _cache())
        except (OSError, subprocess.CalledProcessError):
            return None  # assimp-testmodels or assimp-utils missing
    for tb in CGAL_TARBALLS:
        if not os.path.isfile(tb):
            continue
        with tarfile.open(tb) as tar:
            for member in tar:
                if member.isfile() and os.path.basename(member.name) == name and "/meshes/" in member.name:
                    with tar.extractfile(member) as src, open(cached + ".tmp", "wb") as dst:
                        dst.write(src.read())
                    os.replace(cached + ".tmp", cached)
                    return cached
    return None


def require_mesh(test, name):
    p = mesh_path(name)
    if p is None:
        test.skipTest("mesh %s not available (install libcgal-dev / run scripts/extract_test_data.sh)" % name)
    return p


def read_off(path):
    """Independent OFF reader: ``(V float64 (n,3), faces list[list[int]])`` exactly as in the file."""
    with open(path, "r", errors="replace") as fh:
        toks = [ln.split("#", 1)[0].split() for ln in fh]
    toks = [t for t in toks if t]
    head = toks[0]
    k = 1
    if head[0].upper().endswith("OFF"):
        counts = head[1:] if len(head) > 1 else toks[1]
        k = 1 if len(head) > 1 else 2
    else:
        counts, k = head, 1
    nv, nf = int(counts[0]), int(counts[1])
    V = np.array([[float(x) for x in t[:3]] for t in toks[k:k + nv]], dtype=np.float64)
    faces = []
    for t in toks[k + nv:k + nv + nf]:
        n = int(t[0])
        faces.append([int(x) for x in t[1:1 + n]])
    return V, faces


def skeleton_fixtures():
    """``[(json_path, mesh_path)]`` for the fixtures in data/skeletons whose mesh is available.

    The mesh is the file named by the fixture's ``model`` (or its file stem) + ".off"."""
    out = []
    for p in sorted(glob.glob(os.path.join(SKELETON_DIR, "**", "*.json"), recursive=True)):
        if os.path.relpath(p, SKELETON_DIR).split(os.sep)[0] == "drafts":
            continue  # not yet valid: see docs/fixtures.md
        try:
            with open(p, encoding="utf-8") as fh:
                data = json.load(fh)
        except (OSError, ValueError):
            continue
        if data.get("format") != "polypipe-skeleton":
            continue
        stem = os.path.splitext(os.path.basename(p))[0]
        for name in (data.get("model"), stem, stem.split(".")[0]):
            if name:
                m = mesh_path(name + ".off")
                if m:
                    out.append((p, m))
                    break
    return out


# First one with enough models wins. The humanoids come first (test_group.py; five of them, two converted
# from assimp-testmodels, docs/fixtures.md, "Humanoid group"); the quadrupeds (six of
# them, without the bull) have their own test, test_group_quadruped.py (docs/fixtures.md, "Quadruped group").
GROUP_FOLDERS = ("humanoid", "quadruped")


def group_fixture(min_models=5):
    """``(folder, [(model, mesh_path, skeleton_path)])``: the first group of data/skeletons/<folder>/
    (GROUP_FOLDERS) with at least ``min_models`` models whose meshes are available, else the largest."""
    best = (None, [])
    for folder in GROUP_FOLDERS:
        rows = []
        for p in sorted(glob.glob(os.path.join(SKELETON_DIR, folder, "*.json"))):
            name = os.path.splitext(os.path.basename(p))[0]
            m = mesh_path(name + ".off")
            if m:
                rows.append((name, m, p))
        if len(rows) >= min_models:
            return folder, rows
        if len(rows) > len(best[1]):
            best = (folder, rows)
    return best


def bone(name, head, tail, parent="", axis_head=False, axis_tail=False):
    return {"name": name, "head": [float(x) for x in head], "tail": [float(x) for x in tail],
            "parent": parent, "axis_head": axis_head, "axis_tail": axis_tail}


# Fallback when data/skeletons has no fixture for a small genus-0 mesh: one bone along the long axis of
# CGAL's ellipsoid.off (semi-axes 0.2, 0.3, 0.5), well inside it.
ELLIPSOID = "ellipsoid.off"
ELLIPSOID_BONES = [bone("body", (0.0, 0.0, -0.3), (0.0, 0.0, 0.3))]


_genus0_choice = None


def genus0_case(test, max_vertices=20000):
    """``(mesh_path, bones, model)``: a genus-0 fixture from data/skeletons with a small mesh that the
    core accepts with default options, else ellipsoid.off with ELLIPSOID_BONES (the choice is made once
    per run; a rejected fixture is reported on stdout, it is the core's tests' business)."""
    global _genus0_choice
    if _genus0_choice is None:
        engine = addon_module("engine")
        for jp, mp in skeleton_fixtures():
            V, faces = read_off(mp)
            if len(V) > max_vertices or _genus(faces) != 0:
                continue
            sk = engine.load_skeleton(jp)
            model = sk["model"] or os.path.splitext(os.path.basename(mp))[0]
            try:
                Vn, Fn = engine.read_mesh(mp)
                engine.build_polypipe(Vn, Fn, sk["bones"], model=model)
            except Exception as exc:  # noqa: BLE001
                print("helpers: fixture %s not usable here (%s: %s)" % (jp, type(exc).__name__, exc))
                continue
            _genus0_choice = (mp, sk["bones"], model)
            break
        else:
            _genus0_choice = (None, ELLIPSOID_BONES, "ellipsoid")
    mp, bones, model = _genus0_choice
    if mp is None:
        mp = require_mesh(test, ELLIPSOID)
    return mp, [dict(b) for b in bones], model


def _genus(faces):
    edges = set()
    verts = set()
    nf = 0
    for f in faces:
        verts.update(f)
        for a, b in zip(f, f[1:] + f[:1]):
            edges.add((min(a, b), max(a, b)))
        nf += 1
    chi = len(verts) - len(edges) + nf
    return (2 - chi) // 2


# ---------------------------------------------------------------------------------------- blender

def run_cancelled_at(job, stage, timeout=120.0):
    """Start ``job`` (an ``operators.Job``), cancel it when the core reports ``stage``, wait for it.
    Returns, per progress call, whether it ran on the main thread."""
    import threading
    on_main = []
    original = job._progress

    def spy(stage_now, fraction):
        on_main.append(threading.current_thread() is threading.main_thread())
        if stage_now == stage:
            job.cancel()
        return original(stage_now, fraction)

    job._progress = spy
    job.start()
    job.join(timeout)
    return on_main


def clear_scene():
    """Remove every object and orphaned datablock the tests create; reset the PolyPipe settings."""
    import bpy
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for coll in (bpy.data.meshes, bpy.data.armatures, bpy.data.materials, bpy.data.actions,
                 bpy.data.cameras, bpy.data.lights, bpy.data.images):
        for block in list(coll):
            if block.users == 0:
                coll.remove(block)
    scene = bpy.context.scene
    if hasattr(scene, "polypipe"):
        scene.polypipe.mesh = None
        scene.polypipe.armature = None
        scene.polypipe.merge_tolerance = 0.005
        scene.polypipe.hinge_corner_turn = 0.0
        scene.polypipe.use_modifiers = True


def load_off_object(path, name=None, matrix_world=None):
    """A new mesh object with the file's vertices and faces (faces kept as in the file)."""
    bridge = addon_module("bridge")
    V, faces = read_off(path)
    name = name or os.path.splitext(os.path.basename(path))[0]
    return bridge.new_mesh_object(name, V, faces, matrix_world=matrix_world)


def sample_matrix(angle=0.7, axis=(1.0, 2.0, 0.5), scale=(1.5, 0.8, 2.0), loc=(0.3, -1.2, 2.5)):
    """A non-identity world matrix: translation @ rotation @ non-uniform scale."""
    from mathutils import Matrix, Vector
    S = Matrix.Diagonal(Vector(scale + (1.0,)) if len(scale) == 3 else Vector(scale))
    return Matrix.Translation(Vector(loc)) @ Matrix.Rotation(angle, 4, Vector(axis).normalized()) @ S


def to_np(m):
    return np.array([list(r) for r in m], dtype=np.float64)


class BlenderTestCase(unittest.TestCase):
    """Clears the scene around each test; fails the test if the add-on is not installed."""

    def setUp(self):
        if INSTALL_ERROR:
            self.fail("add-on not installed: %s" % INSTALL_ERROR)
        clear_scene()

    def tearDown(self):
        clear_scene()

    def assertMeshDataUnchanged(self, before, mesh):
        """``mesh``'s data is as ``before`` (a ``bridge.mesh_data_snapshot``) recorded it."""
        after = addon_module("bridge").mesh_data_snapshot(mesh.data)
        for k in before:
            self.assertEqual(before[k].tobytes(), after[k].tobytes(), k)

    def assertUndoRemovesResult(self, run, mesh, result_name):
        """``run()`` (an operator call, undo pushed) makes ``result_name``; one undo removes it again and
        leaves ``mesh`` and the armature "rig" as they were."""
        import bpy
        mesh_name, before = mesh.name, addon_module("bridge").mesh_data_snapshot(mesh.data)
        bpy.ops.ed.undo_push(message="before PolyPipe")
        self.assertEqual(run(), {'FINISHED'})
        self.assertIn(result_name, bpy.data.objects)
        bpy.ops.ed.undo()
        self.assertNotIn(result_name, bpy.data.objects)
        # undo reloaded the data: fetch the mesh again
        self.assertMeshDataUnchanged(before, bpy.data.objects[mesh_name])
        self.assertIn("rig", bpy.data.objects)

    def assertBonesClose(self, a, b, tol=1e-6, msg=""):
        """Same bones (matched by name; Blender lists bones in hierarchy order) within ``tol``."""
        a = sorted(a, key=lambda x: x["name"])
        b = sorted(b, key=lambda x: x["name"])
        self.assertEqual([x["name"] for x in a], [x["name"] for x in b], msg)
        for x, y in zip(a, b):
            for key in ("head", "tail"):
                d = np.abs(np.asarray(x[key]) - np.asarray(y[key])).max()
                self.assertLessEqual(d, tol, "%s bone %s %s: %s vs %s" % (msg, x["name"], key, x[key], y[key]))
            for key in ("parent", "axis_head", "axis_tail"):
                self.assertEqual(x.get(key, "" if key == "parent" else False),
                                 y.get(key, "" if key == "parent" else False),
                                 "%s bone %s %s" % (msg, x["name"], key))


class NativeTestCase(BlenderTestCase):
    """A BlenderTestCase that needs the native module (skipped without); ``self.bridge`` and
    ``self.engine`` are the add-on's bpy<->numpy bridge and its native facade."""

    def setUp(self):
        super().setUp()
        require_native(self)
        self.bridge = addon_module("bridge")
        self.engine = addon_module("engine")


class NativeTempDirTestCase(NativeTestCase):
    """A NativeTestCase with a temporary folder ``self.tmp`` (a TemporaryDirectory, removed after
    the test)."""

    def setUp(self):
        super().setUp()
        self.tmp = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.tmp.cleanup()
        super().tearDown()
