"""PolyPipe and Blender's QuadriFlow side by side, and the scaling of PolyPipe with the input size
(issue #5), in one background Blender session; writes a Markdown report (docs/benchmarks-quadriflow.md).

    scripts/bench.sh [--quick] [--out FILE] [--models M ...] [--quads N ...] [--samples K]
    blender -b --factory-startup --python scripts/bench_quadriflow.py -- [the same options] [--zip ZIP]

For every model (CGAL meshes in data/meshes/ with a skeleton fixture in data/skeletons/) and quad count,
two jobs run on the same input object, each in a background Blender of its own started from this one
(scripts/benchlib.py: peak memory and CPU seconds):

* ours, as the Quadrangulate operator runs in the background: read the mesh and the armature from
  Blender (``operators.read_targets``), ``engine.quadrangulate`` without metrics, write the ``.quads``
  object (``operators.quads_to_object``), each timed;
* QuadriFlow: ``bpy.ops.object.quadriflow_remesh(mode='FACES', target_faces=N)``, its other options at
  their defaults.

Afterwards, untimed and outside the peak, each output is read back from its Blender object and scored by
the same core code against the input file (``engine.quad_mesh_metrics``, docs/metrics.md); a QuadriFlow
result that left the mesh as it was, kept non-quad faces, holes or other components is reported so.
Scaling: the scaling model decimated by Blender's Decimate modifier to the smallest size, then every
triangle split into n^2 on its own plane (the surface, so its skeleton, stays as it was) for the larger
sizes; our pipeline at 10,000 quads on each, and the log-log slope of time and memory.

``--quick``: two small models at 2,000 quads, scaling at 10k and 100k triangles, 20,000 distance samples,
written to out/bench/ (the committed report is left alone).
"""

import argparse
import datetime
import importlib
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import benchlib  # noqa: E402  (scripts/benchlib.py)
import blender_script  # noqa: E402
import demo_blender  # noqa: E402  (add-on install in a sandbox, empty scene)
import bench_report  # noqa: E402  (scripts/bench_report.py: rows to Markdown)

ROOT = os.path.dirname(HERE)
PREFIX = "bench_quadriflow.py: "
MODELS = ("armadillo", "bunny00", "man", "camel", "refined_elephant", "elephant", "eight", "cow")
QUICK_MODELS = ("eight", "cow")
QUADS = (2000, 10000)
SCALING_MODEL = "bunny00"
SCALING_TRIANGLES = (10000, 100000, 1000000)
SCALING_BASE = 10000        # triangles of the decimated scaling model, the surface of every size
SCALING_QUADS = 10000
OURS, QUADRIFLOW = bench_report.OURS, bench_report.QUADRIFLOW


class BenchError(RuntimeError):
    pass


def parse_args(argv):
    p = argparse.ArgumentParser(prog="scripts/bench_quadriflow.py", description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="small models and sizes (a check of the machinery)")
    p.add_argument("--models", nargs="+", help="default: %s (quick: %s)" % (" ".join(MODELS),
                                                                          " ".join(QUICK_MODELS)))
    p.add_argument("--quads", type=int, nargs="+", help="target quad counts (default 2000 10000; quick 2000)")
    p.add_argument("--scaling-model", default=SCALING_MODEL)
    p.add_argument("--scaling-triangles", type=int, nargs="*",
                   help="input sizes of the scaling runs (default 10k 100k 1M; quick 10k 100k; none: skip)")
    p.add_argument("--samples", type=int, help="distance samples per surface (default 200000; quick 20000)")
    p.add_argument("--timeout", type=int, default=1800, help="seconds per job before it counts as failed")
    p.add_argument("--repeats", type=int, default=1,
                   help="runs per row; each row shows the run with the median wall time (default 1)")
    p.add_argument("--out", help="report (default docs/benchmarks-quadriflow.md; quick: out/bench/...)")
    p.add_argument("--zip", default=os.path.join(ROOT, "build", "polypipe_blender.zip"))
    p.add_argument("--no-install", action="store_true", help="use the add-on already enabled here")
    p.add_argument("--no-job-arena", action="store_true",
                   help="our core's memory from Blender's own jemalloc arenas (A/B of the job arena)")
    p.add_argument("--job", help=argparse.SUPPRESS)       # JSON: run one job (the benchmark's own use)
    p.add_argument("--result", help=argparse.SUPPRESS)    # where that job writes its row
    args = p.parse_args(argv)
    args.argv = without_zip(argv)
    quick = args.quick
    args.models = args.models or list(QUICK_MODELS if quick else MODELS)
    args.quads = args.quads or ([2000] if quick else list(QUADS))
    if args.scaling_triangles is None:
        args.scaling_triangles = list(SCALING_TRIANGLES[:2] if quick else SCALING_TRIANGLES)
    args.samples = args.samples or (20000 if quick else 200000)
    if not args.out:
        args.out = os.path.join(ROOT, "out", "bench", "benchmarks-quadriflow-quick.md") if quick \
            else os.path.join(ROOT, "docs", "benchmarks-quadriflow.md")
    return args


def without_zip(argv):
    """The options as scripts/bench.sh was given them (it adds ``--zip``), for the report."""
    out = list(argv)
    if "--zip" in out:
        i = out.index("--zip")
        del out[i:i + 2]
    return out


def addon(name):
    """A module of the installed add-on."""
    return importlib.import_module("polypipe_blender." + name)


# ------------------------------------------------------------------------------------- inputs (bpy)

def model_files(model):
    return (os.path.join(ROOT, "data", "meshes", model + ".off"),
            os.path.join(ROOT, "data", "skeletons", model + ".json"))


def file_input(mesh_path, skeleton_path):
    """``(V, F, bones)`` of a mesh file and its skeleton fixture, as the core reads them."""
    engine = addon("engine")
    V, F = engine.read_mesh(mesh_path)
    return V, F, engine.load_skeleton(skeleton_path)["bones"]


def scaled_input(model, triangles):
    """``(V, F, bones)`` of ``model`` at about ``triangles`` triangles: Blender's Decimate (collapse)
    takes it down to SCALING_BASE triangles, a 1-to-n^2 split (benchlib.split_triangles) up from
    there, so every size has one surface."""
    import bpy
    bridge = addon("bridge")
    V, F, bones = file_input(*model_files(model))
    obj = bridge.new_mesh_object(model + ".decimate", V, F)
    mod = obj.modifiers.new("decimate", 'DECIMATE')
    mod.ratio = min(1.0, SCALING_BASE / float(len(F)))
    V, F = bridge.mesh_to_arrays(obj, use_modifiers=True)
    bpy.data.objects.remove(obj)
    return (*benchlib.split_triangles(V, F, benchlib.split_factor_for(len(F), triangles)), bones)


def scene_input(name, V, F, bones):
    """The mesh as a Blender object with its armature, the active and only selected object; the state
    of a job."""
    import bpy
    bridge = addon("bridge")
    mesh = bridge.new_mesh_object(name, V, F)
    arm = bridge.bones_to_armature(bones, name=name + ".rig", mesh_obj=mesh)
    arm.select_set(False)
    mesh.select_set(True)
    bpy.context.view_layer.objects.active = mesh
    return {"name": name, "V": V, "F": F, "mesh": mesh, "armature": arm}


# ----------------------------------------------------------------------------------------- jobs (bpy)

def run_ours(state, target, job_arena=True):
    """Our pipeline as the Quadrangulate operator runs it in the background, each step timed
    (``job_arena``: the engine option of that name, True as in the add-on)."""
    import bpy
    engine, operators = addon("engine"), addon("operators")
    settings = bpy.context.scene.polypipe
    settings.mesh, settings.armature = state["mesh"], state["armature"]
    settings.target_quads = target
    settings.compute_metrics = False
    start = time.perf_counter()
    V, F, bones = operators.read_targets(state["mesh"], state["armature"], settings)
    read = time.perf_counter()
    options = engine.check_options(settings.quad_options(), state["name"], job_arena=job_arena)
    result = engine.quadrangulate(V, F, bones, model=state["name"], options=options)
    core = time.perf_counter()
    obj = operators.quads_to_object(state["mesh"], result, armature=state["armature"], options=options)
    end = time.perf_counter()
    stages = {"read from Blender": read - start}
    stages.update(result["report"].get("timings_seconds", {}))
    stages["write-back"] = end - core
    return {"output": obj.name, "wall_seconds": end - start, "stages": stages}


def run_quadriflow(state, target):
    """``quadriflow_remesh`` on the input object (it replaces the object's mesh data when it succeeds)."""
    import bpy
    output, error = [], ""
    start = time.perf_counter()
    try:
        with benchlib.captured_output(output):
            bpy.ops.object.quadriflow_remesh(mode='FACES', target_faces=target)
    except RuntimeError as exc:    # QuadriFlow's ERROR reports ("Remeshing failed")
        error = str(exc).strip().replace("Error: ", "")
    seconds = time.perf_counter() - start
    # Its warnings (a mesh it refuses, left unchanged) are only printed.
    warnings = [line.split("Warning: ", 1)[1] for line in "".join(output).splitlines() if "Warning: " in line]
    return {"output": state["name"], "wall_seconds": seconds, "error": "; ".join([error] + warnings if error
                                                                                else warnings)}


def output_faces(obj):
    """``(V, quads (q, 4), number of faces that are not quads, number of faces)`` of a mesh object."""
    import numpy as np
    snap = addon("bridge").mesh_data_snapshot(obj.data)
    V = snap["co"].astype(np.float64).reshape(-1, 3)
    is_quad = snap["poly_total"] == 4
    starts = snap["poly_start"][is_quad]
    Q = snap["loop_vertex"][starts[:, None] + np.arange(4)]
    return V, Q, int((~is_quad).sum()), len(snap["poly_total"])


def score(state, measured, samples):
    """The row of a finished job: its output read back from Blender and measured by our metrics."""
    import bpy
    obj = bpy.data.objects[measured["output"]]
    V, Q, others, faces = output_faces(obj)
    unchanged = obj == state["mesh"] and faces == len(state["F"]) and others == faces
    metrics = None
    if len(Q) and not unchanged:
        metrics = addon("engine").quad_mesh_metrics(state["V"], state["F"], V, Q, distance_samples=samples)
    row = dict(measured, quads=len(Q), other_faces=others, unchanged=unchanged, metrics=metrics,
               triangles=len(state["F"]), vertices_in=len(state["V"]))
    if unchanged:
        row["near_zero_edges"] = benchlib.near_zero_edges(state["V"], state["F"])
    row["result"] = bench_report.outcome(row)
    return row


def job_input(source):
    """``(V, F, bones)`` of a job's ``source``: ``{"mesh", "skeleton"}`` files or ``{"scale", "triangles"}``."""
    if "mesh" in source:
        return file_input(source["mesh"], source["skeleton"])
    return scaled_input(source["scale"], source["triangles"])


def run_job(spec, result_path):
    """The job process: one tool on one input (``spec`` as :func:`job` makes it), row to ``result_path``."""
    import addon_utils
    if addon_utils.enable(demo_blender.ADDON, default_set=False) is None:
        raise BenchError("the add-on is not installed in this Blender's user scripts")
    demo_blender.empty_scene()
    if spec["tool"] == OURS:
        def runner(state, target):
            return run_ours(state, target, job_arena=spec["job_arena"])
    else:
        runner = run_quadriflow
    benchlib.measure(lambda: scene_input(spec["name"], *job_input(spec["source"])),
                     lambda state: runner(state, spec["target"]),
                     lambda state, measured: score(state, measured, spec["samples"]), result_path)


def job(tool, name, source, target, samples, timeout, job_arena=True, repeats=1):
    """One job, ``repeats`` times, each in a background Blender of its own (this script with ``--job``);
    returns the row of the median run (:func:`median_row`)."""
    import bpy
    spec = {"tool": tool, "name": name, "source": source, "target": target, "samples": samples,
            "job_arena": job_arena}

    def command(result):
        return [bpy.app.binary_path, "-b", "--factory-startup", "--python", os.path.abspath(__file__), "--",
                "--job", json.dumps(spec), "--result", result]
    rows = []
    for _ in range(repeats):
        row = benchlib.run_isolated(command, timeout)
        row.update(model=name, tool=tool, target=target)
        if "result" not in row:
            row["result"] = "no: " + row.get("error", "no result")
        print(PREFIX + bench_report.row_line(row), flush=True)
        rows.append(row)
    return median_row(rows)


def median_row(rows):
    """Of the runs that succeeded (all runs if none did), the one with the median wall time (the lower
    middle of an even count), with every run's wall seconds under ``runs_wall_seconds``: one whole run's
    figures, so a row's stages, memory and quality belong together."""
    ok = [r for r in rows if r["result"] == "yes" and "wall_seconds" in r] or rows
    timed = sorted(ok, key=lambda r: r.get("wall_seconds", float("inf")))
    row = dict(timed[(len(timed) - 1) // 2])
    row["runs_wall_seconds"] = [r.get("wall_seconds") for r in rows]
    return row


# ----------------------------------------------------------------------------------------- the run

def environment():
    load = os.getloadavg()
    try:
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
    except OSError:
        commit = "?"
    import bpy
    return {"when": datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC"), "load": load,
            "commit": commit or "?", "blender": bpy.app.version_string, "cpus": os.cpu_count()}


def size_label(triangles):
    """10k, 100k, 1M."""
    return "%gM" % (triangles / 1e6) if triangles >= 1000000 else "%gk" % (triangles / 1e3)


def run(args):
    demo_blender.empty_scene()
    env = environment()
    env["command"] = " ".join(["scripts/bench.sh"] + args.argv)
    comparison = []
    for model in args.models:
        if not all(os.path.isfile(p) for p in model_files(model)):
            print(PREFIX + "%s: no mesh or skeleton fixture, skipped" % model, flush=True)
            continue
        for target in args.quads:
            for tool in (OURS, QUADRIFLOW):
                mesh, skeleton = model_files(model)
                comparison.append(job(tool, model, {"mesh": mesh, "skeleton": skeleton}, target, args.samples,
                                      args.timeout, not args.no_job_arena, args.repeats))
    scaling = [job(OURS, "%s %s" % (args.scaling_model, size_label(size)),
                   {"scale": args.scaling_model, "triangles": size}, SCALING_QUADS, args.samples, args.timeout,
                   not args.no_job_arena, args.repeats)
               for size in args.scaling_triangles]
    env["load_after"] = os.getloadavg()
    return bench_report.report(args, env, comparison, scaling)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    args = parse_args(argv)
    if args.job:
        run_job(json.loads(args.job), args.result)
        return 0
    if not args.no_install:
        if os.environ.get(demo_blender.SANDBOX_ENV) != "1" or not os.environ.get("BLENDER_USER_SCRIPTS"):
            return blender_script.rerun_in_sandbox(__file__, argv, "polypipe-bench-", demo_blender.SANDBOX_ENV)
        demo_blender.install_addon(os.path.abspath(args.zip))
    text = run(args)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        fh.write(text)
    print("wrote %s" % os.path.abspath(args.out), flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, (BenchError, demo_blender.DemoError), PREFIX)
