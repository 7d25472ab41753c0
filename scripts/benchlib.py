"""Pure helpers of the QuadriFlow benchmark (scripts/bench_quadriflow.py), no ``bpy``: running a job in a
process of its own with its peak memory, splitting triangles to make large meshes of the same surface, the
log-log growth fit and the Markdown tables.

Peak memory: every job runs in a process of its own (a background Blender started by the benchmark's
session: a fork would inherit the session's thread pools without their threads), so no job inherits
another's garbage or allocator state.  The job's process prepares its input (untimed), returns the memory
its allocator kept from that to the system, resets its high-water mark (``/proc/self/clear_refs``, "5"),
runs the timed work and then reads ``VmHWM`` from ``/proc/self/status``: the largest resident set the
process had during the work, Blender itself and the input included.  ``VmRSS`` just before the work is
reported beside it; their difference is what the work added.  The process also reports the CPU seconds
(user + system, all threads) of the work, which on a shared machine say more than wall seconds do, and
its minor page faults, which the load does not move at all.
"""

import contextlib
import ctypes
import gc
import json
import math
import os
import resource
import signal
import subprocess
import sys
import tempfile
import traceback

import numpy as np


# ------------------------------------------------------------------------------------------- memory

def status_kb(field):
    """A ``kB`` field of /proc/self/status (``VmRSS``, ``VmHWM``) in kB."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise KeyError(field)


def cpu_seconds():
    """User plus system CPU seconds of this process so far, all its threads together."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def minor_faults():
    """Minor page faults of this process so far (a first touch of a page, 4 kB or huge), all threads."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def release_free_memory():
    """Hand memory the allocator keeps after ``free`` back to the system, so that the resident set is
    the live data: Blender links jemalloc, which keeps freed pages for seconds (its arenas are purged
    through ``mallctl``); under glibc's allocator ``malloc_trim`` does it."""
    gc.collect()
    process = ctypes.CDLL(None)
    if hasattr(process, "mallctl"):
        process.mallctl(b"arena.4096.purge", None, None, None, ctypes.c_size_t(0))   # 4096: all arenas
    elif hasattr(process, "malloc_trim"):
        process.malloc_trim(ctypes.c_size_t(0))


def reset_peak():
    """Make VmHWM start again from the current resident set (Linux >= 4.0)."""
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")


# ---------------------------------------------------------------------------------- isolated jobs

def measure(setup, work, finish, result_path):
    """The job process's side of :func:`run_isolated`: ``state = setup()`` (not measured), then
    ``work(state)`` with its peak memory, CPU seconds and page faults, then ``finish(state, measured)`` (a
    dict; not measured either, it may compute metrics); writes that dict with ``peak_mb``, ``before_mb``,
    ``cpu_seconds`` and ``minor_faults`` as JSON to ``result_path``; a failure is written as ``{"error": ...}``."""
    try:
        state = setup()
        release_free_memory()
        reset_peak()
        before = status_kb("VmRSS")
        cpu, faults = cpu_seconds(), minor_faults()
        measured = work(state)
        cpu, faults = cpu_seconds() - cpu, minor_faults() - faults
        peak = status_kb("VmHWM")
        row = finish(state, measured)
        row.update(peak_mb=peak / 1024.0, before_mb=before / 1024.0, cpu_seconds=cpu, minor_faults=faults)
    except Exception as exc:  # noqa: BLE001 - a failed run is a row of the table, not the end of the run
        traceback.print_exc()
        text = str(exc).strip()
        row = {"error": "%s: %s" % (type(exc).__name__, text.splitlines()[0]) if text else type(exc).__name__}
    with open(result_path, "w") as fh:
        json.dump(row, fh)


def run_isolated(command, timeout=1800):
    """Run one job in its own process, ``command(result_path)`` (a program that ends by calling
    :func:`measure` with that path), and return its row.  A process that crashes, exceeds ``timeout``
    seconds or writes no row gives ``{"error": ...}`` (and its output's last lines are printed)."""
    with tempfile.TemporaryDirectory(prefix="polypipe-bench-") as tmp:
        result = os.path.join(tmp, "row.json")
        try:
            proc = subprocess.run(command(result), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"error": "timed out after %d s" % timeout}
        if os.path.isfile(result):
            with open(result) as fh:
                return json.load(fh)
    print("\n".join(proc.stdout.splitlines()[-20:]), flush=True)
    if proc.returncode < 0:
        return {"error": "crashed (%s)" % signal.Signals(-proc.returncode).name}
    return {"error": "the job's process ended with code %d and no result" % proc.returncode}


@contextlib.contextmanager
def captured_output(sink):
    """Collect what the block writes to file descriptors 1 and 2, C code's output included (Blender
    prints an operator's warnings there, and QuadriFlow says only so why it left a mesh alone), into the
    list ``sink``; it is written out again afterwards, so the log keeps it."""
    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            libc.fflush(None)                     # C stdio buffers, before the descriptors change back
            for fd, copy in ((1, saved[0]), (2, saved[1])):
                os.dup2(copy, fd)
                os.close(copy)
            tmp.seek(0)
            sink.append(tmp.read().decode(errors="replace"))
    sys.stdout.write(sink[-1])
    sys.stdout.flush()


# ---------------------------------------------------------------------------------- larger meshes

def _grid(n):
    """Barycentric grid of a triangle split n times along each edge: points (i, j) (weights of corners 1
    and 2 are i/n and j/n) and the n^2 small triangles as index triples into that point list."""
    points = [(i, j) for j in range(n + 1) for i in range(n + 1 - j)]
    index = {p: k for k, p in enumerate(points)}
    tris = []
    for j in range(n):
        for i in range(n - j):
            tris.append((index[(i, j)], index[(i + 1, j)], index[(i, j + 1)]))
            if i + j + 1 < n:
                tris.append((index[(i + 1, j)], index[(i + 1, j + 1)], index[(i, j + 1)]))
    return points, np.array(tris, dtype=np.int64)


def split_triangles(V, F, n):
    """Every triangle into n^2 of the same shape (each edge into n); shared points are welded.  The new
    points lie on the old triangles, so the surface, and any skeleton inside it, stay as they were.
    n = 2 is the usual midpoint split."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if n == 1:
        return V.copy(), F.copy()
    corner_pairs = ((0, 1), (1, 2), (2, 0))
    edges = np.sort(np.concatenate([F[:, list(p)] for p in corner_pairs]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    edge_of = inverse.reshape(3, -1).T                      # (face, corner pair) -> edge
    inner = (n - 1) * (n - 2) // 2                          # points inside one triangle
    edge_base = len(V)
    face_base = edge_base + len(unique) * (n - 1)
    points, tris = _grid(n)
    ids = np.empty((len(F), len(points)), dtype=np.int64)
    positions = np.empty((face_base + len(F) * inner, 3))
    positions[:len(V)] = V
    k_inner = 0
    for k, (i, j) in enumerate(points):
        w = np.array([n - i - j, i, j])                     # integer weights of corners 0, 1, 2
        nonzero = np.flatnonzero(w)
        if len(nonzero) == 1:                               # a corner of the old triangle
            ids[:, k] = F[:, nonzero[0]]
            continue
        if len(nonzero) == 2:                               # on an old edge: count from its lower vertex
            u, v = nonzero
            pair = corner_pairs.index((u, v)) if (u, v) in corner_pairs else corner_pairs.index((v, u))
            lower_is_u = F[:, u] < F[:, v]
            t = np.where(lower_is_u, w[v], w[u])             # steps from the lower-index vertex
            ids[:, k] = edge_base + edge_of[:, pair] * (n - 1) + (t - 1)
        else:                                               # inside the old triangle
            ids[:, k] = face_base + np.arange(len(F)) * inner + k_inner
            k_inner += 1
        positions[ids[:, k]] = (w[0] * V[F[:, 0]] + w[1] * V[F[:, 1]] + w[2] * V[F[:, 2]]) / n
    return positions, ids[:, tris].reshape(-1, 3)


def near_zero_edges(V, F, tolerance=1e-4):
    """Edges of the triangles F whose two ends are within ``tolerance`` in every coordinate.  Blender's
    QuadriFlow refuses a mesh with such an edge (it takes it for one of zero length, whatever the mesh's
    size) with its "needs to be manifold" warning; counting them says why a manifold mesh was refused."""
    F = np.asarray(F, dtype=np.int64)
    edges = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    V = np.asarray(V, dtype=np.float32)                  # as Blender holds them
    return int((np.abs(V[edges[:, 0]] - V[edges[:, 1]]) <= tolerance).all(axis=1).sum())


def split_factor_for(triangles, target):
    """The n whose 1-to-n^2 split of ``triangles`` comes closest to ``target`` triangles (at least 1)."""
    return max(1, int(round(math.sqrt(target / float(triangles)))))


# ------------------------------------------------------------------------------------------ growth

def growth_exponent(sizes, values):
    """Slope of log(value) against log(size), least squares: value ~ size^slope."""
    x = np.log(np.asarray(sizes, dtype=np.float64))
    y = np.log(np.asarray(values, dtype=np.float64))
    return float(np.polyfit(x, y, 1)[0])


# ------------------------------------------------------------------------------------------ tables

def markdown_table(header, rows):
    """Lines of a Markdown table; numbers right-aligned."""
    def numeric(cell):                 # "-" stands for a number that is missing
        try:
            return str(cell) == "-" or float(str(cell).rstrip("%x")) is not None
        except ValueError:
            return False
    align = ["---:" if rows and all(numeric(r[c]) for r in rows) else "---" for c in range(len(header))]
    return ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"] + \
        ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]


def fmt(value, spec, missing="-"):
    """``spec % value``, or ``missing`` when there is no value."""
    return missing if value is None or (isinstance(value, float) and math.isnan(value)) else spec % value
