// Internal: phase 2 of the parameterization, iterative local relaxation
// across patches (Kraevoy, Sheffer 2004, section on smoothing; Khodakovsky,
// Litke, Schroeder 2003). Every mesh vertex lives in one patch square (its
// home); neighbours in other squares are brought into its chart by the
// rigid transition maps between squares that share a side, or by a polar
// chart z -> z^(4/m) around a poly-pipe corner of valence m, so patch
// boundaries stop being kinks and vertices may cross them.
#pragma once

#include <functional>

#include <Eigen/Core>

#include "polypipe/parameterize.h"
#include "polypipe/partition.h"
#include "polypipe/progress.h"

namespace polypipe::detail {

// tan(angle at p between p->a and p->b, halved), robust near 0 and 180
// degrees: the factor of Floater's mean-value weights, for the per-patch
// maps and the relaxation alike.
inline double half_angle_tangent(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d x = a - p, y = b - p;
  const double denominator = x.norm() * y.norm() + x.dot(y);
  return denominator > 0 ? x.cross(y).norm() / denominator : 0.0;
}

struct RelaxOptions {
  int iterations = 20;       // Gauss-Seidel sweeps (0: only rebuild the charts)
  double tolerance = 1e-7;   // stop when no vertex moved further (square units)
  int max_halvings = 8;      // line search: a rejected move is halved this often
  // A vertex is visited again only if it or a neighbour moved further than
  // this (square units) in the sweep before.
  double wake_distance = 1e-4;
  // Weigh each triangle's stretch so that every patch keeps its share of the
  // squares' area (weights blended over this many rings across patch
  // boundaries; 0: plain L2 stretch). Unweighted, boundaries migrate to even
  // out 3D area per square over the whole surface while the corners stay
  // put, which crowds and folds the sampled quads next to the corners.
  int area_blend_rings = 10;
  // Keep each vertex's polar images and each triangle's chart between
  // visits, until the vertex moves or the triangle's corners change squares
  // (false: recompute them at every use; the same result, more work).
  bool keep_known = true;
};

struct RelaxStats {
  int sweeps = 0;
  double last_max_move = 0.0;  // largest move of the last sweep
  long moves = 0;              // accepted moves (all sweeps)
  long rejected = 0;           // moves refused after every halving
  long rehomed = 0;            // accepted moves into another square
};

// Relaxes `per_patch` (each triangle in the chart of its own patch, as phase
// 1 makes it) and returns charts in the public format: chart q holds every
// triangle with a vertex homed in q or whose image meets q's square, all
// three corners in q's chart. Layout corners stay at their square corners.
// A move is kept only if no triangle of the vertex's 1-ring is flipped in
// its local chart or in any output chart that will show it. Reports stage
// "relax" between sweeps (throws CancelledError when asked to stop). A
// layout with open sides (an edge not bordering exactly two quad sides) is
// returned as it came: there is nothing to relax across there.
Parameterization relax_across_patches(const SurfacePartition& partition,
                                      const Parameterization& per_patch,
                                      const RelaxOptions& options = {},
                                      const Progress& progress = {},
                                      RelaxStats* stats = nullptr);

// The same with the per-patch maps made by `map_patches` (on the calling
// thread), while the relaxation's set-up that needs only the partition runs
// beside them on a free thread.
Parameterization relax_across_patches(const SurfacePartition& partition,
                                      const std::function<Parameterization()>& map_patches,
                                      const RelaxOptions& options = {},
                                      const Progress& progress = {},
                                      RelaxStats* stats = nullptr);

}  // namespace polypipe::detail
