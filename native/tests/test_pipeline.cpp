// The whole pipeline on third-party meshes with authored skeletons: the
// output must be a valid semi-regular quad mesh that follows the surface.
// Bounds here guard what is achieved; the targets of the method are tracked
// in docs/results.md.
#include <gtest/gtest.h>

#include "polypipe/pipeline.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::ModelCase;

class Quadrangulate : public ::testing::TestWithParam<ModelCase> {};

TEST_P(Quadrangulate, ValidQuadMeshOnTheSurface) {
  const ModelCase& c = GetParam();
  const ModelInput model = testing::fixture_model(c.mesh, c.skeleton);
  QuadrangulateOptions options;
  options.resample.target_quads = 6000;
  options.distance.samples = 50000;
  const QuadrangulationResult r = quadrangulate(model, options);
  const QuadMesh& q = r.quads.mesh;

  // Welded, closed, oriented 2-manifold of the input's genus.
  const TopologyReport t = analyze_topology(q.Q, static_cast<int>(q.V.rows()));
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_TRUE(t.oriented());
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus(), c.genus);
  EXPECT_EQ(t.num_vertices, q.V.rows());  // no stray vertices

  // Quad count near the target (chords round their counts).
  EXPECT_NEAR(static_cast<double>(q.Q.rows()), 6000.0, 0.15 * 6000);

  // Every patch chart is one-to-one: no flipped or flat triangle.
  EXPECT_EQ(r.metrics.parameterization.flipped, 0);
  EXPECT_EQ(r.metrics.parameterization.degenerate, 0);

  // Follows the surface.
  EXPECT_LT(r.metrics.distance.hausdorff_relative, 0.03);
  EXPECT_LT(r.metrics.distance.rms_relative, 0.002);

  // Quads: few inverted (the target is none), semi-regular (irregular
  // vertices only where the poly-pipe has them).
  EXPECT_LT(r.metrics.quads.inverted_quads, 0.015 * q.Q.rows());
  const TopologyReport pt = analyze_topology(r.polypipe.polypipe.Q,
                                             static_cast<int>(r.polypipe.polypipe.V.rows()));
  EXPECT_LE(r.metrics.quads.irregular_vertices, pt.num_vertices);

  // Every stage reports its time (benchmarks/ and issue #5 read them).
  for (const char* stage : {"validate", "skeleton", "surface_index", "polypipe", "projection",
                            "partition", "parameterize", "resample", "fair", "metrics"}) {
    ASSERT_TRUE(r.timings.count(stage)) << stage;
    EXPECT_GE(r.timings.at(stage), 0.0) << stage;
  }
}

INSTANTIATE_TEST_SUITE_P(CgalModels, Quadrangulate,
                         ::testing::Values(ModelCase{"man", "man.json", 0},
                                           ModelCase{"armadillo", "armadillo.json", 0},
                                           ModelCase{"eight", "eight.json", 2}),
                         testing::case_name);

// The camel alone: thin legs whose bones start inside the body, a tail with
// bones down to near its tip, foot pads 1 % thick. Its quads used to fold at
// the tops of the legs (Hausdorff 6.5 %, RMS 0.76 %, 832 inverted quads at
// 8000 quads).
TEST(QuadrangulateCamel, FollowsItsThinLimbsAndTail) {
  const ModelInput model = testing::fixture_model("camel", "camel.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 6000;
  options.distance.samples = 50000;
  const QuadrangulationResult r = quadrangulate(model, options);
  const QuadMesh& q = r.quads.mesh;
  const TopologyReport t = analyze_topology(q.Q, static_cast<int>(q.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  EXPECT_EQ(t.genus(), 0);
  EXPECT_EQ(r.metrics.parameterization.flipped, 0);
  // 1.2 % and 0.064 % at 8000 quads, 1.6 % and 0.095 % at 5000
  EXPECT_LT(r.metrics.distance.hausdorff_relative, 0.02);
  EXPECT_LT(r.metrics.distance.rms_relative, 0.0012);
  EXPECT_LT(r.metrics.quads.inverted_quads, 0.01 * q.Q.rows());
}

// The armadillo with bones in its claws and ears (thin flaps 0.4 % of the
// diagonal thick): without them its hands and ear tips were 1.57 % away.
TEST(QuadrangulateArmadillo, ReachesItsClawsAndEars) {
  const ModelInput model = testing::fixture_model("armadillo", "armadillo.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 8000;
  options.distance.samples = 100000;
  const QuadrangulationResult r = quadrangulate(model, options);
  EXPECT_EQ(r.metrics.parameterization.flipped, 0);
  // 0.94 % and 0.093 % measured
  EXPECT_LT(r.metrics.distance.hausdorff_relative, 0.011);
  EXPECT_LT(r.metrics.distance.rms_relative, 0.001);
}

// Compatible quadrangulation of the humanoid group (man, armadillo, homer):
// identical quads for all, each a valid mesh on its own surface.
TEST(QuadrangulateCompatible, HumanoidsShareQuads) {
  std::vector<ModelInput> models;
  for (const std::string name : {"armadillo", "homer", "man"})
    models.push_back(testing::fixture_model(name, "humanoid/" + name + ".json"));
  QuadrangulateOptions options;
  options.resample.target_quads = 3000;
  options.parameterize.smoothing_iterations = 20;
  options.distance.samples = 20000;
  const std::vector<QuadrangulationResult> results = quadrangulate_compatible(models, 2, options);
  ASSERT_EQ(results.size(), 3u);
  for (const QuadrangulationResult& r : results) {
    SCOPED_TRACE(r.polypipe.model);
    EXPECT_TRUE(r.quads.mesh.Q == results[2].quads.mesh.Q);
    EXPECT_EQ(r.quads.mesh.V.rows(), results[2].quads.mesh.V.rows());
    const TopologyReport t = analyze_topology(r.quads.mesh.Q, static_cast<int>(r.quads.mesh.V.rows()));
    EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
    EXPECT_EQ(t.genus(), 0);
    EXPECT_EQ(r.metrics.parameterization.flipped, 0);
    EXPECT_LT(r.metrics.distance.hausdorff_relative, 0.04);
  }
  // Same quads, different shapes.
  EXPECT_GT((results[0].quads.mesh.V - results[2].quads.mesh.V).norm(), 1e-3);
}

}  // namespace
}  // namespace polypipe
