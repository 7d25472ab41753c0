#!/usr/bin/env python3
"""Inverted quads in the half-way blends of a compatible group (issue #4: "the morph at 0.5 between two
models has no inverted quads").

Reads OUT/report.json and the quad meshes of `polypipe group ... --out OUT`, brings every model onto the
reference by its least-squares similarity (addon/morph.py `similarity`, as the add-on's morph object
does), and counts the quads of each pair's blend 0.5 (A + B) whose smallest scaled Jacobian is below 0, by
the core's own measure (polypipe_native.quad_quality, metrics.h; a degenerate quad counts 0 there).
Each inverted quad is named by the reference skeleton's bone nearest its centre on the reference.

    python3 scripts/group_blends.py OUT --skeleton data/skeletons/humanoid/homer.json [--build build]
"""

import argparse
import itertools
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "addon"))
import morph  # noqa: E402  (pure numpy, no bpy)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures"))
from where_error import read_obj_quads  # noqa: E402


def nearest_bone(points, bones):
    """Name of the bone segment nearest each point."""
    best = np.full(len(points), np.inf)
    name = np.empty(len(points), dtype=object)
    for b in bones:
        h, t = np.array(b["head"]), np.array(b["tail"])
        d = t - h
        s = np.clip((points - h) @ d / max(d @ d, 1e-30), 0, 1)
        dist = np.linalg.norm(points - (h + s[:, None] * d), axis=1)
        closer = dist < best
        best[closer] = dist[closer]
        name[closer] = b["name"]
    return name


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="the --out directory of `polypipe group`")
    ap.add_argument("--skeleton", help="the reference's skeleton JSON, to name each inverted quad's bone")
    ap.add_argument("--json", action="store_true", help="print the counts as JSON")
    ap.add_argument("--build", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build"),
                    help="build directory with native/bindings/polypipe_native (default: build)")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "native", "bindings"))
    import polypipe_native as pp
    report = json.load(open(os.path.join(a.out, "report.json")))
    models = report["models"]
    names = [m["model"] for m in models]
    reference = names.index(report.get("reference", names[0])) if isinstance(report.get("reference"), str) \
        else int(report.get("reference", 0))
    meshes = [read_obj_quads(os.path.join(a.out, os.path.basename(m["quads_obj"]))) for m in models]
    basis, Q = meshes[reference]
    aligned = [morph.apply_matrix(morph.similarity(V, basis), V) if i != reference else V
               for i, (V, _) in enumerate(meshes)]
    bones = json.load(open(a.skeleton))["bones"] if a.skeleton else None
    centres = basis[Q].mean(axis=1)
    result = {"models": {}, "pairs": {}}

    def inverted(V):
        sj = np.asarray(pp.quad_quality(V, Q.astype(np.int32))["per_quad_scaled_jacobian"])
        bad = np.flatnonzero(sj < 0)
        where = [] if bones is None else list(nearest_bone(centres[bad], bones))
        return {"inverted": len(bad), "quads": bad.tolist(), "bones": where, "worst": float(sj.min())}

    for i, name in enumerate(names):
        result["models"][name] = inverted(meshes[i][0])
    for i, j in itertools.combinations(range(len(names)), 2):
        result["pairs"]["%s - %s" % (names[i], names[j])] = inverted(0.5 * (aligned[i] + aligned[j]))
    total = sum(p["inverted"] for p in result["pairs"].values())
    if a.json:
        print(json.dumps(result, indent=1))
        return
    for kind, entries in (("model", result["models"]), ("blend", result["pairs"])):
        for name, p in entries.items():
            extra = "  " + ", ".join("q%d %s" % qb for qb in zip(p["quads"], p["bones"])) if p["inverted"] else ""
            print("%s %-32s inverted %d  worst %.4f%s" % (kind, name, p["inverted"], p["worst"], extra))
    print("blends inverted in all: %d" % total)


if __name__ == "__main__":
    main()
