"""The rows of scripts/bench_quadriflow.py as the Markdown report (no ``bpy``): the side-by-side table,
speed ratios, our per-stage seconds, scaling with growth exponents, and issue #5's targets.

A row is a dict: ``model``, ``tool``, ``target``, ``result`` ("yes" or "no: ..."), ``quads``,
``wall_seconds``, ``cpu_seconds``, ``minor_faults``, ``peak_mb``, ``before_mb``, ``metrics`` (the core's figures, or None),
``stages`` (ours: seconds per stage), ``triangles``, ``vertices_in``; ``error`` when the job failed.
"""

import statistics

from benchlib import fmt, growth_exponent, markdown_table
from results_table import split_stretch, topology_problems

OURS, QUADRIFLOW = "PolyPipe", "QuadriFlow"
# Issue #5's targets.
FAST_VERTICES = (35000, 45000)    # "40k vertices" (bunny00 37,706; refined_elephant 44,460) ...
FAST_QUADS, FAST_SECONDS = 10000, 1.0   # ... to 10k quads in under a second
SPEEDUP = 10.0
LARGE_TRIANGLES, LARGE_SECONDS, LARGE_MB = 900000, 30.0, 2048.0
# Our stages in pipeline order; stages the core reports that are not listed go before the write-back.
STAGES = ("read from Blender", "validate", "skeleton", "surface_index", "polypipe", "projection", "partition",
          "parameterize", "resample", "fair")
WRITE_BACK = "write-back"


def outcome(row):
    """"yes" when the tool gave a closed, manifold, oriented quad-only mesh of one piece with the input's
    genus (inverted quads are a quality figure, reported apart), else "no: " and what is wrong."""
    if row.get("unchanged"):
        why = [row["error"]] if row.get("error") else []
        if row.get("near_zero_edges"):
            why.append("the input has %d edges within 1e-4 in every coordinate" % row["near_zero_edges"])
        return "no: mesh left unchanged" + (" (%s)" % "; ".join(why) if why else "")
    problems = [row["error"]] if row.get("error") else []
    if row.get("other_faces"):
        problems.append("%d non-quad faces (not measured)" % row["other_faces"])
    if row.get("metrics"):
        problems += topology_problems(row["metrics"])
    elif not row.get("quads"):
        problems.append("no quads")
    return "yes" if not problems else "no: " + ", ".join(problems)


def figures(row):
    """Hausdorff, RMS (fractions of the diagonal), stretch, irregular and inverted counts, or Nones."""
    m = row.get("metrics")
    if not m:
        return {}
    return {"stretch": split_stretch(m["quad_mesh_stretch"]),
            "hausdorff": m["distance"]["hausdorff_relative"], "rms": m["distance"]["rms_relative"],
            "irregular": m["quads"]["irregular_vertices"], "inverted": m["quads"]["inverted_quads"],
            "turned_over": m["quads"].get("turned_over_quads")}


def row_line(row):
    """One line of progress for the log."""
    return "%s %s %s: %s quads, %s s wall, %s s CPU, %s page faults, peak %s MB, %s" % (
        row["model"], row["tool"], row["target"], row.get("quads", "-"), fmt(row.get("wall_seconds"), "%.2f"),
        fmt(row.get("cpu_seconds"), "%.2f"), fmt(row.get("minor_faults"), "%d"), fmt(row.get("peak_mb"), "%.0f"),
        row.get("result", "?"))


def _percent(value):
    return fmt(value if value is None else 100.0 * value, "%.3f%%")


def comparison_table(rows):
    header = ["model", "tool", "target", "succeeded", "quads out", "wall (s)", "CPU (s)", "peak RSS (MB)",
              "RSS before (MB)", "quad L2 stretch", "Hausdorff", "RMS", "irregular vertices", "inverted quads",
              "turned-over quads"]
    body = []
    for r in rows:
        f = figures(r)
        body.append([r["model"], r["tool"], r["target"], r["result"], r.get("quads", "-"),
                     fmt(r.get("wall_seconds"), "%.2f"), fmt(r.get("cpu_seconds"), "%.2f"),
                     fmt(r.get("peak_mb"), "%.0f"), fmt(r.get("before_mb"), "%.0f"), f.get("stretch", "-"),
                     _percent(f.get("hausdorff")), _percent(f.get("rms")), fmt(f.get("irregular"), "%d"),
                     fmt(f.get("inverted"), "%d"), fmt(f.get("turned_over"), "%d")])
    return markdown_table(header, body)


def pairs(rows):
    """``[(ours, quadriflow)]`` rows of one model and target where both tools made quads (a mesh
    QuadriFlow refused in a few milliseconds says nothing of its speed)."""
    by_key = {(r["model"], r["target"], r["tool"]): r for r in rows}
    out = []
    for r in rows:
        other = by_key.get((r["model"], r["target"], QUADRIFLOW))
        if r["tool"] == OURS and other and r.get("quads") and other.get("quads"):
            out.append((r, other))
    return out


def speed_table(rows):
    header = ["model", "target", "PolyPipe wall (s)", "QuadriFlow wall (s)", "QuadriFlow / PolyPipe (wall)",
              "PolyPipe CPU (s)", "QuadriFlow CPU (s)", "QuadriFlow / PolyPipe (CPU)"]
    body = [[a["model"], a["target"], "%.2f" % a["wall_seconds"], "%.2f" % b["wall_seconds"],
             "%.1fx" % (b["wall_seconds"] / a["wall_seconds"]), "%.2f" % a["cpu_seconds"],
             "%.2f" % b["cpu_seconds"], "%.1fx" % (b["cpu_seconds"] / a["cpu_seconds"])]
            for a, b in pairs(rows)]
    return markdown_table(header, body)


def stage_names(rows):
    seen = [s for r in rows for s in r.get("stages", {})]
    extra = [s for s in dict.fromkeys(seen) if s not in STAGES and s != WRITE_BACK]
    return [s for s in STAGES if s in seen] + extra + ([WRITE_BACK] if WRITE_BACK in seen else [])


def stage_table(rows):
    rows = [r for r in rows if r.get("stages")]
    names = stage_names(rows)
    header = ["model", "triangles", "target", "quads out"] + names + ["wall (s)"]
    body = [[r["model"], r["triangles"], r["target"], r["quads"]] + ["%.3f" % r["stages"].get(s, 0.0) for s in names]
            + ["%.3f" % r["wall_seconds"]] for r in rows]
    return markdown_table(header, body)


def scaling_table(rows):
    header = ["input", "triangles", "vertices", "succeeded", "quads out", "wall (s)", "CPU (s)", "peak RSS (MB)",
              "RSS before (MB)", "peak - before (MB)"]
    body = [[r["model"], r.get("triangles", "-"), r.get("vertices_in", "-"), r["result"], r.get("quads", "-"),
             fmt(r.get("wall_seconds"), "%.2f"), fmt(r.get("cpu_seconds"), "%.2f"), fmt(r.get("peak_mb"), "%.0f"),
             fmt(r.get("before_mb"), "%.0f"),
             fmt(r["peak_mb"] - r["before_mb"] if "peak_mb" in r else None, "%.0f")] for r in rows]
    return markdown_table(header, body)


def exponents(rows):
    """Growth exponents (log-log slopes against triangles) of wall, CPU and peak minus before, or None
    with fewer than two sizes."""
    rows = [r for r in rows if r.get("wall_seconds") and "peak_mb" in r]
    if len(rows) < 2:
        return None
    n = [r["triangles"] for r in rows]
    return {"wall": growth_exponent(n, [r["wall_seconds"] for r in rows]),
            "cpu": growth_exponent(n, [r["cpu_seconds"] for r in rows]),
            "memory": growth_exponent(n, [max(r["peak_mb"] - r["before_mb"], 1e-3) for r in rows])}


def targets(comparison, scaling):
    """``[(target, measured, met)]`` for issue #5's three targets (met: "yes", "no" or "not measured")."""
    lo, hi = FAST_VERTICES
    fast = [r for r in comparison if r["tool"] == OURS and r["target"] == FAST_QUADS
            and lo <= r.get("vertices_in", 0) <= hi and r.get("wall_seconds")]
    out = []
    if fast:
        out.append(("%d-%dk input vertices -> %d quads in under %g s" % (lo // 1000, hi // 1000, FAST_QUADS,
                                                                      FAST_SECONDS),
                    ", ".join("%s (%d vertices) %.2f s" % (r["model"], r["vertices_in"], r["wall_seconds"])
                              for r in fast),
                    "yes" if all(r["wall_seconds"] < FAST_SECONDS for r in fast) else "no"))
    else:
        out.append(("40k vertices -> 10k quads in under 1 s", "no such run", "not measured"))
    # The issue's sentence ties the 10x to the 40k -> 10k case ("... in under 1 s ..., at least 10 times
    # faster than QuadriFlow in the same run"); the ratio over every pair of runs is shown beside it.
    fast_pairs = [(a, b) for a, b in pairs(comparison)
                  if a["target"] == FAST_QUADS and lo <= a.get("vertices_in", 0) <= hi]
    if fast_pairs:
        out.append(("%d-%dk input vertices -> %d quads at least %gx faster than QuadriFlow (wall, same run)"
                    % (lo // 1000, hi // 1000, FAST_QUADS, SPEEDUP),
                    ", ".join("%s %.1fx" % (a["model"], b["wall_seconds"] / a["wall_seconds"]) for a, b in fast_pairs),
                    "yes" if all(b["wall_seconds"] >= SPEEDUP * a["wall_seconds"] for a, b in fast_pairs) else "no"))
    else:
        out.append(("40k vertices -> 10k quads at least 10x faster than QuadriFlow", "no pair of runs",
                    "not measured"))
    ratios = [b["wall_seconds"] / a["wall_seconds"] for a, b in pairs(comparison)]
    if ratios:
        out.append(("(for information) %gx faster than QuadriFlow in every run where both made quads" % SPEEDUP,
                    "QuadriFlow / PolyPipe: min %.1fx, median %.1fx, max %.1fx over %d runs"
                    % (min(ratios), statistics.median(ratios), max(ratios), len(ratios)),
                    "yes" if min(ratios) >= SPEEDUP else
                    "no (%d of %d runs)" % (sum(x >= SPEEDUP for x in ratios), len(ratios))))
    large = [r for r in scaling if r.get("triangles", 0) >= LARGE_TRIANGLES and r.get("wall_seconds")]
    if large:
        r = large[-1]
        out.append(("%s triangles in under %g s and %g GB" % (format(r["triangles"], ","), LARGE_SECONDS,
                                                           LARGE_MB / 1024),
                    "%.1f s, peak RSS %.0f MB (%.0f MB of it before the work)" % (r["wall_seconds"], r["peak_mb"],
                                                                               r["before_mb"]),
                    "yes" if r["wall_seconds"] < LARGE_SECONDS and r["peak_mb"] < LARGE_MB else "no"))
    else:
        out.append(("1M triangles in under 30 s and 2 GB", "no such run", "not measured"))
    return out


HOW = """\
Each job runs in a background Blender of its own, started by the one Blender session
(`scripts/benchlib.py`; a fork would inherit the session's thread pools without their threads), so every
job starts from the same state and one job's memory cannot be counted against another's. The job's
process first builds its input (the mesh as a Blender object, with its
armature; not timed), resets its resident-set high-water mark (`/proc/self/clear_refs`), runs the timed
work and reads `VmHWM` from `/proc/self/status`: **peak RSS** is the largest resident set of the process
during the work, Blender and the input mesh included; **RSS before** is its `VmRSS` just before the work
(what Blender and the input already held), so peak minus before is what the work added. **CPU** is the
process's user plus system seconds over the work (all threads); on a shared machine it says more than the
wall time.

*PolyPipe* is timed as the add-on's Quadrangulate operator runs in a background Blender, with the panel's
defaults except the target quads and metrics off: reading mesh and armature from Blender
(`operators.read_targets`), the core (`engine.quadrangulate`; its per-stage seconds are the core's
`timings_seconds`), writing the `<mesh>.quads` object (`operators.quads_to_object`). *QuadriFlow* is
`bpy.ops.object.quadriflow_remesh(mode='FACES', target_faces=N)` with its other options at their
defaults, on the same object; N is the same number as our target quads. After the timed work, each
tool's output is read back from its Blender object and measured by the same core code against the input
file (`engine.quad_mesh_metrics`: `docs/metrics.md`); **succeeded** means a closed, manifold, oriented,
quad-only mesh of one piece with the input's genus (inverted quads are counted apart), otherwise it says
what is wrong: a mesh QuadriFlow left unchanged, non-quad faces (not measured), holes, extra components,
another genus. Before remeshing, Blender's QuadriFlow checks that the mesh is manifold and consistently
oriented, and also counts an edge whose ends are within 1e-4 in every coordinate as zero length (an
absolute tolerance, whatever the model's size); such a mesh it leaves unchanged with a warning, which
the row quotes together with the number of those edges. Hausdorff and RMS are fractions of the input's bounding-box diagonal (shown in %), the
stretch is the normalized quad-mesh L2 stretch (1 is ideal)."""


def repeats_note(repeats):
    """What a row is when each job ran several times (bench_quadriflow.median_row)."""
    if repeats <= 1:
        return ""
    return (" Each job ran %d times, each in a fresh background Blender; a row is the whole run with the "
            "median wall time." % repeats)


def report(args, env, comparison, scaling):
    """The whole Markdown report."""
    lines = ["# PolyPipe and Blender's QuadriFlow side by side", "",
             "Produced by `%s` on %s (commit %s, Blender %s), in one background Blender session. The machine "
             "has %d cores and is **shared with other sessions** working at the same time: load average "
             "(1, 5, 15 min, as `uptime` shows it) %.2f %.2f %.2f before and %.2f %.2f %.2f after the run. Compare rows of this table, "
             "not tables of different runs; the CPU seconds are less sensitive to the load than the wall "
             "seconds. %d distance samples per surface.%s" % (
                 env["command"], env["when"], env["commit"], env["blender"], env["cpus"], *env["load"],
                 *env["load_after"], args.samples, repeats_note(args.repeats)), ""]
    lines += ["## Targets (issue #5)", ""]
    lines += markdown_table(["target", "measured", "met"], [list(t) for t in targets(comparison, scaling)])
    lines += ["", "## How it is measured", "", HOW, ""]
    lines += ["## Side by side", ""] + comparison_table(comparison) + [""]
    lines += ["## Speed", ""] + speed_table(comparison) + [""]
    lines += ["## PolyPipe per stage (seconds)", "",
              "`read from Blender` and `write-back` are the add-on's bridge between Blender and the core; the "
              "others are the core's stages (docs/quadrangulation.md, speed).", ""] + stage_table(comparison) + [""]
    if scaling:
        lines += ["## Scaling", "",
                  "%s decimated by Blender's Decimate modifier (collapse) to about 10,000 triangles, then every "
                  "triangle split into n x n on its own plane: one surface at every size, the skeleton fixture "
                  "inside it. PolyPipe at %d quads." % (args.scaling_model, scaling[0]["target"]), ""]
        lines += scaling_table(scaling) + [""]
        e = exponents(scaling)
        if e:
            lines += ["Growth exponents (least-squares slope of log value against log triangles): wall time "
                      "n^%.2f, CPU time n^%.2f, memory the work added (peak - before) n^%.2f." % (
                          e["wall"], e["cpu"], e["memory"]), ""]
        lines += stage_table(scaling)
    return "\n".join(lines) + "\n"
