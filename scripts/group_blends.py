#!/usr/bin/env python3
"""Inverted quads in the half-way blends of a compatible group (issue #4: "the morph at 0.5 between two
models has no inverted quads").

Reads OUT/report.json and the quad meshes of `polypipe group ... --out OUT`, brings every model onto the
reference by its least-squares similarity (addon/morph.py `similarity`, as the add-on's morph object
does), and counts the quads of each pair's blend 0.5 (A + B) whose smallest scaled Jacobian is below 0
(metrics.h: corner turn about the quad's normal (p2 - p0) x (p3 - p1), degenerate quads not counted).
Each inverted quad is named by the reference skeleton's bone nearest its centre on the reference.

    python3 scripts/group_blends.py OUT --skeleton data/skeletons/humanoid/homer.json
"""

import argparse
import itertools
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "addon"))
import morph  # noqa: E402  (pure numpy, no bpy)


def read_obj(path):
    V, Q = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                V.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                Q.append([int(x.split("/")[0]) - 1 for x in line.split()[1:]])
    return np.array(V), np.array(Q)


def min_scaled_jacobian(V, Q):
    """Per quad, as metrics.h's quad_min_scaled_jacobian; NaN for a degenerate quad."""
    p = V[Q]  # (q, 4, 3)
    edge = np.roll(p, -1, axis=1) - p
    length = np.linalg.norm(edge, axis=2)
    n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    nn = np.linalg.norm(n, axis=1)
    degenerate = (length.min(axis=1) == 0) | (nn <= 1e-12 * length.max(axis=1) ** 2)
    n = n / np.where(nn > 0, nn, 1)[:, None]
    before = np.roll(edge, 1, axis=1)
    lb = np.roll(length, 1, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sj = np.einsum("qkc,qc->qk", np.cross(before, edge), n) / (length * lb)
    out = np.minimum(sj.min(axis=1), 1.0)
    out[degenerate] = np.nan
    return out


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
    a = ap.parse_args()
    report = json.load(open(os.path.join(a.out, "report.json")))
    models = report["models"]
    names = [m["model"] for m in models]
    reference = names.index(report.get("reference", names[0])) if isinstance(report.get("reference"), str) \
        else int(report.get("reference", 0))
    meshes = [read_obj(os.path.join(a.out, os.path.basename(m["quads_obj"]))) for m in models]
    basis, Q = meshes[reference]
    aligned = [morph.apply_matrix(morph.similarity(V, basis), V) if i != reference else V
               for i, (V, _) in enumerate(meshes)]
    bones = json.load(open(a.skeleton))["bones"] if a.skeleton else None
    centres = basis[Q].mean(axis=1)
    result = {"models": {}, "pairs": {}}

    def inverted(V):
        sj = min_scaled_jacobian(V, Q)
        bad = np.flatnonzero(sj < 0)
        where = [] if bones is None else list(nearest_bone(centres[bad], bones))
        return {"inverted": len(bad), "quads": bad.tolist(), "bones": where, "worst": float(np.nanmin(sj))}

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
