// Fairing the sampled quad mesh on the input surface: tangential smoothing
// with every vertex kept on the surface (as in remeshing practice, e.g.
// Botsch, Kobbelt 2004 "A remeshing approach to multiresolution modeling",
// tangential relaxation step). Sampling a bijective map on a regular grid
// still leaves darts where a patch's surface angle at a poly-pipe corner is
// far from the square's 90 degrees, and crowded rows where the map bends
// strongly inside one quad; moving each vertex towards the centroid of its
// quads, within the surface, evens them out without changing connectivity.
#pragma once

#include <vector>

#include "polypipe/mesh.h"
#include "polypipe/progress.h"
#include "polypipe/surface.h"

namespace polypipe {

struct FairingOptions {
  int iterations = 10;  // Gauss-Seidel sweeps (0: keep the samples as they are)
  double step = 0.5;    // fraction of the way to the target per sweep, in (0, 1]
  // Only vertices of a quad whose scaled Jacobian is below this move: the
  // samples elsewhere follow the map, which keeps the mesh on protrusions
  // (fingers, ears) that free smoothing would slide off.
  double poor_quality = 0.5;
  // How far, in units of its mean edge length, a vertex's quads may pass
  // from where the map sampled it.
  double sample_drift = 0.25;
};

struct FairingResult {
  int sweeps = 0;
  long moves = 0;     // accepted vertex moves
  long rejected = 0;  // moves refused because a quad of the vertex would get worse
};

// Moves the vertices of `mesh` (not those with fixed[v] != 0, #V) towards the
// area-weighted centroid of their quads, along the surface's tangent plane,
// then onto the closest point of `surface`. A move is kept only if the
// smallest scaled Jacobian of the vertex's quads stays at least
// min(its value before, 0.5) and it turns no more of them over on the
// surface (metrics.h, surface_facing): fairing never inverts a quad, never
// makes a poor one worse and never turns one over. Reports stage "fair" per
// sweep.
FairingResult fair_quad_mesh(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                             const FairingOptions& options = {}, const Progress& progress = {});

}  // namespace polypipe
