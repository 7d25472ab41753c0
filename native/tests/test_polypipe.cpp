// Poly-pipes of third-party meshes (CGAL data set) with authored skeletons.
#include <cmath>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/polypipe.h"
#include "polypipe/surface.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::ModelCase;

class PolyPipeOnModel : public ::testing::TestWithParam<ModelCase> {};

TEST_P(PolyPipeOnModel, IsAClosedQuadManifoldOnTheSurface) {
  const ModelCase& fx = GetParam();
  const ModelInput model = testing::fixture_model(fx.mesh, fx.skeleton);
  const PolyPipeResult r = build_polypipe(model);
  const PolyPipe& p = r.polypipe;
  ASSERT_GT(p.Q.rows(), 0);

  // Quad-only, closed, 2-manifold, Euler characteristic 2 - 2g of the model.
  EXPECT_EQ(p.Q.cols(), 4);
  const TopologyReport t = analyze_topology(p.Q, static_cast<int>(p.V.rows()));
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.manifold());
  EXPECT_TRUE(t.oriented());
  EXPECT_EQ(t.degenerate_faces, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(r.genus, fx.genus);
  EXPECT_EQ(r.skeleton.rings, fx.genus);
  EXPECT_EQ(t.euler, 2 - 2 * fx.genus);
  EXPECT_EQ(t.num_vertices, p.V.rows());

  // Every arc at a hinge meets exactly one hinge face; every face at most one.
  for (const auto& [node, layout] : r.layout.hinges) {
    const SkeletonNode& n = r.skeleton.nodes[node];
    std::vector<int> faces_per_slot(n.arcs.size(), 0);
    for (int slot : layout.face_slot)
      if (slot >= 0) ++faces_per_slot[slot];
    for (size_t slot = 0; slot < n.arcs.size(); ++slot)
      EXPECT_EQ(faces_per_slot[slot], 1) << "node " << node << " arc " << r.skeleton.arc_name(n.arcs[slot]);
  }
  int hinges = 0;
  for (const SkeletonNode& n : r.skeleton.nodes) hinges += n.valence() >= 3;
  EXPECT_EQ(static_cast<int>(r.layout.hinges.size()), hinges);

  // All vertices lie on the surface.
  const SurfaceQuery surface(model.mesh);
  const double diag = bounding_box_diagonal(model.mesh.V);
  double worst = 0.0;
  for (Eigen::Index v = 0; v < p.V.rows(); ++v)
    worst = std::max(worst, surface.closest_point(p.V.row(v).transpose()).distance);
  EXPECT_LT(worst, 1e-6 * diag);

  // Pipe faces are about as long as they are wide (cross-sections are added
  // along long bones): median aspect of pipe faces below 2.5.
  std::vector<double> aspect;
  for (Eigen::Index f = 0; f < p.Q.rows(); ++f) {
    if (p.parts[p.face_part[f]].kind != PolyPipePart::Kind::Pipe) continue;
    double e[4];
    for (int k = 0; k < 4; ++k) e[k] = (p.V.row(p.Q(f, k)) - p.V.row(p.Q(f, (k + 1) % 4))).norm();
    aspect.push_back(std::max(e[0] + e[2], e[1] + e[3]) / std::min(e[0] + e[2], e[1] + e[3]));
  }
  if (!aspect.empty()) {
    std::nth_element(aspect.begin(), aspect.begin() + aspect.size() / 2, aspect.end());
    EXPECT_LT(aspect[aspect.size() / 2], 2.5);
  }

  // Projection centres are inside the mesh (on the skeleton).
  for (Eigen::Index v = 0; v < p.V.rows(); ++v)
    EXPECT_TRUE(surface.inside(p.centers.row(v).transpose())) << "vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(
    CgalModels, PolyPipeOnModel,
    ::testing::Values(ModelCase{"man", "man.json", 0}, ModelCase{"armadillo", "armadillo.json", 0},
                      ModelCase{"homer", "humanoid/homer.json", 0},
                      ModelCase{"bunny00", "bunny00.json", 0}, ModelCase{"eight", "eight.json", 2},
                      ModelCase{"elephant", "elephant.json", 3},
                      ModelCase{"refined_elephant", "refined_elephant.json", 3}),
    testing::case_name);

// Groups of differently shaped models with equal skeleton connectivity.
std::vector<ModelInput> group(const std::string& folder) {
  std::vector<ModelInput> models;
  const std::string dir = testing::data_path("skeletons/" + folder);
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".json") files.push_back(e.path().stem().string());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) models.push_back(testing::fixture_model(f, folder + "/" + f + ".json"));
  return models;
}

class CompatibleGroup : public ::testing::TestWithParam<std::string> {};

TEST_P(CompatibleGroup, SharesFaceArrays) {
  const std::vector<ModelInput> models = group(GetParam());
  ASSERT_GE(models.size(), 2u);
  const std::vector<PolyPipeResult> results = build_compatible_polypipes(models, 0);
  ASSERT_EQ(results.size(), models.size());
  for (size_t i = 1; i < results.size(); ++i) {
    SCOPED_TRACE(models[i].name);
    ASSERT_EQ(results[i].polypipe.V.rows(), results[0].polypipe.V.rows());
    ASSERT_EQ(results[i].polypipe.Q.rows(), results[0].polypipe.Q.rows());
    EXPECT_TRUE(results[i].polypipe.Q == results[0].polypipe.Q);
    // Different shapes really give different poly-pipes.
    EXPECT_GT((results[i].polypipe.V - results[0].polypipe.V).norm(), 1e-3);
  }
  // Any model can be the reference.
  const std::vector<PolyPipeResult> other = build_compatible_polypipes(models, 1);
  for (size_t i = 1; i < other.size(); ++i) EXPECT_TRUE(other[i].polypipe.Q == other[0].polypipe.Q);
}

// humanoid: man, armadillo, homer; quadruped: bear, bear_bis, bull, camel, cow, diplodocus, triceratops.
INSTANTIATE_TEST_SUITE_P(CgalGroups, CompatibleGroup, ::testing::Values("humanoid", "quadruped"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// The camel's leg bones start inside the body (the shoulder and hip joints run
// sideways into the top of each leg). Squares spaced evenly along such a bone
// sat inside the body too, with corners projected onto the far flank: the
// faces between them and the hinge turned inside out (their normals against
// the surface's, agreement -0.43 and -0.47), and the quad mesh folded at the
// tops of the legs. Those two faces still stand about square to the surface
// (they wrap from the hinge's flank face around the top of the leg: -0.01 with
// the 30-bone template, -0.11 at the right front leg since camel.json has a
// hinge at each front foot for its outer toe, which turns the leg's frame).
TEST(PolyPipeOnCamel, NoFaceTurnsInsideOut) {
  const ModelInput m = testing::fixture_model("camel", "camel.json");
  const PolyPipeResult r = build_polypipe(m);
  const PolyPipe& pp = r.polypipe;
  double worst = 1.0;
  for (Eigen::Index q = 0; q < pp.Q.rows(); ++q) {
    const auto corner = [&](int k) -> Eigen::Vector3d { return pp.V.row(pp.Q(q, k)); };
    const Eigen::Vector3d n = (corner(2) - corner(0)).cross(corner(3) - corner(1)).normalized();
    Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) surface_normal += r.surface->face_normal(pp.surface_face[pp.Q(q, k)]);
    const double agreement = n.dot(surface_normal.normalized());
    EXPECT_GT(agreement, -0.15) << "poly-pipe face " << q;
    worst = std::min(worst, agreement);
  }
  RecordProperty("worst_agreement", std::to_string(worst));
}

// On a strand thinner than the mesh's triangles (the camel's tail, three
// edges around) cross-sections are spaced by mesh edges, not by the strand's
// width: each pipe face along the tail is at least a mesh edge long.
TEST(PolyPipeOnCamel, TailSectionsAreAtLeastAMeshEdgeApart) {
  const ModelInput m = testing::fixture_model("camel", "camel.json");
  const PolyPipeResult r = build_polypipe(m);
  double mean_edge = 0.0;
  for (Eigen::Index f = 0; f < m.mesh.F.rows(); ++f)
    mean_edge += (m.mesh.V.row(m.mesh.F(f, 0)) - m.mesh.V.row(m.mesh.F(f, 1))).norm();
  mean_edge /= static_cast<double>(m.mesh.F.rows());
  const auto& s = r.skeleton;
  int tail_arcs = 0;
  for (size_t a = 0; a < s.arcs.size(); ++a) {
    const std::string& name = s.bones[s.arcs[a].bone].name;
    if (name != "tail.2" && name != "tail.3") continue;  // the strand below the root
    ++tail_arcs;
    const double length = (s.nodes[s.arcs[a].nodes[1]].position - s.nodes[s.arcs[a].nodes[0]].position).norm();
    const int segments = r.layout.arc_segments.at(static_cast<int>(a));
    EXPECT_GE(length / segments, mean_edge) << name << ": " << segments << " segments";
  }
  EXPECT_EQ(tail_arcs, 2);
}

TEST(CompatiblePolyPipes, MismatchedConnectivityNamesModelAndBone) {
  std::vector<ModelInput> models = group("humanoid");
  ASSERT_GE(models.size(), 2u);
  // Rename one bone of the second model.
  models[1].bones[0].name += "_renamed";
  try {
    build_compatible_polypipes(models, 0);
    FAIL() << "expected CompatibilityError";
  } catch (const CompatibilityError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(models[1].name), std::string::npos) << what;
    EXPECT_NE(what.find("_renamed"), std::string::npos) << what;
  }
}

// Bad inputs on real meshes.
TEST(PolyPipeErrors, BoneOutsideTheMeshIsNamed) {
  ModelInput m = testing::fixture_model("man", "man.json");
  const double diag = bounding_box_diagonal(m.mesh.V);
  m.bones.push_back(testing::bone("outside", m.bones[0].head,
                                  m.bones[0].head + Eigen::Vector3d(diag, 0, 0)));
  try {
    build_polypipe(m);
    FAIL();
  } catch (const SkeletonError& e) {
    EXPECT_EQ(e.bone(), "outside");
  }
}

TEST(PolyPipeErrors, RingsMustMatchGenus) {
  // The eight has genus 2; opening one of its two rings leaves 1 ring, and
  // the error says both numbers.
  ModelInput m = testing::fixture_model("eight", "eight.json");
  const Skeleton s = build_skeleton(m.bones, {1e-9});
  ASSERT_EQ(s.rings, 2);
  bool removed = false;
  for (size_t b = 0; b < m.bones.size() && !removed; ++b) {
    std::vector<Bone> fewer = m.bones;
    fewer.erase(fewer.begin() + b);
    try {
      if (build_skeleton(fewer, {1e-9}).rings == 1) {
        m.bones = fewer;
        removed = true;
      }
    } catch (const SkeletonError&) {
    }
  }
  ASSERT_TRUE(removed);
  try {
    build_polypipe(m);
    FAIL();
  } catch (const SkeletonError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1 ring"), std::string::npos) << what;
    EXPECT_NE(what.find("genus 2"), std::string::npos) << what;
  }
}

TEST(PolyPipeErrors, OpenMeshIsRejected) {
  ModelInput m = testing::fixture_model("man", "man.json");
  m.mesh.F.conservativeResize(m.mesh.F.rows() - 1, 3);
  EXPECT_THROW(build_polypipe(m), MeshError);
}

TEST(PolyPipe, ProgressCanCancel) {
  const ModelInput m = testing::fixture_model("man", "man.json");
  int calls = 0;
  const Progress stop([&](const std::string&, double) { return ++calls < 2; });
  EXPECT_THROW(build_polypipe(m, {}, stop), CancelledError);
  EXPECT_EQ(calls, 2);
}

// A short bone at the centre of a sphere: its two caps must not swallow the
// sphere (each open end is a cube face about its dome), so the poly-pipe is
// close to the sphere's inscribed cube: every vertex about 54.7 degrees off
// the bone's axis and all six faces of about equal area. Caps cut square to
// the bone would put the vertices near 80 degrees and make the caps three
// times the side faces.
TEST(PolyPipeCaps, ShortBoneInASphereGivesACube) {
  ModelInput m;
  m.name = "larger_sphere";
  m.mesh = testing::cgal_mesh("larger_sphere");  // unit sphere about the origin
  m.bones = {testing::bone("core", {0, 0, -0.2}, {0, 0, 0.2})};
  const PolyPipeResult r = build_polypipe(m);
  const PolyPipe& p = r.polypipe;
  ASSERT_EQ(p.Q.rows(), 6);
  const double cube_angle = std::acos(1 / std::sqrt(3.0)) * 180 / M_PI;
  for (Eigen::Index v = 0; v < p.V.rows(); ++v) {
    const Eigen::Vector3d x = p.V.row(v).normalized();
    const double off_axis = std::acos(std::abs(x.z())) * 180 / M_PI;
    EXPECT_NEAR(off_axis, cube_angle, 8.0) << "vertex " << v;
  }
  std::vector<double> area(p.Q.rows());
  double mean = 0;
  for (Eigen::Index q = 0; q < p.Q.rows(); ++q) {
    const Eigen::Vector3d a = p.V.row(p.Q(q, 0)), b = p.V.row(p.Q(q, 1));
    const Eigen::Vector3d c = p.V.row(p.Q(q, 2)), d = p.V.row(p.Q(q, 3));
    area[q] = 0.5 * (c - a).cross(d - b).norm();
    mean += area[q] / p.Q.rows();
  }
  for (double a : area) EXPECT_NEAR(a / mean, 1.0, 0.25);
}

}  // namespace
}  // namespace polypipe
