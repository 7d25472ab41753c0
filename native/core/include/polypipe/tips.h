// Reaching the tips the samples cut off. A quad mesh sampled on a regular
// grid per patch misses parts of the surface narrower than a quad that no
// bone reaches (an armadillo's claws and ear tips, a thumb, a mouth's
// corner): the grid's samples do not land on them, and fairing and
// untangling, which keep vertices near their samples, do not reach them
// either. This stage looks for the input vertices farthest from the quads
// (local maxima of that distance: tips of protrusions, bottoms of dents)
// and moves the nearest free quad vertex onto each, its one-ring pulled
// after it if that helps, keeping a move only where the two-sided distance
// round it falls and no quad (nor a half-way blend with a group's other
// models) gets inverted, poorer than the untangler's target or turned over
// (metrics.h, surface_facing). Connectivity is unchanged, so a compatible
// group stays compatible.
#pragma once

#include <vector>

#include "polypipe/mesh.h"
#include "polypipe/surface.h"

namespace polypipe {

struct TipOptions {
  bool enabled = true;
  // Input vertices farther from the quads than this many mean edge lengths
  // of the quads nearby (at most the whole mesh's mean) are worked on (a quad's samples cover the surface
  // within about half an edge; below that a move only trades one small
  // distance for another).
  double min_distance = 0.5;
  // A quad's smallest scaled Jacobian may not fall below min(its value
  // before, this) in the mesh or a blend (UntangleOptions::target).
  double target = 0.1;
  // Trials per tip, the first kept: each of the `vertices_tried` free quad
  // vertices nearest to it moved each of `fractions` of the way there (1:
  // onto it), first alone (pull 0), then with the vertices up to pull_rings
  // edges from it following by pull^ring of its move, for each of `pulls`.
  int vertices_tried = 3;
  std::vector<double> fractions = {1.0, 0.75, 0.5, 0.25};
  std::vector<double> pulls = {0.0, 0.5};
  int pull_rings = 2;
  // Sweeps of smoothing the pulled vertices afterwards, the moved one held.
  int relax_sweeps = 4;
  // A move is kept only if the tip's distance to the quads falls below this
  // fraction of what it was (and the largest and the summed squared
  // two-sided distances round it do not grow).
  double gain = 0.9;
  // The changed quads' edge midpoints and centres may leave the surface by
  // up to this fraction of the tip's distance before (or the threshold, or
  // the tip's new distance): reaching a tip, the quads over it become chords
  // across its sides (the armadillo's tail).
  double chord_allowance = 0.5;
  // Rounds of finding the tips again and moving each vertex at most once,
  // while a round moves something.
  int rounds = 3;
};

struct TipResult {
  int candidates = 0;  // local maxima of the distance farther than min_distance (first round)
  int moved = 0;       // accepted moves, all rounds
  int refused = 0;     // candidates of the last round where every trial was refused
  double worst_before = 0;  // largest candidate distance, in mean edge lengths (first round)
  double worst_after = 0;   // the same over the last round's candidates after its moves
};

// Moves vertices of `mesh` (not those with fixed[v] != 0, #V) onto the
// input vertices of `input` farthest from it. `surface` indexes `input`.
// Quads of `blend_with` (meshes of the same quads, in this mesh's frame)
// count through the half-way blend 0.5 (mesh + other) as well.
// Deterministic.
TipResult reach_tips(const TriMesh& input, const SurfaceQuery& surface, QuadMesh& mesh,
                     const std::vector<char>& fixed, const TipOptions& options = {},
                     const std::vector<RowMatrix3d>& blend_with = {});

// The group version: `meshes` share their quads, model i's input is
// inputs[i] (indexed by surfaces[i]); each in turn with its half-way blends
// with all the others, brought onto meshes[reference] as untangle_compatible
// does. One result per model.
std::vector<TipResult> reach_tips_compatible(const std::vector<const TriMesh*>& inputs,
                                             const std::vector<const SurfaceQuery*>& surfaces,
                                             std::vector<QuadMesh*>& meshes, int reference,
                                             const std::vector<char>& fixed, const TipOptions& options = {});

}  // namespace polypipe
