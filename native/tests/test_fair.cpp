#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "polypipe/errors.h"
#include "polypipe/fair.h"
#include "polypipe/metrics.h"
#include "polypipe/pipeline.h"
#include "polypipe/surface.h"
#include "planar_grid.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::expect_moved_within_plane;
using testing::planar_grid;
using testing::PlanarGrid;

TEST(Fair, UntanglesADartInThePlaneAndKeepsTheRest) {
  PlanarGrid g = planar_grid(6);
  // Vertex (2,2) pushed past its diagonal neighbour (3,3): quad (2,2)-(3,3) is inverted.
  g.quads.V.row(g.id(2, 2)) << 3.3, 3.2, 0;
  ASSERT_GT(quad_quality(g.quads).inverted_quads, 0);
  const QuadMesh before = g.quads;
  const SurfaceQuery plane(g.plane);
  FairingOptions o;
  o.sample_drift = 10;  // this test is about untangling, not about keeping the samples
  const FairingResult r = fair_quad_mesh(plane, g.quads, g.fixed, o);
  EXPECT_GT(r.moves, 0);
  EXPECT_EQ(quad_quality(g.quads).inverted_quads, 0);
  expect_moved_within_plane(g, before);
}

TEST(Fair, LeavesAGoodGridAlone) {
  PlanarGrid g = planar_grid(5);
  const QuadMesh before = g.quads;
  const SurfaceQuery plane(g.plane);
  const FairingResult r = fair_quad_mesh(plane, g.quads, std::vector<char>(g.quads.V.rows(), 0));
  EXPECT_EQ(r.moves, 0);
  EXPECT_EQ(g.quads.V, before.V);
}

TEST(Fair, RejectsBadArguments) {
  PlanarGrid g = planar_grid(2);
  const SurfaceQuery plane(g.plane);
  EXPECT_THROW(fair_quad_mesh(plane, g.quads, std::vector<char>(3, 0)), Error);
  FairingOptions o;
  o.step = 0;
  EXPECT_THROW(fair_quad_mesh(plane, g.quads, std::vector<char>(g.quads.V.rows(), 0), o), Error);
}

// On a real model: fairing removes inverted quads without adding any, keeps
// every vertex on the surface and the poly-pipe corners where they were,
// and does not cost fidelity. (Moved vertices are checked for lying on the
// surface; the samples themselves sit on the partition's refined copy of it.)
TEST(Fair, ImprovesTheEightWithoutLeavingTheSurface) {
  const ModelInput model = testing::fixture_model("eight", "eight.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 4000;
  options.distance.samples = 30000;
  options.fairing.iterations = 0;
  options.untangle.iterations = 0;  // fairing alone (test_untangle.cpp covers the stage after it)
  options.tips.enabled = false;
  const QuadrangulationResult sampled = quadrangulate(model, options);
  options.fairing = {};
  const QuadrangulationResult faired = quadrangulate(model, options);
  ASSERT_EQ(faired.quads.mesh.Q, sampled.quads.mesh.Q);
  EXPECT_LE(faired.metrics.quads.inverted_quads, sampled.metrics.quads.inverted_quads);
  EXPECT_EQ(faired.metrics.quads.inverted_quads, 0);
  EXPECT_GE(faired.metrics.quads.min_scaled_jacobian, sampled.metrics.quads.min_scaled_jacobian);
  EXPECT_LT(faired.metrics.distance.hausdorff_relative, 1.1 * sampled.metrics.distance.hausdorff_relative);
  const Eigen::Index corners = faired.partition.corner_vertex.size();
  EXPECT_EQ(faired.quads.mesh.V.topRows(corners), sampled.quads.mesh.V.topRows(corners));
  const SurfaceQuery surface(model.mesh);
  const double diagonal = bounding_box_diagonal(model.mesh.V);
  int moved = 0;
  for (Eigen::Index v = 0; v < faired.quads.mesh.V.rows(); ++v)
    if (faired.quads.mesh.V.row(v) != sampled.quads.mesh.V.row(v)) {
      ++moved;
      EXPECT_LT(surface.closest_point(faired.quads.mesh.V.row(v).transpose()).distance, 1e-9 * diagonal) << v;
    }
  EXPECT_GT(moved, 0);
}

}  // namespace
}  // namespace polypipe
