// Parameterizing each surface patch bijectively onto the unit square, then
// smoothing across patch boundaries (iterative local parameterization, after
// Kraevoy, Sheffer 2004 and Khodakovsky, Litke, Schroeder 2003).
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/partition.h"
#include "polypipe/progress.h"

namespace polypipe {

using RowMatrix6d = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

// The surface as seen from one patch: every triangle that meets the patch,
// with its corners' coordinates in the patch's unit square. Side k of the
// square runs from corner k to corner k+1 of the poly-pipe quad, with corner
// 0 at (0,0), 1 at (1,0), 2 at (1,1), 3 at (0,1). The triangles cover
// [0,1]^2 exactly once; they may reach beyond it.
struct PatchChart {
  RowMatrix3i F;   // #T by 3  vertex ids of SurfacePartition::mesh
  RowMatrix6d UV;  // #T by 6  (u0 v0 u1 v1 u2 v2) per triangle
};

struct ParameterizeOptions {
  // Rounds of stretch-minimizing re-weighting of each patch's mean-value map
  // (Yoshizawa, Belyaev, Seidel 2004; 0: plain mean-value map).
  int stretch_iterations = 10;
  // A patch's rounds stop once its L2 stretch has risen this many rounds in
  // a row (0: all stretch_iterations rounds). The rounds mostly climb after
  // their best; four rises never came before a later best on the fixtures
  // (docs/quadrangulation.md, Speed), three did.
  int stretch_stop_after_rises = 4;
  // Sweeps of cross-patch relaxation (0: per-patch maps only). Twenty remove
  // the kinks at patch boundaries; more keep lowering the stretch but let
  // vertices drain off thin protrusions (armadillo's claws: Hausdorff 1.4 %
  // at 20 sweeps, 2.1 % at 50) and cost time (relaxation is the slowest
  // stage).
  int smoothing_iterations = 20;
};

struct Parameterization {
  std::vector<PatchChart> charts;  // #Q
};

// Each surface triangle once, in its home chart: the chart whose square holds
// its uv centroid (after relaxation a triangle near a patch boundary shows in
// every chart it meets). Pairs (chart, row of that chart's F and UV).
using HomeTriangles = std::vector<std::pair<int, Eigen::Index>>;
HomeTriangles home_triangles(const Parameterization& param);

// How big each patch is on the surface, measured through its map.
struct PatchExtent {
  // #Q by 2  mean 3D length of the patch's iso-lines along u (the direction of
  // sides 0 and 2) and along v (sides 1 and 3): the integral of |dx/du| and
  // |dx/dv| over the square.
  RowMatrix2d width;
  Eigen::VectorXd area;  // #Q  3D area of the patch's home triangles
};

// home  home_triangles(param), passed in because the metrics need it too.
PatchExtent patch_extents(const SurfacePartition& partition, const Parameterization& param,
                          const HomeTriangles& home);

Parameterization parameterize(const SurfacePartition& partition,
                              const ParameterizeOptions& options = {},
                              const Progress& progress = {});

}  // namespace polypipe
