#!/usr/bin/env python3
"""Peak memory and time of the whole pipeline on a CGAL mesh subdivided to about a million triangles
(issue #5, robustness: no memory blow-up). A measurement, not a test: prints one table row per size.

    python3 scripts/large_mesh_memory.py [--mesh bunny00] [--levels 0 1 2] [--quads 10000]

Each level splits every triangle into four at its edge midpoints (the surface does not change, so the
mesh's skeleton fixture stays inside); CGAL's bunny00 (75,408 triangles) reaches 1,206,528 at level 2.
Runs ``build/native/cli/polypipe quad`` (BUILD_DIR to change) under ``/usr/bin/time -v`` and reads its
maximum resident set size.  Results: docs/robustness.md."""

import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

from benchlib import split_triangles

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_off(path):
    with open(path) as fh:
        rows = [ln.split("#", 1)[0].split() for ln in fh]
    rows = [r for r in rows if r]
    counts = rows[0][1:] if len(rows[0]) > 1 else rows[1]
    start = 1 if len(rows[0]) > 1 else 2
    nv, nf = int(counts[0]), int(counts[1])
    V = np.array(rows[start:start + nv], dtype=np.float64)[:, :3]
    F = np.array([r[1:4] for r in rows[start + nv:start + nv + nf]], dtype=np.int64)
    return V, F


def write_off(path, V, F):
    with open(path, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        np.savetxt(fh, V, fmt="%.9g")
        np.savetxt(fh, np.hstack([np.full((len(F), 1), 3), F]), fmt="%d")


def run(cli, mesh, skeleton, quads, out):
    cmd = ["/usr/bin/time", "-v", cli, "quad", "--mesh", mesh, "--skeleton", skeleton,
           "--quads", str(quads), "--no-metrics", "--out", out]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", proc.stderr)
    seconds = sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall.group(1).split(":")))) if wall else 0
    error = "" if proc.returncode == 0 else proc.stderr.strip().splitlines()[-1]
    return int(rss.group(1)) / 1024.0 if rss else float("nan"), seconds, error


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mesh", default="bunny00")
    ap.add_argument("--levels", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--quads", type=int, default=10000)
    args = ap.parse_args()
    cli = os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "native", "cli", "polypipe")
    skeleton = os.path.join(ROOT, "data", "skeletons", args.mesh + ".json")
    V, F = read_off(os.path.join(ROOT, "data", "meshes", args.mesh + ".off"))
    print("| mesh | triangles | peak RSS (MB) | wall (s) | MB per 1k triangles | result |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    with tempfile.TemporaryDirectory(prefix="polypipe-large-") as tmp:
        level = 0
        for target in sorted(args.levels):
            while level < target:
                V, F = split_triangles(V, F, 2)
                level += 1
            path = os.path.join(tmp, "%s_x%d.off" % (args.mesh, 4 ** level))
            write_off(path, V, F)
            rss, seconds, error = run(cli, path, skeleton, args.quads, tmp)
            print("| %s x%d | %d | %.0f | %.1f | %.2f | %s |" % (args.mesh, 4 ** level, len(F), rss, seconds,
                                                              rss / (len(F) / 1000.0), error or "ok"))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
