// The whole pipeline on third-party meshes with authored skeletons: the
// output must be a valid semi-regular quad mesh that follows the surface.
// Bounds here guard what is achieved; the targets of the method are tracked
// in docs/results.md.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include "polypipe/errors.h"
#include "polypipe/pipeline.h"
#include "polypipe/topology.h"
#include "morph_alignment.h"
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

  // Quads: after untangling a sliver over man's fingers stays inverted, and
  // some quads lie turned over on the surface (measured: man 1 inverted, 18
  // turned over, armadillo 0 and 7; 1 and 1, 30 and 14 before fairing and
  // untangling turned no quad over; the eight none; docs/quadrangulation.md,
  // known limits); semi-regular (irregular vertices only where the poly-pipe
  // has them).
  const bool eight = c.mesh == std::string("eight");
  EXPECT_LE(r.metrics.quads.inverted_quads, eight ? 0 : 1);
  EXPECT_LE(r.metrics.facing.turned_over_quads, eight ? 0 : c.mesh == std::string("man") ? 20 : 9);
  const TopologyReport pt = analyze_topology(r.polypipe.polypipe.Q,
                                             static_cast<int>(r.polypipe.polypipe.V.rows()));
  EXPECT_LE(r.metrics.quads.irregular_vertices, pt.num_vertices);

  // Every stage reports its time (benchmarks/ and issue #5 read them).
  for (const char* stage : {"validate", "skeleton", "surface_index", "polypipe", "projection",
                            "partition", "parameterize", "resample", "fair", "untangle", "metrics"}) {
    ASSERT_TRUE(r.timings.count(stage)) << stage;
    EXPECT_GE(r.timings.at(stage), 0.0) << stage;
  }
}

INSTANTIATE_TEST_SUITE_P(CgalModels, Quadrangulate,
                         ::testing::Values(ModelCase{"man", "man.json", 0},
                                           ModelCase{"armadillo", "armadillo.json", 0},
                                           ModelCase{"eight", "eight.json", 2}),
                         testing::case_name);

// The parallel stages (patch maps in batches sized by the thread count, the
// relaxation's set-up and its coloured sweeps, which prefetch ahead within
// each thread's range) give the very same quads on one thread as on all.
TEST(Quadrangulate, SameQuadsOnOneThreadAsOnAll) {
  const ModelInput model = testing::fixture_model("man", "man.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 3000;
  options.compute_metrics = false;
  const QuadrangulationResult all = quadrangulate(model, options);
  QuadrangulationResult one;
  tbb::task_arena(1).execute([&] { one = quadrangulate(model, options); });
  ASSERT_GT(all.quads.mesh.Q.rows(), 0);
  EXPECT_TRUE(one.quads.mesh.Q == all.quads.mesh.Q);
  EXPECT_TRUE(one.quads.mesh.V == all.quads.mesh.V);  // bit for bit
}

// Models whose thin parts have bones down to near their tips: the quads must
// reach them.
struct ThinPartsCase {
  const char* model;
  int quads;
  double max_hausdorff, max_rms;  // fractions of the bounding-box diagonal
  int max_inverted;               // slivers left by untangling (as measured)
  int max_turned_over;            // quads lying turned over on the surface (as measured)
};

class QuadrangulateThinParts : public ::testing::TestWithParam<ThinPartsCase> {};

TEST_P(QuadrangulateThinParts, FollowsThem) {
  const ThinPartsCase& c = GetParam();
  const ModelInput model = testing::fixture_model(c.model, std::string(c.model) + ".json");
  QuadrangulateOptions options;
  options.resample.target_quads = c.quads;
  options.distance.samples = 100000;
  const QuadrangulationResult r = quadrangulate(model, options);
  const QuadMesh& q = r.quads.mesh;
  const TopologyReport t = analyze_topology(q.Q, static_cast<int>(q.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  EXPECT_EQ(t.genus(), 0);
  EXPECT_EQ(r.metrics.parameterization.flipped, 0);
  EXPECT_LT(r.metrics.distance.hausdorff_relative, c.max_hausdorff);
  EXPECT_LT(r.metrics.distance.rms_relative, c.max_rms);
  EXPECT_LE(r.metrics.quads.inverted_quads, c.max_inverted);
  EXPECT_LE(r.metrics.facing.turned_over_quads, c.max_turned_over);
}

INSTANTIATE_TEST_SUITE_P(
    CgalModels, QuadrangulateThinParts,
    ::testing::Values(
        // Thin legs whose bones start inside the body, a tail, foot pads 1 %
        // thick; its quads used to fold at the tops of the legs (Hausdorff
        // 6.5 %, RMS 0.76 %, 832 inverted quads at 8000 quads). With bones in
        // the ears and the outer toes (docs/fixtures.md) 0.969 % and 0.064 %
        // at 8000 quads (1.22 % and 0.064 % without them), 0.79 % at 10000;
        // 1.33 % at 5000, where the heels and the snout tip are the misses.
        // Inverted 0, turned over 17 (pleats at the legs' tops; 4 and 73
        // before fairing and untangling turned no quad over).
        ThinPartsCase{"camel", 8000, 0.01, 0.001, 1, 20},
        // Claws and ear flaps 0.4 % thick: without their bones the hands and
        // ear tips were 1.57 % away. At 9000 quads 0.86 % and 0.087 % measured;
        // at 8000 the unboned claws of the left hand keep it at 1.03 % (0.96 %
        // before the untangling slides claw-tip vertices).
        // Inverted 1, turned over 9 (25 before).
        ThinPartsCase{"armadillo", 9000, 0.01, 0.001, 1, 11}),
    [](const ::testing::TestParamInfo<ThinPartsCase>& info) { return std::string(info.param.model); });

// The camel's legs leave its chest and hips sideways and down, 33 degrees
// below their hinge faces' centres; with the box corners at 45 degrees the
// pipe face under each front leg runs from the flank under the leg round to
// its inner side and samples into pleats turned over on the surface (6000
// quads: 5 turned over, 3 of them there, 1 at the tail's root). With the
// corners turned towards the legs (HingeOptions::corner_turn_share 1.5) none
// is left at 6000 to 10,000 quads, 1 at 5000 (docs/polypipe.md, *Box corners
// turned towards the legs*).
TEST(QuadrangulateCamel, CornersTurnedToTheLegsLeaveNoQuadTurnedOver) {
  const ModelInput model = testing::fixture_model("camel", "camel.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 6000;
  options.distance.samples = 50000;
  options.polypipe.hinge.corner_turn_share = 1.5;
  const QuadrangulationResult r = quadrangulate(model, options);
  const TopologyReport t = analyze_topology(r.quads.mesh.Q, static_cast<int>(r.quads.mesh.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  EXPECT_EQ(t.genus(), 0);
  EXPECT_EQ(r.metrics.quads.inverted_quads, 0);
  EXPECT_EQ(r.metrics.facing.turned_over_quads, 0);
  EXPECT_LT(r.metrics.distance.hausdorff_relative, 0.014);  // 1.29 % measured, as without
}

// The humanoids that scripts/convert_assimp_models.py makes from Debian's
// assimp-testmodels (docs/fixtures.md, "Humanoid group"), each alone with its
// group skeleton: within the single-model bounds (Hausdorff 1 %, RMS 0.1 %, no
// inverted quad) at 8000 quads. Measured (22-bone template): makehuman
// 0.848 %, 0.050 %, 11 turned over (toes and fingers); irrlicht_human 0.392 %,
// 0.029 %, 0.
struct AssimpHumanoidCase {
  const char* model;
  int max_turned_over;  // as measured
};

class QuadrangulateAssimpHumanoid : public ::testing::TestWithParam<AssimpHumanoidCase> {};

TEST_P(QuadrangulateAssimpHumanoid, WithinTheFidelityBoundsAt8000Quads) {
  const AssimpHumanoidCase& c = GetParam();
  // Skipped, not failed, without the file: the conversion needs assimp-utils.
  if (!std::filesystem::exists(testing::data_path(std::string("meshes/") + c.model + ".off")))
    GTEST_SKIP() << c.model << ".off missing: run scripts/convert_assimp_models.py";
  const ModelInput model = testing::fixture_model(c.model, std::string("humanoid/") + c.model + ".json");
  QuadrangulateOptions options;
  options.resample.target_quads = 8000;
  const QuadrangulationResult r = quadrangulate(model, options);
  const QuadMesh& q = r.quads.mesh;
  const TopologyReport t = analyze_topology(q.Q, static_cast<int>(q.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus(), 0);
  EXPECT_EQ(r.metrics.parameterization.flipped, 0);
  EXPECT_EQ(r.metrics.quads.inverted_quads, 0);
  EXPECT_LE(r.metrics.distance.hausdorff_relative, 0.01);
  EXPECT_LE(r.metrics.distance.rms_relative, 0.001);
  EXPECT_LE(r.metrics.facing.turned_over_quads, c.max_turned_over);
}

INSTANTIATE_TEST_SUITE_P(AssimpModels, QuadrangulateAssimpHumanoid,
                         ::testing::Values(AssimpHumanoidCase{"makehuman", 12},
                                           AssimpHumanoidCase{"irrlicht_human", 2}),
                         [](const ::testing::TestParamInfo<AssimpHumanoidCase>& info) {
                           return std::string(info.param.model);
                         });

// The morph half way between models a and b, both brought onto `reference`
// as the add-on's morph object aligns a group.
QuadMesh half_way(const QuadrangulationResult& a, const QuadrangulationResult& b,
                  const QuadrangulationResult& reference) {
  QuadMesh half = reference.quads.mesh;
  const RowMatrix3d& target = reference.quads.mesh.V;
  half.V = 0.5 * (testing::aligned_onto(a.quads.mesh.V, target) + testing::aligned_onto(b.quads.mesh.V, target));
  return half;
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
  // The morph half way between any two, each brought onto the reference by
  // its best similarity (as the add-on's morph object does): few inverted
  // quads, in it and in each model (the target is none; at this density the
  // humanoid fixtures' hands and feet, without finger bones, keep a few,
  // docs/quadrangulation.md), and the group's untangling raised the worst.
  const double few = 0.0025 * results[2].quads.mesh.Q.rows();
  for (size_t i = 0; i < results.size(); ++i) {
    const UntangleResult& u = results[i].group_untangling;
    EXPECT_GE(u.worst_after, u.worst_before) << results[i].polypipe.model;
    EXPECT_LE(u.poor_after, u.poor_before) << results[i].polypipe.model;
    EXPECT_LE(results[i].metrics.quads.inverted_quads, few) << results[i].polypipe.model;
    for (size_t j = i + 1; j < results.size(); ++j) {
      const QuadMesh half = half_way(results[i], results[j], results[2]);
      EXPECT_LE(quad_quality(half).inverted_quads, few) << results[i].polypipe.model << " - " << results[j].polypipe.model;
    }
  }
}

// Issue #4's no-inverted-quads bound on the humanoid group, as the CLI runs it
// (man, armadillo, homer, --reference homer, 8000 quads): with `fingers.L/R`
// (docs/fixtures.md, *Humanoid group*) no model and no half-way blend keeps an
// inverted quad; with the 20-bone hands the man kept one on a hand. Reaching
// the tips (tips.h) keeps that and takes the man and homer within issue #4's
// fidelity bounds (Hausdorff 0.97 %, 0.61 %; 0.97 %, 0.96 % without), the
// armadillo from 1.81 % / 0.117 % to 1.12 % / 0.107 % (ear tip, claws).
TEST(QuadrangulateCompatible, HumanoidsAtHomersStructureKeepNoInvertedQuad) {
  std::vector<ModelInput> models;
  for (const std::string name : {"man", "armadillo", "homer"})
    models.push_back(testing::fixture_model(name, "humanoid/" + name + ".json"));
  QuadrangulateOptions options;
  const std::vector<QuadrangulationResult> results = quadrangulate_compatible(models, 2, options);
  for (size_t i = 0; i < results.size(); ++i) {
    const SurfaceDistanceResult& d = results[i].metrics.distance;
    EXPECT_LE(d.hausdorff_relative, i == 1 ? 0.0125 : 0.01) << results[i].polypipe.model;
    EXPECT_LE(d.rms_relative, i == 1 ? 0.0011 : 0.001) << results[i].polypipe.model;
    EXPECT_EQ(quad_quality(results[i].quads.mesh).inverted_quads, 0) << results[i].polypipe.model;
    for (size_t j = i + 1; j < results.size(); ++j) {
      const QuadMesh half = half_way(results[i], results[j], results[2]);
      EXPECT_EQ(quad_quality(half).inverted_quads, 0) << results[i].polypipe.model << " - " << results[j].polypipe.model;
    }
  }
}

// Issue #4's bound on the README's demo group of five (the three above with
// makehuman and irrlicht_human, reference homer, 8000 quads): no model and
// no pair's half-way blend keeps an inverted quad. With one round of the
// group pass over the models (untangle.cpp, kGroupRounds) two blends kept
// one each (man - armadillo on fingers.R, man - irrlicht_human on fingers.L);
// until the man's own untangling after the rounds (open_own_inverted) he
// kept one of his own (fingers.L, scaled Jacobian -0.029). Fidelity: man,
// homer and irrlicht_human within issue #4's bounds; the armadillo's tail
// tip is reached now that a tip's quads may become chords
// (TipOptions::chord_allowance; Hausdorff 1.355 -> 1.059 %, RMS 0.114 ->
// 0.112 %), and with the counts raised where the first sampling missed
// (adapt.h) all five are within the Hausdorff bound (armadillo 1.059 ->
// 0.918 %, makehuman's right thumb 1.295 -> 0.538 %; the others 0.46 to
// 0.67 %) at the first sampling's quad count (8000, within 3 % of the
// target: the later samplings give back what they add); the armadillo's
// RMS, 0.1074 %, is still above 0.1 %. Each model's quads are turned back
// where no blend gains an inverted quad (pipeline.cpp, turn_back_group).
// Skipped without the converted
// meshes, like QuadrangulateAssimpHumanoid.
TEST(QuadrangulateCompatible, HumanoidFiveKeepNoInvertedQuad) {
  std::vector<ModelInput> models;
  for (const std::string name : {"man", "armadillo", "homer", "makehuman", "irrlicht_human"}) {
    if (!std::filesystem::exists(testing::data_path("meshes/" + name + ".off")))
      GTEST_SKIP() << name << ".off missing: run scripts/convert_assimp_models.py";
    models.push_back(testing::fixture_model(name, "humanoid/" + name + ".json"));
  }
  const QuadrangulateOptions options;
  const std::vector<QuadrangulationResult> results = quadrangulate_compatible(models, 2, options);
  const double hausdorff[] = {0.0069, 0.0093, 0.0062, 0.0056, 0.0047}, rms[] = {0.001, 0.0011, 0.001, 0.001, 0.001};
  // Turned over on the surface, as measured (14, 1, 3, 10, 2 before the group turned them back).
  const int turned_over[] = {10, 1, 3, 7, 1};
  for (size_t i = 0; i < results.size(); ++i) {
    EXPECT_NEAR(results[i].quads.mesh.Q.rows(), options.resample.target_quads, 0.03 * options.resample.target_quads);
    EXPECT_LE(results[i].metrics.distance.hausdorff_relative, hausdorff[i]) << results[i].polypipe.model;
    EXPECT_LE(results[i].metrics.distance.rms_relative, rms[i]) << results[i].polypipe.model;
    EXPECT_EQ(quad_quality(results[i].quads.mesh).inverted_quads, 0) << results[i].polypipe.model;
    EXPECT_LE(results[i].metrics.facing.turned_over_quads, turned_over[i]) << results[i].polypipe.model;
    for (size_t j = i + 1; j < results.size(); ++j) {
      const QuadMesh half = half_way(results[i], results[j], results[2]);
      EXPECT_EQ(quad_quality(half).inverted_quads, 0) << results[i].polypipe.model << " - " << results[j].polypipe.model;
    }
  }
}

// A stage that gives up on one model of a group says which model: here two
// placed poly-pipe vertices snap onto one surface point of the second copy.
TEST(QuadrangulateCompatible, AFailingStageNamesTheModel) {
  ModelInput first = testing::fixture_model("eight", "eight.json");
  ModelInput second = first;
  second.name = "eight_copy";
  const PolyPipeResult pipe = build_polypipe(first);
  second.placed_vertices[0] = pipe.polypipe.V.row(1).transpose();
  second.placed_vertices[1] = pipe.polypipe.V.row(1).transpose();
  QuadrangulateOptions options;
  options.resample.target_quads = 500;
  options.compute_metrics = false;
  try {
    quadrangulate_compatible({first, second}, 0, options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("model 'eight_copy': ", 0), 0u) << e.what();
  }
}

// bear_bis in the camel's poly-pipe structure (the quadruped group with the
// camel as reference) finds no room for some paths; refining round their
// corners again and again grew it from 10,096 to 5.4 million vertices and
// exhausted memory. The partition now stops at PartitionOptions::max_growth
// with an error naming the model and the poly-pipe edge, within seconds.
TEST(QuadrangulateCompatible, APolyPipeThatDoesNotFitStopsWithinTheGrowthBound) {
  const std::vector<ModelInput> models = {testing::fixture_model("camel", "quadruped/camel.json"),
                                          testing::fixture_model("bear_bis", "quadruped/bear_bis.json")};
  QuadrangulateOptions options;
  options.resample.target_quads = 2000;
  options.untangle.iterations = 0;
  options.compute_metrics = false;
  try {
    quadrangulate_compatible(models, 0, options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("model 'bear_bis': cannot trace poly-pipe edge ", 0), 0u) << what;
    const std::string from = "refined the surface from 10096 to ";
    const size_t at = what.find(from);
    ASSERT_NE(at, std::string::npos) << what;
    // One refinement round past the budget at most: no large allocation.
    const long reached = std::stol(what.substr(at + from.size()));
    EXPECT_GT(reached, options.partition.max_growth * 10096);
    EXPECT_LT(reached, 2 * options.partition.max_growth * 10096);
  }
}

}  // namespace
}  // namespace polypipe
