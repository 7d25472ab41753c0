// Turning back the quads that untangling and reaching tips leave turned over
// on the surface (metrics.h, surface_facing): well shaped about their own
// normal, so the untangler's max-min of the scaled Jacobian does not see
// them, but facing against the surface they stand for. A flat quad between
// two folds of the grid (a pleat) turns back only by a jump: first two of its
// corners (or an edge of a strip of turned-over quads side by side) are
// mirrored across the line of the opposite corners in the tangent plane, the
// vertices round them reshaped; then its vertices (alone, the quad's free
// corners together, each edge's two ends) make a compass search along the
// surface lowering how far the quads round them face the wrong way (the
// summed shortfall of their facing cosines below 0). Both under the
// acceptance rule of reaching tips (tips.h): no quad's scaled Jacobian may
// fall below min(its value before, target, the mesh's worst), no more of
// them may be turned over, and they keep near where the vertices were and
// near the surface. What is still turned over then gets the same passes
// with the floor lowered (relaxed_target), a pleat's grid lines also
// unfolded along their chords, the quads round it laid flat and untangled
// in their tangent plane (planar_untangle.h), and its corners one by one
// pulled in towards the others; last, what is still turned over once more
// with its poly-pipe corners released (corner_slide), the mirrors judged as
// the layouts are and corners also pulled half way in. Only vertices round
// turned-over quads move; connectivity is unchanged; deterministic.
#pragma once

#include <vector>

#include "polypipe/mesh.h"
#include "polypipe/surface.h"

namespace polypipe {

struct TurnBackOptions {
  int passes = 4;  // passes over the turned-over quads, while one moves something (0: off)
  // Left alone when more than this fraction of the quads is turned over: the
  // step is for the few a fitting skeleton leaves (man at 8000 quads 0.26 %,
  // camel at 5000 0.46 %); the cow's 312 of 8018 (3.9 %, horns and tail tuft
  // without bones) took it 28 s to bring to 245.
  double max_turned_fraction = 0.01;
  // A quad's smallest scaled Jacobian may not fall below min(its value
  // before the move, this) (TipOptions::target), nor below the mesh's worst
  // at the start.
  double target = 0.1;
  // Then, for the quads still turned over, the same passes again with this
  // in place of target (still never below the mesh's worst at the start):
  // a pleat's mirror or unfolding that leaves a quad beside it between 0.05
  // and 0.1 (camel at 8000 quads: 11 -> 8 turned over). At or above
  // target: no second round.
  double relaxed_target = 0.05;
  // How far, in its mean edge lengths, a vertex's quads may pass from where
  // the vertex was before this step (FairingOptions::sample_drift).
  double sample_drift = 0.25;
  // Nor may the moved quads' centres and edge midpoints pass further from the
  // surface than before the move or than this many mean edge lengths
  // (UntangleOptions::surface_gap).
  double surface_gap = 0.05;
  // In the second round, the quads round a quad still turned over are also
  // laid flat in their tangent plane and untangled there (rings 1 to 6 round
  // it, while their corners' normals share a half-space); such a layout
  // moves a pleat's vertices by up to an edge or two, so it is judged with
  // these in place of sample_drift and surface_gap, as is a corner of it
  // pulled to the surface point nearest the mean of its other three (camel
  // at 8000 quads: 8 -> 1 turned over, 7 with the drift at 0.25 or the gap
  // at 0.25; at 10,000 7 -> 5 with the drift at 1 -> 2; armadillo at 8000
  // 2 -> 0, the last by a corner pulled in).
  double flat_sample_drift = 2.0;
  double flat_surface_gap = 0.5;
  // Last, for the quads still turned over, the same passes once more with
  // their poly-pipe corners released, each within this many of its mean
  // edge lengths of where it was (UntangleOptions::corner_slide; 0 keeps
  // them), the mirrors and unfoldings judged with flat_sample_drift and
  // flat_surface_gap, and a corner also pulled half way in (man at
  // 10,000 quads 1 -> 0, armadillo 1 -> 0, camel 5 -> 4).
  double corner_slide = 2.0;
  int directions = 8;   // compass directions in the tangent plane
  int step_levels = 6;  // trial steps 1/2, 1/4, ... of the vertices' mean edge length
};

struct TurnBackResult {
  int passes = 0;
  long moves = 0;               // accepted moves
  int turned_over_before = 0;   // quads facing against the surface (metrics.h, surface_facing)
  int turned_over_after = 0;
  bool too_many = false;        // more than max_turned_fraction turned over: left as they were
};

// Moves the free vertices (fixed[v] == 0, #V) of the quads of `mesh` turned
// over on `surface` so that fewer of them face against it.
TurnBackResult turn_back_quads(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                               const TurnBackOptions& options = {});

}  // namespace polypipe
