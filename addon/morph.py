"""The keyframes of a morph sequence through the models of a compatible group (pure logic, no bpy).

A morph object has the reference's quad mesh as its basis and one relative shape key per other model.
Visiting the models in order over a frame range, each model in turn has its key at 1 and all others at
0; with linear interpolation between these keyframes the mesh at a fraction t between models A and B is
exactly (1 - t) A + t B, since basis + sum_k w_k (X_k - basis) with w_A = 1 - t, w_B = t and the rest 0.
"""

import numpy as np

__all__ = ["similarity", "apply_matrix", "sequence_frames", "sequence_keyframes"]


def similarity(source, target):
    """The 4x4 similarity (uniform scale, rotation, translation) that best maps the points ``source`` onto
    the corresponding points ``target`` (both (n, 3)) in the least-squares sense (Umeyama 1991).

    Models of a group lie in their own files' frames, sizes and orientations; a morph between them is
    only a blend of shapes once each is brought onto the reference this way (vertex i corresponds on
    every quad mesh, so the fit needs no search)."""
    X = np.asarray(source, dtype=np.float64)
    Y = np.asarray(target, dtype=np.float64)
    mx, my = X.mean(axis=0), Y.mean(axis=0)
    Xc, Yc = X - mx, Y - my
    U, S, Vt = np.linalg.svd(Yc.T @ Xc / len(X))
    D = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        D[2, 2] = -1.0          # a rotation, not a reflection
    R = U @ D @ Vt
    var = float((Xc ** 2).sum()) / len(X)
    scale = float(np.trace(np.diag(S) @ D)) / var if var > 0 else 1.0
    M = np.eye(4)
    M[:3, :3] = scale * R
    M[:3, 3] = my - scale * R @ mx
    return M


def apply_matrix(M, points):
    """``points`` (n, 3) transformed by the 4x4 matrix ``M``."""
    P = np.asarray(points, dtype=np.float64)
    return P @ M[:3, :3].T + M[:3, 3]


def sequence_frames(count, frame_start, frame_end):
    """Frames at which each of ``count`` models is shown fully, evenly from ``frame_start`` to
    ``frame_end`` (floats; one model: ``frame_start``)."""
    if count < 1:
        raise ValueError("a morph sequence needs at least one model")
    if frame_end <= frame_start and count > 1:
        raise ValueError("the morph sequence's end frame (%g) must come after its start frame (%g)"
                         % (frame_end, frame_start))
    if count == 1:
        return [float(frame_start)]
    step = (float(frame_end) - float(frame_start)) / (count - 1)
    return [float(frame_start) + i * step for i in range(count)]


def sequence_keyframes(visits, frame_start, frame_end):
    """``{key: [(frame, value), ...]}`` for a sequence showing the models ``visits`` in order.

    ``visits`` lists each model's shape-key name, ``None`` for the basis (the reference).  Every key
    gets a keyframe at every model's frame: 1 where it is that model, 0 elsewhere."""
    frames = sequence_frames(len(visits), frame_start, frame_end)
    keys = [k for k in dict.fromkeys(visits) if k is not None]
    return {k: [(f, 1.0 if v == k else 0.0) for f, v in zip(frames, visits)] for k in keys}
