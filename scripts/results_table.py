#!/usr/bin/env python3
"""Runs the command-line pipeline on the CGAL models with skeleton fixtures and writes the per-model
figures of ../shared/metrics.md as a Markdown table.

    python3 scripts/results_table.py [--quads 8000] [--out docs/results.md] [--work out/results]
                                     [--build build] [model ...]

Needs the build (scripts/setup.sh; --build names another build folder). Models default to those listed in MODELS whose mesh and fixture exist.
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(ROOT, "build", "native", "cli", "polypipe")
MODELS = ["man", "armadillo", "bunny00", "eight", "elephant", "refined_elephant", "camel", "cow", "elk"]
# Settings an artist would change for a model, each run as an extra row beside the defaults: the camel's
# legs leave its boxes far off their faces' centres (docs/polypipe.md, *Box corners turned towards the legs*).
ARTIST_SETTINGS = {"camel": [["--hinge-corner-turn", "1.5"]]}


def run_model(model, quads, work, cli=CLI, flags=()):
    mesh = os.path.join(ROOT, "data", "meshes", model + ".off")
    skeleton = os.path.join(ROOT, "data", "skeletons", model + ".json")
    if not (os.path.exists(mesh) and os.path.exists(skeleton)):
        return None, "no mesh or fixture"
    out = os.path.join(work, "_".join([model] + [f.lstrip("-") for f in flags]))
    start = time.time()
    proc = subprocess.run([cli, "quad", "--mesh", mesh, "--skeleton", skeleton, "--quads", str(quads),
                           "--out", out] + list(flags), capture_output=True, text=True)
    wall = time.time() - start
    if proc.returncode != 0:
        return None, proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)["models"][0]
    report["wall_seconds"] = wall
    return report, None


def topology_problems(m):
    """What keeps a quad mesh with metrics ``m`` (a report's ``metrics``) from being a closed, manifold,
    oriented surface of one piece with the input's genus: a list of short texts."""
    v = m["validity"]
    problems = ["not " + k for k in ("closed", "manifold", "oriented") if not v[k]]
    if v["components"] != 1:
        problems.append("%d components" % v["components"])
    if v["genus"] != v["expected_genus"]:
        problems.append("genus %d" % v["genus"])
    return problems


def validity(m):
    problems = topology_problems(m)
    if m["quads"]["inverted_quads"]:
        problems.append("inverted quads")
    if m["quads"]["turned_over_quads"]:
        problems.append("turned-over quads")
    return "yes" if not problems else "no: " + ", ".join(problems)


def split_stretch(s):
    """A stretch figure as "L2n (within patches x patch areas)", its exact split (docs/metrics.md)."""
    return "%.3f (%.3f x %.3f)" % (s["l2_normalized"], s["within_patches"], s["patch_areas"])


def row(model, r):
    m = r["metrics"]
    t = r["timings_seconds"]
    pipeline = sum(v for k, v in t.items() if k != "metrics")
    return ("| %s | %d | %d | %d | %s | %s | %s | %.2f%% | %.3f%% | %d | %d | %.2f | %.2f | %d | %.2f |" % (
        model, r["mesh_genus"], r["polypipe"]["quads"], r["quad_mesh"]["quads"],
        validity(m),
        split_stretch(m["parameterization_stretch"]), split_stretch(m["quad_mesh_stretch"]),
        100 * m["distance"]["hausdorff_relative"], 100 * m["distance"]["rms_relative"],
        m["quads"]["inverted_quads"], m["quads"]["turned_over_quads"], m["quads"]["mean_angle_deviation_degrees"],
        m["quads"]["min_scaled_jacobian"], m["quads"]["irregular_vertices"], pipeline))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quads", type=int, default=8000)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "results.md"))
    ap.add_argument("--work", default=os.path.join(ROOT, "out", "results"))
    ap.add_argument("--build", help="build folder holding native/cli/polypipe (default: build)")
    ap.add_argument("models", nargs="*")
    args = ap.parse_args()
    default_out = os.path.abspath(args.out) == os.path.join(ROOT, "docs", "results.md")
    command = "python3 scripts/results_table.py --quads %d%s" % (
        args.quads, "" if default_out else " --out " + os.path.relpath(args.out, ROOT))
    lines = ["# Results on the CGAL data set", "",
             "Produced by `%s` (target %d quads per model); "
             "definitions in [metrics.md](metrics.md). Stretch is the normalized L2 stretch (1 is ideal), "
             "with its exact split into the part within patches (quads) and the part from their unequal areas "
             "in brackets (L2n = within x areas); "
             "distances are fractions of the input's bounding-box diagonal; time is the pipeline's wall time "
             "without the metrics, on this project's 2-core machine. A row naming a flag is the model again with "
             "a setting its artist would change (ARTIST_SETTINGS in the script, reasons in polypipe.md)." % (command, args.quads), "",
             "| model | genus | poly-pipe quads | output quads | valid | param. stretch | quad-mesh stretch "
             "| Hausdorff | RMS | inverted quads | turned-over quads | mean abs(angle-90) | min scaled Jacobian | irregular vertices "
             "| time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    failures = []
    cli = os.path.join(args.build, "native", "cli", "polypipe") if args.build else CLI
    for model in args.models or MODELS:
        for flags in [[]] + ARTIST_SETTINGS.get(model, []):
            name = " ".join([model] + ["`%s`" % " ".join(flags)] * bool(flags))
            report, error = run_model(model, args.quads, args.work, cli, flags)
            if report:
                lines.append(row(name, report))
                print(lines[-1])
            else:
                failures.append("- %s: %s" % (name, error))
                print("%s: %s" % (name, error), file=sys.stderr)
    if failures:
        lines += ["", "Not run or failed:", ""] + failures
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", args.out)


if __name__ == "__main__":
    main()
