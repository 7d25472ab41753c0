"""PolyPipe scripting API: a checked, pure-Python facade over the compiled core (no bpy).

Use it from background scripts, e.g.::

    blender -b scene.blend --python-expr "import polypipe_blender.engine as pp; ..."

or from plain Python with the add-on folder on ``sys.path`` (``import polypipe_blender.engine``) and the
compiled module beside it or in ``$POLYPIPE_NATIVE_DIR``.

Entry points: :func:`build_polypipe` / :func:`build_compatible_polypipes` (the coarse quad poly-pipe) and
:func:`quadrangulate` / :func:`quadrangulate_compatible` (the whole pipeline down to a semi-regular quad
mesh with quality metrics; :func:`quad_metrics` flattens its report).  A complete background script::

    # blender -b --python quad_man.py
    import polypipe_blender.engine as pp
    V, F = pp.read_mesh("data/meshes/man.off")
    bones = pp.load_skeleton("data/skeletons/man.json")["bones"]
    res = pp.quadrangulate(V, F, bones, model="man", target_quads=4000)
    print(pp.quad_metrics(res)["hausdorff"])

(the add-on must be installed, or its parent folder on ``sys.path``).

Every function checks its arguments before the core sees them and raises :class:`InputError` (a
``ValueError``) whose message names the model and, where one is to blame, the bone.  Errors the core raises
are passed on unchanged; they are subclasses of ``PolyPipeError`` and are reachable here as
``engine.PolyPipeError``, ``engine.MeshError``, ``engine.SkeletonError`` (with ``.bone``),
``engine.CompatibilityError`` and ``engine.CancelledError`` (looked up in the compiled module on first use).

Data conventions (see docs/skeleton-json.md):

* a mesh is ``vertices`` float64 (n, 3) and ``triangles`` int32 (m, 3) indices into ``vertices``;
* a bone is a dict ``{"name": str, "head": [x, y, z], "tail": [x, y, z], "parent": str ("" for none),
  "axis_head": bool, "axis_tail": bool}``, coordinates in the mesh's frame;
* a progress callback is ``progress(stage: str, fraction: float) -> bool``; returning False cancels the
  run (the core then raises ``CancelledError``).  Returning None counts as "go on".  If the callback
  itself raises, the run is cancelled and that exception is re-raised to the caller.
"""

import math
import numbers

import numpy as np

from . import native

__all__ = [
    "InputError", "DEFAULT_MERGE_TOLERANCE", "BONE_KEYS",
    "native_module", "check_mesh", "check_bones", "check_options",
    "read_mesh", "skeleton_from_json", "skeleton_to_json", "load_skeleton", "save_skeleton",
    "build_polypipe", "build_compatible_polypipes", "summary",
    "QUAD_DEFAULTS", "MAX_QUADS", "quadrangulate", "quadrangulate_compatible", "quad_metrics",
    "check_placed_vertices", "locate_on_surface", "interpolate_on_surface", "quad_quality",
    "metric_figures", "quad_mesh_metrics",
]

DEFAULT_MERGE_TOLERANCE = 0.005
BONE_KEYS = ("name", "head", "tail", "parent", "axis_head", "axis_tail")
_NATIVE_ERRORS = ("PolyPipeError", "MeshError", "SkeletonError", "CompatibilityError", "CancelledError")
_INT32_MAX = np.iinfo(np.int32).max


class InputError(ValueError):
    """An argument was rejected before reaching the core.

    ``model`` and ``bone`` name what is to blame ("" when nothing specific)."""

    def __init__(self, message, model="", bone=""):
        super().__init__(message)
        self.model = model or ""
        self.bone = bone or ""


def __getattr__(name):
    # engine.SkeletonError etc. come from the compiled module, loaded on first use.
    if name in _NATIVE_ERRORS:
        return getattr(native.load(), name)
    raise AttributeError("module %r has no attribute %r" % (__name__, name))


def native_module():
    """The compiled ``polypipe_native`` module (raises ``native.NativeModuleError`` if unavailable)."""
    return native.load()


def _where(model, bone=None):
    parts = []
    if model:
        parts.append("model '%s'" % model)
    if bone is not None:
        parts.append("bone '%s'" % bone)
    return (": ".join(parts) + ": ") if parts else ""


# --------------------------------------------------------------------------------------------- checks

def check_mesh(vertices, triangles, model=""):
    """Return ``(V, F)``: C-contiguous float64 (n, 3) and int32 (m, 3) copies-or-views of the inputs.

    Rejects wrong shapes, non-numeric or non-integer data, NaN/inf coordinates, out-of-range and
    repeated indices."""
    w = _where(model)
    try:
        V = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError("%svertices must be an (n, 3) array of numbers (%s)" % (w, exc), model)
    if V.ndim != 2 or V.shape[1] != 3:
        raise InputError("%svertices must have shape (n, 3), got %s" % (w, V.shape), model)
    if V.shape[0] < 3:
        raise InputError("%sthe mesh needs at least 3 vertices, got %d" % (w, V.shape[0]), model)
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError("%svertex %d is not finite: %s (%d such vertices)"
                         % (w, i, V[i].tolist(), int(bad.sum())), model)
    F = np.asarray(triangles)
    if F.dtype == object or F.dtype.kind not in "iu":
        raise InputError("%striangles must be an integer array, got dtype %s" % (w, F.dtype), model)
    if F.ndim != 2 or F.shape[1] != 3:
        raise InputError("%striangles must have shape (m, 3), got %s" % (w, F.shape), model)
    if F.shape[0] < 1:
        raise InputError("%sthe mesh has no triangles" % w, model)
    n = V.shape[0]
    if n > _INT32_MAX:
        raise InputError("%stoo many vertices (%d)" % (w, n), model)
    out = (F < 0) | (F >= n)
    if out.any():
        t = int(np.flatnonzero(out.any(axis=1))[0])
        raise InputError("%striangle %d has index out of range 0..%d: %s" % (w, t, n - 1, F[t].tolist()),
                         model)
    rep = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if rep.any():
        t = int(np.flatnonzero(rep)[0])
        raise InputError("%striangle %d repeats a vertex: %s" % (w, t, F[t].tolist()), model)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int32)


def _point(value, what, model, name):
    w = _where(model, name)
    try:
        p = [float(x) for x in value]
    except (TypeError, ValueError):
        raise InputError("%s%s must be 3 numbers, got %r" % (w, what, value), model, name)
    if len(p) != 3:
        raise InputError("%s%s must be 3 numbers, got %d" % (w, what, len(p)), model, name)
    if not all(math.isfinite(x) for x in p):
        raise InputError("%s%s is not finite: %s" % (w, what, p), model, name)
    return p


def _flag(value, what, model, name):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InputError("%s%s must be true or false, got %r" % (_where(model, name), what, value), model, name)


def check_bones(bones, model=""):
    """Return normalised copies of ``bones`` (all six keys present, plain Python types).

    Rejects: an empty list, non-dict entries, unknown keys, missing/empty/duplicate names, heads/tails that
    are not 3 finite numbers, zero-length bones, parents that name no bone (or the bone itself), non-bool
    axis flags."""
    if isinstance(bones, (str, bytes, dict)) or not hasattr(bones, "__iter__"):
        raise InputError("%sbones must be a list of bone dicts" % _where(model), model)
    bones = list(bones)
    if not bones:
        raise InputError("%sthe skeleton has no bones" % _where(model), model)
    out = []
    seen = set()
    for i, b in enumerate(bones):
        if not isinstance(b, dict):
            raise InputError("%sbone #%d must be a dict, got %s" % (_where(model), i, type(b).__name__),
                             model)
        name = b.get("name")
        if not isinstance(name, str) or not name:
            raise InputError("%sbone #%d has no name" % (_where(model), i), model)
        unknown = sorted(set(b) - set(BONE_KEYS))
        if unknown:
            raise InputError("%sunknown key(s) %s (allowed: %s)"
                             % (_where(model, name), ", ".join(map(str, unknown)), ", ".join(BONE_KEYS)),
                             model, name)
        if name in seen:
            raise InputError("%sduplicate bone name" % _where(model, name), model, name)
        seen.add(name)
        for key in ("head", "tail"):
            if key not in b:
                raise InputError("%smissing '%s'" % (_where(model, name), key), model, name)
        head = _point(b["head"], "head", model, name)
        tail = _point(b["tail"], "tail", model, name)
        if head == tail:
            raise InputError("%shead and tail coincide (zero-length bone) at %s"
                             % (_where(model, name), head), model, name)
        parent = b.get("parent", "")
        if parent is None:
            parent = ""
        if not isinstance(parent, str):
            raise InputError("%sparent must be a bone name, got %r" % (_where(model, name), parent),
                             model, name)
        out.append({"name": name, "head": head, "tail": tail, "parent": parent,
                    "axis_head": _flag(b.get("axis_head", False), "axis_head", model, name),
                    "axis_tail": _flag(b.get("axis_tail", False), "axis_tail", model, name)})
    for b in out:
        if b["parent"] == b["name"]:
            raise InputError("%sbone is its own parent" % _where(model, b["name"]), model, b["name"])
        if b["parent"] and b["parent"] not in seen:
            raise InputError("%sparent '%s' is not a bone of the skeleton"
                             % (_where(model, b["name"]), b["parent"]), model, b["name"])
    return out


def check_placed_vertices(placed, model=""):
    """Return ``{int: [x, y, z]}`` from ``placed`` (a dict of poly-pipe vertex index -> position, or None).

    These are the artist's placements of poly-pipe vertices (feature alignment): the core snaps each onto
    the surface (closest point) instead of projecting it radially.  Indices are those of the poly-pipe's
    ``vertices``; with a group, of the reference's layout (the same on every model)."""
    if placed is None:
        return {}
    if not isinstance(placed, dict):
        raise InputError("%splaced_vertices must be a dict {vertex index: (x, y, z)}, got %s"
                         % (_where(model), type(placed).__name__), model)
    out = {}
    for index, position in placed.items():
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, numbers.Integral) or index < 0:
            raise InputError("%splaced vertex index must be a non-negative integer, got %r"
                             % (_where(model), index), model)
        out[int(index)] = _point(position, "placed vertex %d" % index, model, None)
    return out


def _check_tolerance(value, model):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError("%smerge_tolerance must be a number, got %r" % (_where(model), value), model)
    value = float(value)
    if not (math.isfinite(value) and 0.0 < value < 1.0):
        raise InputError("%smerge_tolerance is a fraction of the bounding-box diagonal and must lie in "
                         "(0, 1), got %g" % (_where(model), value), model)
    return value


MAX_QUADS = 5000000   # largest quad count a run may ask for (target_quads, or implied by an edge length)

# Defaults of the core (native/core/include/polypipe/*.h), for documentation and the UI.
QUAD_DEFAULTS = {
    "merge_tolerance": DEFAULT_MERGE_TOLERANCE,
    "hinge_box_aspect": 2.0,
    "min_h": 0.2,
    "max_h": 0.8,
    "max_subdivision_depth": 8,
    "hinge_corner_turn": 0.0,
    "guide_weight": 4.0,
    "smoothing_iterations": 20,
    "fairing_iterations": 10,
    "untangle_iterations": 20,
    "reach_tips": True,
    "adapt_counts": True,
    "target_quads": 8000,
    "target_edge_length": 0.0,
    "compute_metrics": True,
    "distance_samples": 200000,
    "job_arena": True,
}


def _real_option(key, lo, hi, lo_open=False, hi_open=False, what=""):
    """A check for a finite number in [lo, hi] (open ends as flagged)."""
    def check(value, model):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise InputError("%s%s must be a number, got %r" % (_where(model), key, value), model)
        value = float(value)
        ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) \
            and (value < hi if hi_open else value <= hi)
        if not ok:
            raise InputError("%s%s%s must lie in %s%g, %g%s, got %g"
                             % (_where(model), key, (" (%s)" % what) if what else "",
                                "(" if lo_open else "[", lo, hi, ")" if hi_open else "]", value), model)
        return value
    return check


def _int_option(key, lo, hi, what=""):
    """A check for an integer in [lo, hi] (Python or numpy integers; floats with an integral value too)."""
    def check(value, model):
        if isinstance(value, (bool, np.bool_)):
            raise InputError("%s%s must be an integer, got %r" % (_where(model), key, value), model)
        if isinstance(value, numbers.Real) and not isinstance(value, numbers.Integral):
            f = float(value)
            if not (math.isfinite(f) and f == int(f)):
                raise InputError("%s%s must be an integer, got %r" % (_where(model), key, value), model)
            value = int(f)
        if not isinstance(value, numbers.Integral):
            raise InputError("%s%s must be an integer, got %r" % (_where(model), key, value), model)
        value = int(value)
        if not lo <= value <= hi:
            raise InputError("%s%s%s must lie in %d..%d, got %d"
                             % (_where(model), key, (" (%s)" % what) if what else "", lo, hi, value), model)
        return value
    return check


def _bool_option(key):
    def check(value, model):
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise InputError("%s%s must be true or false, got %r" % (_where(model), key, value), model)
    return check


_OPTION_CHECKS = {
    "merge_tolerance": _check_tolerance,
    "hinge_box_aspect": _real_option("hinge_box_aspect", 0.0, 100.0, lo_open=True,
                                     what="half-length over half-width of a hinge box"),
    "min_h": _real_option("min_h", 0.0, 1.0, lo_open=True, hi_open=True),
    "max_h": _real_option("max_h", 0.0, 1.0, lo_open=True, hi_open=True),
    "max_subdivision_depth": _int_option("max_subdivision_depth", 0, 32),
    "hinge_corner_turn": _real_option("hinge_corner_turn", 0.0, 2.0,
                                      what="share of the side faces' turn given to a hinge box corner"),
    "guide_weight": _real_option("guide_weight", 0.0, 1000.0),
    "smoothing_iterations": _int_option("smoothing_iterations", 0, 100000,
                                        what="sweeps of cross-patch relaxation"),
    "fairing_iterations": _int_option("fairing_iterations", 0, 100000,
                                      what="sweeps of fairing the quads on the surface"),
    "untangle_iterations": _int_option("untangle_iterations", 0, 100000,
                                       what="sweeps of untangling inverted quads on the surface"),
    "reach_tips": _bool_option("reach_tips"),
    "adapt_counts": _bool_option("adapt_counts"),
    "target_quads": _int_option("target_quads", 1, MAX_QUADS),
    "target_edge_length": _real_option("target_edge_length", 0.0, 1e30,
                                       what="mesh units; 0 uses target_quads"),
    "compute_metrics": _bool_option("compute_metrics"),
    "distance_samples": _int_option("distance_samples", 0, 100000000),
    "job_arena": _bool_option("job_arena"),
}


def check_options(options=None, model="", **overrides):
    """Return a checked copy of ``options`` updated with the non-None ``overrides``.

    Known keys (defaults in :data:`QUAD_DEFAULTS`; ``build_polypipe`` uses the first six):

    * ``merge_tolerance`` -- bone joints closer than this fraction of the bounding-box diagonal are one
      node, in (0, 1), default 0.005;
    * ``hinge_box_aspect`` -- half-length over half-width of a branching node's box, in (0, 100];
    * ``min_h``, ``max_h`` -- range of the inner-quad scale of hinge subdivision, in (0, 1),
      ``min_h <= max_h``;
    * ``max_subdivision_depth`` -- hinge subdivision levels, 0..32;
    * ``hinge_corner_turn`` -- hinge box corners turned towards the arcs of their side faces by this share
      of the faces' mean turn, in [0, 2], default 0 (the camel's legs: 1.5; docs/polypipe.md, *Box corners
      turned towards the legs*);
    * ``guide_weight`` -- pull of partition paths towards the poly-pipe edges, in [0, 1000];
    * ``smoothing_iterations`` -- sweeps of cross-patch relaxation, 0..100000 (0: per-patch maps only);
    * ``fairing_iterations`` -- sweeps of fairing the sampled quads on the surface, 0..100000 (0: raw
      samples; see docs/quadrangulation.md);
    * ``untangle_iterations`` -- sweeps of untangling the quads still inverted after fairing (in a group
      also those inverted in a half-way morph), 0..100000 (0: off; see docs/quadrangulation.md);
    * ``reach_tips`` -- bool, default True: move quad vertices onto the tips of protrusions narrower
      than a quad that the samples miss (see docs/quadrangulation.md);
    * ``adapt_counts`` -- bool, default True: in a group, sample a second time with more segments on the
      chords whose quads missed the surface (kept if it does better; see docs/quadrangulation.md; a
      single model is sampled once);
    * ``target_quads`` -- wanted output quad count, 1..MAX_QUADS, default 8000;
    * ``target_edge_length`` -- wanted edge length in mesh units, >= 0 (0: use ``target_quads``);
    * ``compute_metrics`` -- bool, default True;
    * ``distance_samples`` -- random points per surface for the Hausdorff/RMS distance, 0..1e8;
    * ``job_arena`` -- bool, default True: where the process's malloc is jemalloc 5 (Blender's), the
      core's memory comes from an arena of its own backed by transparent huge pages (job_arena.h;
      False for A/B measurements; the results are the same either way)."""
    if options is None:
        options = {}
    if not isinstance(options, dict):
        raise InputError("%soptions must be a dict, got %s" % (_where(model), type(options).__name__), model)
    merged = dict(options)
    merged.update({k: v for k, v in overrides.items() if v is not None})
    out = {}
    for key, value in merged.items():
        check = _OPTION_CHECKS.get(key)
        if check is None:
            raise InputError("%sunknown option %r (known: %s)"
                             % (_where(model), key, ", ".join(sorted(_OPTION_CHECKS))), model)
        out[key] = check(value, model)
    lo = out.get("min_h", QUAD_DEFAULTS["min_h"])
    hi = out.get("max_h", QUAD_DEFAULTS["max_h"])
    if ("min_h" in out or "max_h" in out) and lo > hi:
        raise InputError("%smin_h (%g) must not exceed max_h (%g)" % (_where(model), lo, hi), model)
    return out


def _wrap_progress(progress):
    if progress is None:
        return None, {}
    if not callable(progress):
        raise InputError("progress must be None or a callable (stage, fraction) -> bool")
    state = {}

    def callback(stage, fraction):
        if "error" in state:
            return False
        try:
            answer = progress(stage, fraction)
        except BaseException as exc:  # re-raised after the core has unwound
            state["error"] = exc
            return False
        return True if answer is None else bool(answer)

    return callback, state


def _call(fn, state, *args):
    try:
        return fn(*args)
    except BaseException as exc:
        err = state.get("error")
        if err is not None and err is not exc:
            raise err from exc
        raise


def _check_result(res, model):
    if not isinstance(res, dict) or "vertices" not in res or "quads" not in res:
        raise RuntimeError("%sthe core returned an unexpected result: %r" % (_where(model), type(res)))
    out = dict(res)
    out["vertices"] = np.asarray(res["vertices"], dtype=np.float64).reshape(-1, 3)
    out["quads"] = np.asarray(res["quads"], dtype=np.int32).reshape(-1, 4)
    if "centers" in res:
        out["centers"] = np.asarray(res["centers"], dtype=np.float64).reshape(-1, 3)
    if "face_part" in res:
        out["face_part"] = np.asarray(res["face_part"], dtype=np.int32).reshape(-1)
    q = out["quads"]
    if q.size and (q.min() < 0 or q.max() >= len(out["vertices"])):
        raise RuntimeError("%sthe core returned quads indexing past its %d vertices"
                           % (_where(model), len(out["vertices"])))
    return out


# ------------------------------------------------------------------------------------------- file I/O

def read_mesh(path):
    """Read an OFF/OBJ/PLY file with the core's reader: ``(V float64 (n,3), F int32 (m,3))``."""
    V, F = native.load().read_mesh(str(path))
    return np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int32)


def skeleton_from_json(text):
    """Parse skeleton JSON (docs/skeleton-json.md): ``{"model": str, "bones": [bone, ...]}``."""
    if isinstance(text, bytes):
        text = text.decode("utf-8")
    if not isinstance(text, str):
        raise InputError("skeleton JSON must be text, got %s" % type(text).__name__)
    data = native.load().skeleton_from_json(text)
    return {"model": data.get("model", ""), "bones": check_bones(data["bones"], data.get("model", ""))}


def skeleton_to_json(bones, model=""):
    """Serialise bone dicts (checked first) to skeleton JSON text."""
    return native.load().skeleton_to_json(check_bones(bones, model), str(model or ""))


def load_skeleton(path):
    """Read a skeleton JSON file: ``{"model": str, "bones": [...]}``."""
    with open(path, "r", encoding="utf-8") as fh:
        text = fh.read()
    return skeleton_from_json(text)


def save_skeleton(path, bones, model=""):
    """Write bones to a skeleton JSON file (UTF-8); returns the text written."""
    text = skeleton_to_json(bones, model)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
        if not text.endswith("\n"):
            fh.write("\n")
    return text


# ------------------------------------------------------------------------------------------ building

def build_polypipe(vertices, triangles, bones, model="", options=None, progress=None, merge_tolerance=None):
    """Inflate ``bones`` inside the mesh into a quad poly-pipe.

    Returns the core's result dict: ``vertices`` float64 (k,3), ``quads`` int32 (q,4) CCW seen from
    outside, ``centers`` float64 (k,3), ``face_part`` int32 (q,), ``genus``, ``rings``, ``nodes``,
    ``arcs``, ``arc_bones``, ``timings``.  ``merge_tolerance`` overrides ``options["merge_tolerance"]``.
    """
    model = str(model or "")
    V, F = check_mesh(vertices, triangles, model)
    checked = check_bones(bones, model)
    opts = check_options(options, model, merge_tolerance=merge_tolerance)
    callback, state = _wrap_progress(progress)
    res = _call(native.load().build_polypipe, state, V, F, checked, model, opts, callback)
    return _check_result(res, model)


def _check_models(models, reference):
    """Checked copies of the model dicts of a compatible run (same bone names as the reference)."""
    if isinstance(models, dict) or not hasattr(models, "__iter__"):
        raise InputError("models must be a list of model dicts")
    models = list(models)
    if not models:
        raise InputError("models is empty")
    if isinstance(reference, bool) or not isinstance(reference, numbers.Integral) \
            or not 0 <= int(reference) < len(models):
        raise InputError("reference must be an index in 0..%d, got %r" % (len(models) - 1, reference))
    checked = []
    names = set()
    for i, m in enumerate(models):
        if not isinstance(m, dict):
            raise InputError("model #%d must be a dict" % i)
        missing = [k for k in ("vertices", "triangles", "bones") if k not in m]
        name = str(m.get("name") or "model #%d" % i)
        if missing:
            raise InputError("model '%s': missing %s" % (name, ", ".join(missing)), name)
        if name in names:
            raise InputError("model '%s': duplicate model name" % name, name)
        names.add(name)
        V, F = check_mesh(m["vertices"], m["triangles"], name)
        checked.append({"name": name, "vertices": V, "triangles": F, "bones": check_bones(m["bones"], name),
                        "placed_vertices": check_placed_vertices(m.get("placed_vertices"), name)})
    ref = checked[int(reference)]
    ref_names = {b["name"] for b in ref["bones"]}
    for m in checked:
        mine = {b["name"] for b in m["bones"]}
        if mine != ref_names:
            lacks = sorted(ref_names - mine)
            extra = sorted(mine - ref_names)
            msg = "model '%s': bones differ from reference model '%s'" % (m["name"], ref["name"])
            if lacks:
                msg += "; missing: " + ", ".join(lacks)
            if extra:
                msg += "; extra: " + ", ".join(extra)
            raise InputError(msg, m["name"], (lacks or extra)[0])
    return checked


def build_compatible_polypipes(models, reference=0, options=None, progress=None, merge_tolerance=None):
    """Build poly-pipes with identical connectivity (same ``quads``) for several models.

    ``models``: list of dicts ``{"name", "vertices", "triangles", "bones"}``; every model must have the
    same bone names.  ``reference``: index of the model whose layout the others follow."""
    checked = _check_models(models, reference)
    opts = check_options(options, merge_tolerance=merge_tolerance)
    callback, state = _wrap_progress(progress)
    results = _call(native.load().build_compatible_polypipes, state, checked, int(reference), opts, callback)
    return [_check_result(r, m["name"]) for r, m in zip(results, checked)]


def summary(result):
    """Counts for display: ``{"vertices", "quads", "genus", "rings"}`` of a build result."""
    return {"vertices": int(len(result["vertices"])), "quads": int(len(result["quads"])),
            "genus": int(result.get("genus", 0)), "rings": int(result.get("rings", 0))}


# ------------------------------------------------------------------------------------ quadrangulation

def _surface_area(V, F):
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    return 0.5 * float(np.linalg.norm(np.cross(e1, e2), axis=1).sum())


def _check_edge_length(opts, V, F, model):
    """Reject a target edge length that would ask for more than MAX_QUADS quads on this surface."""
    length = opts.get("target_edge_length", 0.0)
    if length > 0.0:
        estimate = _surface_area(V, F) / (length * length)
        if estimate > MAX_QUADS:
            raise InputError("%starget_edge_length %g is too small for this mesh: about %.3g quads "
                             "(at most %d)" % (_where(model), length, estimate, MAX_QUADS), model)


def _check_quad_result(res, model):
    if not isinstance(res, dict) or "vertices" not in res or "quads" not in res or "polypipe" not in res:
        raise RuntimeError("%sthe core returned an unexpected result: %r" % (_where(model), type(res)))
    out = dict(res)
    out["vertices"] = np.asarray(res["vertices"], dtype=np.float64).reshape(-1, 3)
    out["quads"] = np.asarray(res["quads"], dtype=np.int32).reshape(-1, 4)
    out["quad_patch"] = np.asarray(res.get("quad_patch", ()), dtype=np.int32).reshape(-1)
    out["edge_segments"] = np.asarray(res.get("edge_segments", ()), dtype=np.int32).reshape(-1)
    out["polypipe"] = _check_result(res["polypipe"], model)
    out["report"] = dict(res.get("report") or {})
    q = out["quads"]
    if q.size and (q.min() < 0 or q.max() >= len(out["vertices"])):
        raise RuntimeError("%sthe core returned quads indexing past its %d vertices"
                           % (_where(model), len(out["vertices"])))
    if len(out["quad_patch"]) != len(q):
        raise RuntimeError("%sthe core returned %d quad_patch entries for %d quads"
                           % (_where(model), len(out["quad_patch"]), len(q)))
    return out


def quadrangulate(vertices, triangles, bones, model="", options=None, progress=None, placed_vertices=None,
                  **overrides):
    """Quadrangulate a closed triangle mesh along the poly-pipe of ``bones`` (the full pipeline: skeleton,
    poly-pipe, surface partition, parameterization, resampling, metrics).

    ``options`` is a dict of the keys listed in :func:`check_options`; keyword ``overrides`` (any of those
    keys, ``None`` meaning "not given") win over it.  ``progress(stage, fraction)`` is called from the
    thread running the core (the GIL is released in between, so another thread may poll or cancel);
    ``fraction`` runs from 0 to 1 over the whole run, ``stage`` is one of "skeleton", "poly-pipe",
    "partition", "parameterize", "relax", "resample", "metrics", "done".  Returning False raises
    ``engine.CancelledError``.  ``placed_vertices``: see :func:`check_placed_vertices`.

    Returns a dict:

    * ``vertices`` float64 (n, 3), ``quads`` int32 (q, 4) -- the semi-regular quad mesh, CCW seen from
      outside, welded and closed, in the input's frame;
    * ``quad_patch`` int32 (q,) -- the poly-pipe quad (patch) each output quad lies in;
    * ``edge_segments`` int32 -- segments per poly-pipe edge;
    * ``polypipe`` -- the :func:`build_polypipe` result;
    * ``report`` -- counts, ``metrics`` (``parameterization_stretch``, ``quad_mesh_stretch``,
      ``distance``, ``quads``, ``validity``; zeros when ``compute_metrics`` is False) and
      ``timings_seconds`` per stage.  :func:`quad_metrics` flattens the key figures.

    Example (background Blender, ``blender -b --python script.py``, or plain Python)::

        import polypipe_blender.engine as pp
        V, F = pp.read_mesh("data/meshes/man.off")
        sk = pp.load_skeleton("data/skeletons/man.json")
        res = pp.quadrangulate(V, F, sk["bones"], model="man", target_quads=2000,
                               progress=lambda stage, f: print("%-12s %3.0f%%" % (stage, 100 * f)))
        print(pp.quad_metrics(res))      # quads, hausdorff, inverted_quads, ...
    """
    model = str(model or "")
    V, F = check_mesh(vertices, triangles, model)
    checked = check_bones(bones, model)
    opts = check_options(options, model, **overrides)
    _check_edge_length(opts, V, F, model)
    placed = check_placed_vertices(placed_vertices, model)
    callback, state = _wrap_progress(progress)
    res = _call(native.load().quadrangulate, state, V, F, checked, model, opts, callback, placed)
    return _check_quad_result(res, model)


def quadrangulate_compatible(models, reference=0, options=None, progress=None, **overrides):
    """Quadrangulate several models with one quad layout: every result has the same ``quads`` array (and
    ``quad_patch``), so vertex ``i`` corresponds across models (blend shapes, morphing, transfer).

    ``models``: list of dicts ``{"name", "vertices", "triangles", "bones"}`` with the same bone names, and
    optionally ``"placed_vertices"`` (see :func:`check_placed_vertices`);
    ``reference``: index of the model whose poly-pipe layout the others follow.  Options, overrides and
    ``progress`` as in :func:`quadrangulate` (one progress range for the whole group).  Returns a list of
    :func:`quadrangulate` result dicts, in the order of ``models``.

    Example::

        import polypipe_blender.engine as pp
        models = []
        for name in ("man", "man_posed"):
            V, F = pp.read_mesh(name + ".off")
            models.append({"name": name, "vertices": V, "triangles": F,
                           "bones": pp.load_skeleton(name + ".json")["bones"]})
        a, b = pp.quadrangulate_compatible(models, reference=0, target_quads=2000)
        assert (a["quads"] == b["quads"]).all()
    """
    checked = _check_models(models, reference)
    opts = check_options(options, **overrides)
    for m in checked:
        _check_edge_length(opts, m["vertices"], m["triangles"], m["name"])
    callback, state = _wrap_progress(progress)
    results = _call(native.load().quadrangulate_compatible, state, checked, int(reference), opts, callback)
    return [_check_quad_result(r, m["name"]) for r, m in zip(results, checked)]


def _get(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def quad_metrics(result):
    """Key figures of a :func:`quadrangulate` result as a flat dict of plain numbers (what the add-on
    stores as ``polypipe_<key>`` custom properties on the result object):

    ``vertices``, ``quads``, ``patches`` (poly-pipe quads), ``genus``, ``seconds`` (total) always;
    when the metrics were computed also ``parameterization_stretch`` and ``quad_mesh_stretch``
    (normalized L2 stretch, 1 is ideal), ``hausdorff`` and ``rms`` (fractions of the input's
    bounding-box diagonal), ``inverted_quads``, ``turned_over_quads``, ``irregular_vertices``, ``min_scaled_jacobian``,
    ``mean_angle_deviation`` (degrees), ``valid`` (bool).  See docs/metrics.md."""
    report = result.get("report") or {}
    pipe = result.get("polypipe") or {}
    out = {
        "vertices": int(len(result["vertices"])),
        "quads": int(len(result["quads"])),
        "patches": int(len(pipe["quads"])) if "quads" in pipe else int(_get(report, "polypipe", "quads",
                                                                                default=0)),
        "genus": int(_get(report, "mesh_genus", default=pipe.get("genus", 0))),
    }
    timings = report.get("timings_seconds") or {}
    try:
        out["seconds"] = float(sum(float(v) for v in timings.values()))
    except (TypeError, ValueError, AttributeError):
        out["seconds"] = 0.0
    m = report.get("metrics") or {}
    if int(_get(m, "validity", "components", default=0)) > 0:   # else the metrics were not computed
        out.update(metric_figures(m))
        out["parameterization_stretch"] = float(_get(m, "parameterization_stretch", "l2_normalized",
                                                     default=0.0))
    return out


def metric_figures(metrics):
    """Flat figures of a metrics dict (a report's ``metrics``, or :func:`quad_mesh_metrics`):
    ``genus``, ``quad_mesh_stretch``, ``hausdorff``, ``rms``, ``inverted_quads``, ``turned_over_quads``
    (facing against the input surface), ``irregular_vertices``,
    ``min_scaled_jacobian``, ``mean_angle_deviation``, ``valid``."""
    m = metrics
    return {
        "genus": int(_get(m, "validity", "genus", default=-1)),
        "quad_mesh_stretch": float(_get(m, "quad_mesh_stretch", "l2_normalized", default=0.0)),
        "hausdorff": float(_get(m, "distance", "hausdorff_relative", default=0.0)),
        "rms": float(_get(m, "distance", "rms_relative", default=0.0)),
        "inverted_quads": int(_get(m, "quads", "inverted_quads", default=0)),
        "turned_over_quads": int(_get(m, "quads", "turned_over_quads", default=0)),
        "irregular_vertices": int(_get(m, "quads", "irregular_vertices", default=0)),
        "min_scaled_jacobian": float(_get(m, "quads", "min_scaled_jacobian", default=0.0)),
        "mean_angle_deviation": float(_get(m, "quads", "mean_angle_deviation_degrees", default=0.0)),
        "valid": bool(_get(m, "validity", "valid", default=False)),
    }


# ------------------------------------------------------------------------------- carrying data across

def locate_on_surface(vertices, triangles, points, model=""):
    """Where on the mesh each point is: ``(triangle int32 (k,), barycentric float64 (k, 3))`` of its
    closest surface point.  Quad mesh vertices lie on their input surface, so this finds the triangle and
    weights they were interpolated from."""
    V, F = check_mesh(vertices, triangles, model)
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(P).all():
        raise InputError("%spoints must be finite" % _where(model), model)
    faces, bary = native.load().locate_on_surface(V, F, np.ascontiguousarray(P))
    return np.asarray(faces, dtype=np.int32), np.asarray(bary, dtype=np.float64).reshape(-1, 3)


def interpolate_on_surface(triangles, faces, barycentric, values):
    """Per-vertex ``values`` (n, k) of a mesh interpolated at surface locations (``faces``, ``barycentric``
    as :func:`locate_on_surface` gives them): (len(faces), k), e.g. skin weights of a quad mesh."""
    F = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    values = np.asarray(values, dtype=np.float64)
    flat = values.ndim == 1
    values = values.reshape(len(values), -1)
    corners = values[F[np.asarray(faces, dtype=np.int64)]]        # (k, 3, c)
    out = np.einsum("kj,kjc->kc", np.asarray(barycentric, dtype=np.float64), corners)
    return out[:, 0] if flat else out


def quad_quality(vertices, quads):
    """Shape quality of a quad mesh (docs/metrics.md): ``inverted_quads``, ``degenerate_quads``,
    ``min_scaled_jacobian``, ``mean_angle_deviation`` (degrees) and ``per_quad_scaled_jacobian`` (q,)."""
    V = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    Q = np.ascontiguousarray(quads, dtype=np.int32).reshape(-1, 4)
    if Q.size and (Q.min() < 0 or Q.max() >= len(V)):
        raise InputError("quads index past the %d vertices" % len(V))
    res = dict(native.load().quad_quality(V, Q))
    res["per_quad_scaled_jacobian"] = np.asarray(res["per_quad_scaled_jacobian"], dtype=np.float64)
    return res


def quad_mesh_metrics(vertices, triangles, quad_vertices, quads, distance_samples=200000, model=""):
    """The figures of docs/metrics.md for any quad mesh (another remesher's, say) against the input
    triangle mesh, computed by the same core code as :func:`quadrangulate`'s report: a dict laid out as
    that report's ``metrics`` (``quad_mesh_stretch``, ``distance``, ``quads``, ``validity`` for the input's
    genus; no ``parameterization_stretch``).  :func:`metric_figures` flattens it."""
    V, F = check_mesh(vertices, triangles, model)
    QV = np.ascontiguousarray(quad_vertices, dtype=np.float64).reshape(-1, 3)
    Q = np.ascontiguousarray(quads, dtype=np.int32).reshape(-1, 4)
    if not len(Q):
        raise InputError("%sthe quad mesh has no quads" % _where(model), model)
    if Q.min() < 0 or Q.max() >= len(QV):
        raise InputError("%squads index past the %d vertices" % (_where(model), len(QV)), model)
    samples = _int_option("distance_samples", 0, _INT32_MAX)(distance_samples, model)
    return native.load().quad_mesh_metrics(V, F, QV, Q, samples)
