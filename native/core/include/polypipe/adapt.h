// Segment counts that follow the error. The first sampling takes its chord
// counts from surface widths alone (resample.h), which cannot see where a
// grid of that density misses the surface: a tail no bone reaches, covered by
// a few long strips, or fingers under one leaf cap. These functions measure,
// per poly-pipe quad, how far the sampled quads miss the input, and raise the
// widths of the chords that missed, so a second sampling from the same
// parameterization puts more segments there (and, at the same target, fewer
// elsewhere).
#pragma once

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/resample.h"
#include "polypipe/surface.h"

namespace polypipe {

struct AdaptOptions {
  // Sample once more from counts raised where the first sampling's quads
  // missed, and keep the better of the two (pipeline.h); off: one sampling
  // from surface widths only (CLI --no-adapt, add-on adapt_counts).
  bool enabled = true;
  // For a single model as well (quadrangulate(); CLI --adapt). Off: single
  // models meet issue #3's bounds with one sampling (docs/results.md), and the
  // second costs about 0.7 s on bunny00 at 10,000 quads (1.0 -> 1.7 s), against
  // issue #5's 1 s target; a group needs it for its bounds (docs/fixtures.md).
  bool single_models = false;
  // Samplings in all, the first included: each after the first takes its
  // counts from the misses of the one before, and the best is kept (fewest
  // models missing by more than miss_bound and, while some do, the smallest
  // worst miss; then fewest quads inverted in the models and a group's
  // half-way blends; then fewest models over rms_bound and, while some are,
  // the smallest largest RMS; then none turned over, then the smallest worst
  // miss).
  // With 2 the humanoid five from float32 coordinates at 8000 quads kept 1
  // inverted quad in makehuman and in the man (docs/fixtures.md).
  int samplings = 3;
  // Issue #4's Hausdorff and RMS bounds, as fractions of the bounding-box
  // diagonal, for a model's worst miss (patch_misses) and its RMS distance
  // (metrics.h, measured as its metrics are).
  double miss_bound = 0.01;
  double rms_bound = 0.001;
  // A chord missed the surface where a patch it crosses misses by more than
  // this fraction of the input's bounding-box diagonal (below the 1 %
  // Hausdorff bound, so a chord near it is given samples too).
  double miss_distance = 0.007;
  // A missed chord gets at most this many times its first count (and no more
  // than its miss / miss_distance times).
  double max_boost = 2.0;
  // Quads the raised chords may add, as a fraction of the first sampling's,
  // before the others give them back (0.15 and 0.2 each left a half-way
  // blend of the humanoid five with an inverted quad, docs/fixtures.md).
  double budget = 0.18;
  // Only chords whose miss, grown by a segment fewer, stays below this
  // fraction of miss_distance give segments back.
  double lower_below = 0.9;
};

// Per poly-pipe quad (#P by 2), how far the output quads in it miss the
// input along its u chord (sides 0/2, column 0) and its v chord (sides 1/3,
// column 1), as fractions of the input's bounding-box diagonal. A quad
// misses by the farthest of the input vertices nearest to it and of its own
// points (split along the shorter diagonal, as the metrics do: per triangle
// its centroid, edge midpoints and the points halfway to its corners) from
// the input; each direction is charged that miss times the quad's edge
// length along it over its longer one, so the coarser direction, whose
// samples lie too far apart, carries it.
//   quads.quad_patch  #Q_out  poly-pipe quad of each output quad (< num_patches)
Eigen::MatrixX2d patch_misses(const TriMesh& input, const SurfaceQuery& surface, const ResampledMesh& quads,
                              int num_patches);

// Per-edge segment counts (#E, equal along each chord) raised where the
// quads missed (`misses` as patch_misses; a group's: the largest over its
// models). Each chord's miss is the largest of the patches it crosses
// along it. The chords missing by more than miss_distance get one segment at
// a time, the one that shortens its edges most per added quad first, each up
// to min(max_boost, miss / miss_distance) times its count, while the quads
// stay within (1 + budget) times the first count. Then, until the count is
// back to that of `original` (the first sampling's counts, so later
// samplings do not grow; empty: `segments`): the chords not raised give one
// segment at a time back, the one whose miss grown as the square of its edge
// length (a sag) stays smallest and below lower_below * miss_distance first;
// what they cannot give, the raised chords give back, the segment that
// shortened its edges least first. A step is taken only if it lands nearer
// that count than not taking it, so the result is within half a chord's
// quads of it.
Eigen::VectorXi counts_where_missed(const RowMatrix4i& quad_edges, const Eigen::VectorXi& segments,
                                    const Eigen::MatrixX2d& misses, const AdaptOptions& options,
                                    const Eigen::VectorXi& original = Eigen::VectorXi());

}  // namespace polypipe
