#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/pipeline.h"
#include "polypipe/tips.h"
#include "test_data.h"

namespace polypipe {
namespace {

// Homer at 8000 quads in the humanoid template: the samples miss the corners
// of his mouth and his fingertips (0.87 % Hausdorff). Reaching for them
// moves only vertices: the faces stay, no quad gets inverted or turned over,
// and the Hausdorff distance falls (to 0.57 %) with the RMS no higher. One
// sampling in both runs (no adapted counts, adapt.h), whose counts would
// follow what each run's quads miss.
TEST(Tips, HomerReachesWhatHisSamplesMissWithTheSameFaces) {
  const ModelInput homer = testing::fixture_model("homer", "humanoid/homer.json");
  QuadrangulateOptions options;
  options.adapt.enabled = false;
  options.tips.enabled = false;
  const QuadrangulationResult off = quadrangulate(homer, options);
  options.tips.enabled = true;
  const QuadrangulationResult on = quadrangulate(homer, options);
  EXPECT_TRUE(on.quads.mesh.Q == off.quads.mesh.Q);
  EXPECT_GT(on.tips.moved, 0);
  EXPECT_EQ(off.tips.candidates, 0);
  EXPECT_LT(on.metrics.distance.hausdorff_relative, off.metrics.distance.hausdorff_relative - 0.002);
  EXPECT_LE(on.metrics.distance.rms_relative, off.metrics.distance.rms_relative * 1.01);
  EXPECT_LE(on.metrics.quads.inverted_quads, off.metrics.quads.inverted_quads);
  EXPECT_LE(on.metrics.facing.turned_over_quads, off.metrics.facing.turned_over_quads);
  EXPECT_LT(on.tips.worst_after, on.tips.worst_before + 1e-12);
}

// A round after the first scans again only the input vertices whose walk to
// their nearest quad vertex, or whose quads there, a move can have changed
// (tips.cpp, Scan). The camel at 2000 quads moves vertices in more than one
// round, and where a later round kept a walk that a move changed, its moves
// differ: the rounds of one call end exactly where as many calls of one
// round, each scanning every input vertex anew, do.
TEST(Tips, LaterRoundsEndWhereScansAnewDo) {
  const ModelInput camel = testing::fixture_model("camel", "camel.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 2000;
  options.compute_metrics = false;
  options.tips.enabled = false;
  const QuadrangulationResult r = quadrangulate(camel, options);
  std::vector<char> fixed(r.quads.mesh.V.rows(), 0);
  std::fill_n(fixed.begin(), std::min<Eigen::Index>(r.partition.corner_vertex.size(), fixed.size()), 1);
  TipOptions one_round;
  one_round.rounds = 1;
  QuadMesh in_rounds = r.quads.mesh, in_calls = r.quads.mesh;
  const TipResult rounds = reach_tips(camel.mesh, *r.polypipe.surface, in_rounds, fixed);
  int moved = 0, calls_moving = 0;
  for (int call = 0; call < TipOptions().rounds; ++call) {
    const int m = reach_tips(camel.mesh, *r.polypipe.surface, in_calls, fixed, one_round).moved;
    moved += m;
    calls_moving += m > 0;
    if (m == 0) break;
  }
  EXPECT_GE(calls_moving, 2);
  EXPECT_EQ(rounds.moved, moved);
  EXPECT_TRUE(in_rounds.V == in_calls.V);
}

// The same stage on quads already close everywhere moves nothing.
TEST(Tips, AQuadMeshOnItsOwnSurfaceStaysPut) {
  TriMesh input;
  input.V.resize(8, 3);
  input.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  input.F.resize(12, 3);
  input.F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  QuadMesh cube;
  cube.V = input.V;
  cube.Q.resize(6, 4);
  cube.Q << 0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7;
  const SurfaceQuery surface(input);
  const RowMatrix3d before = cube.V;
  const TipResult r = reach_tips(input, surface, cube, std::vector<char>(8, 0));
  EXPECT_EQ(r.candidates, 0);
  EXPECT_EQ(r.moved, 0);
  EXPECT_TRUE(cube.V == before);
}

TEST(Tips, RejectsBadArguments) {
  TriMesh input;
  QuadMesh mesh;
  mesh.V = RowMatrix3d::Zero(4, 3);
  mesh.Q.resize(1, 4);
  mesh.Q << 0, 1, 2, 3;
  const SurfaceQuery* none = nullptr;
  TipOptions bad;
  bad.min_distance = 0;
  input.V = RowMatrix3d::Zero(3, 3);
  input.V(1, 0) = input.V(2, 1) = 1;
  input.F.resize(1, 3);
  input.F << 0, 1, 2;
  const SurfaceQuery surface(input);
  EXPECT_THROW(reach_tips(input, surface, mesh, std::vector<char>(4, 0), bad), Error);
  TipOptions no_room;
  no_room.chord_allowance = -0.1;
  EXPECT_THROW(reach_tips(input, surface, mesh, std::vector<char>(4, 0), no_room), Error);
  EXPECT_THROW(reach_tips(input, surface, mesh, std::vector<char>(3, 0)), Error);
  std::vector<QuadMesh*> meshes = {&mesh};
  EXPECT_THROW(reach_tips_compatible({&input}, {none, none}, meshes, 0, std::vector<char>(4, 0)), Error);
}

}  // namespace
}  // namespace polypipe
