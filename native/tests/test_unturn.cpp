#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/pipeline.h"
#include "polypipe/unturn.h"
#include "planar_grid.h"
#include "test_data.h"

namespace polypipe {
namespace {

TEST(TurnBack, LeavesAGridFacingUpAlone) {
  testing::PlanarGrid g = testing::planar_grid(4);
  g.quads.V.row(g.id(2, 2)) << 2.3, 1.8, 0;
  const QuadMesh start = g.quads;
  const SurfaceQuery plane(g.plane);
  const TurnBackResult r = turn_back_quads(plane, g.quads, g.fixed);
  EXPECT_EQ(r.turned_over_before, 0);
  EXPECT_EQ(r.moves, 0);
  EXPECT_EQ(g.quads.V, start.V);
}

TEST(TurnBack, LeavesAGridTurnedOverAsAWholeAlone) {
  testing::PlanarGrid g = testing::planar_grid(4);
  g.quads.Q = g.quads.Q.rowwise().reverse().eval();
  const QuadMesh start = g.quads;
  const SurfaceQuery plane(g.plane);
  const TurnBackResult r = turn_back_quads(plane, g.quads, g.fixed);
  EXPECT_EQ(r.turned_over_before, 16);
  EXPECT_TRUE(r.too_many);
  EXPECT_EQ(r.passes, 0);
  EXPECT_EQ(g.quads.V, start.V);
}

TEST(TurnBack, RejectsBadArguments) {
  testing::PlanarGrid g = testing::planar_grid(3);
  const SurfaceQuery plane(g.plane);
  EXPECT_THROW(turn_back_quads(plane, g.quads, std::vector<char>(3, 0)), Error);
  TurnBackOptions o;
  o.directions = 2;
  EXPECT_THROW(turn_back_quads(plane, g.quads, g.fixed, o), Error);
  o = {};
  o.passes = -1;
  EXPECT_THROW(turn_back_quads(plane, g.quads, g.fixed, o), Error);
  o = {};
  o.relaxed_target = 1.5;
  EXPECT_THROW(turn_back_quads(plane, g.quads, g.fixed, o), Error);
  o = {};
  o.max_turned_fraction = -0.1;
  EXPECT_THROW(turn_back_quads(plane, g.quads, g.fixed, o), Error);
  o = {};
  o.corner_slide = -1;
  EXPECT_THROW(turn_back_quads(plane, g.quads, g.fixed, o), Error);
}

// The mean length of the edges at vertex v.
double mean_edge_at(const QuadMesh& mesh, int v) {
  double sum = 0;
  int edges = 0;
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q)
    for (int k = 0; k < 4; ++k)
      if (mesh.Q(q, k) == v) {
        for (int side : {1, 3}) sum += (mesh.V.row(mesh.Q(q, (k + side) % 4)) - mesh.V.row(v)).norm();
        edges += 2;
      }
  return edges > 0 ? sum / edges : 0.0;
}

// A CGAL model quadrangulated at `quads` through reaching tips but without
// turning quads back, then turned back as the pipeline does last: at most
// `left` quads stay turned over (docs/quadrangulation.md, *Turning quads
// back*), none gets inverted, the smallest scaled Jacobian does not fall, the
// poly-pipe corners stay within TurnBackOptions::corner_slide of their mean
// edge length, and Hausdorff / RMS move by less than 0.02 / 0.002 points of
// the bounding-box diagonal.
void expect_turned_back(const std::string& name, int quads, int at_least_before, int left) {
  const ModelInput model = testing::fixture_model(name, name + ".json");
  QuadrangulateOptions options;
  options.resample.target_quads = quads;
  // As scripts/results_table.py: with 100,000 camel's Hausdorff went 0.886 -> 0.908 % (the
  // samples' noise; results.md's 200,000: 0.92 -> 0.92 %).
  options.distance.samples = 200000;
  options.turn_back.passes = 0;
  QuadrangulationResult r = quadrangulate(model, options);
  const QualityReport before = r.metrics;
  ASSERT_GE(before.facing.turned_over_quads, at_least_before);  // else this test no longer tests anything
  const QuadMesh start = r.quads.mesh;
  std::vector<char> fixed(start.V.rows(), 0);
  std::fill_n(fixed.begin(), r.partition.corner_vertex.size(), 1);

  const TurnBackResult t = turn_back_quads(*r.polypipe.surface, r.quads.mesh, fixed);
  const QualityReport after = measure(model.mesh, r, options.distance);
  EXPECT_EQ(t.turned_over_before, before.facing.turned_over_quads);
  EXPECT_EQ(t.turned_over_after, after.facing.turned_over_quads);
  EXPECT_LE(after.facing.turned_over_quads, left);
  EXPECT_EQ(after.quads.inverted_quads, 0);
  EXPECT_GE(after.quads.min_scaled_jacobian, before.quads.min_scaled_jacobian);
  EXPECT_LE(after.distance.hausdorff_relative, before.distance.hausdorff_relative + 0.0002);
  EXPECT_LE(after.distance.rms_relative, before.distance.rms_relative + 0.00002);
  EXPECT_EQ(r.quads.mesh.Q, start.Q);
  for (Eigen::Index c = 0; c < r.partition.corner_vertex.size(); ++c)
    EXPECT_LE((r.quads.mesh.V.row(c) - start.V.row(c)).norm(),
              TurnBackOptions().corner_slide * mean_edge_at(start, static_cast<int>(c)))
        << "corner " << c;
  const double diagonal = bounding_box_diagonal(model.mesh.V);
  for (Eigen::Index v = 0; v < start.V.rows(); ++v)
    if (start.V.row(v) != r.quads.mesh.V.row(v))
      EXPECT_LT(r.polypipe.surface->closest_point(r.quads.mesh.V.row(v).transpose()).distance, 1e-9 * diagonal) << v;
}

// Man's turned-over quads straddle fingers, armpits, ears and toes: the
// facing search turns all but two back (21 before).
TEST(TurnBack, ManAt8000QuadsTurnsAllButTwoBack) { expect_turned_back("man", 8000, 15, 2); }

// Camel's are mostly pleats on the flat tops of its upper legs, where only
// mirroring a strip of the pleat helps, and then for three of them only
// with the floor lowered to TurnBackOptions::relaxed_target (16 before; 11
// with the floor at 0.1 alone), and the six long thin ones in patch 90 only
// laid flat and untangled (8 without; the one left is at a poly-pipe
// corner, its corners' normals 115 degrees apart).
TEST(TurnBack, CamelAt8000QuadsTurnsPleatsBack) { expect_turned_back("camel", 8000, 12, 1); }

// Armadillo's pleats at the arms: 9 before; 6 with the floor at 0.1 alone,
// 2 without laying the rings round q6713 (turned over in the sampled grid)
// flat, 1 without pulling in the corner of q5353 on the far side of a part
// narrower than the quad.
TEST(TurnBack, ArmadilloAt8000QuadsTurnsPleatsBack) { expect_turned_back("armadillo", 8000, 7, 0); }

// At 10,000 quads unfolding a pleat's grid lines turns one more back on
// camel than the mirrors do (19 before; 11 without unfolding), laying the
// rings round the pleats flat five more (10 without), and the last round
// one more (q8199, an unfolding judged with the layouts' bounds; 5 without).
TEST(TurnBack, CamelAt10000QuadsUnfoldsAPleat) { expect_turned_back("camel", 10000, 15, 4); }

// Armadillo at 10,000 quads: 11 before, 5 without laying pleats flat, 1
// (q7637, flat, 38 degrees) without the last round's released corners and
// loose mirrors.
TEST(TurnBack, ArmadilloAt10000QuadsLaysPleatsFlat) { expect_turned_back("armadillo", 10000, 8, 0); }

// Man at 10,000 quads: 11 before; q2700 at a finger turns back only with a
// corner pulled half way in, in the last round (1 left without).
TEST(TurnBack, ManAt10000QuadsTurnsAllBack) { expect_turned_back("man", 10000, 8, 0); }

// refined_elephant's one turned-over quad turns back.
TEST(TurnBack, RefinedElephantAt8000QuadsTurnsItsQuadBack) { expect_turned_back("refined_elephant", 8000, 1, 0); }

}  // namespace
}  // namespace polypipe
