// Feature alignment (paper, Fig. 8): poly-pipe vertices placed by the artist
// are snapped onto the surface and used instead of their radial projections,
// and a compatible group keeps identical faces.
#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/pipeline.h"
#include "polypipe/surface.h"
#include "test_data.h"

namespace polypipe {
namespace {

std::vector<ModelInput> humanoids() {
  std::vector<ModelInput> models;
  for (const std::string name : {"man", "armadillo"})
    models.push_back(testing::fixture_model(name, "humanoid/" + name + ".json"));
  return models;
}

// A point off the surface, a third of the way from vertex v towards the far
// corner of one of its quads (what an artist's drag in the viewport gives).
Eigen::Vector3d dragged(const PolyPipe& p, int v) {
  for (Eigen::Index q = 0; q < p.Q.rows(); ++q)
    for (int k = 0; k < 4; ++k)
      if (p.Q(q, k) == v) {
        const Eigen::Vector3d a = p.V.row(v), far = p.V.row(p.Q(q, (k + 2) % 4));
        return a + (far - a) / 3.0;
      }
  ADD_FAILURE() << "vertex " << v << " is in no quad";
  return Eigen::Vector3d::Zero();
}

TEST(FeatureAlignment, PlacedVertexIsSnappedAndTheRestStays) {
  std::vector<ModelInput> models = humanoids();
  const std::vector<PolyPipeResult> before = build_compatible_polypipes(models, 0);
  const int v = 7;
  const Eigen::Vector3d target = dragged(before[1].polypipe, v);
  models[1].placed_vertices[v] = target;
  const std::vector<PolyPipeResult> after = build_compatible_polypipes(models, 0);

  EXPECT_TRUE(after[1].polypipe.Q == before[1].polypipe.Q);
  EXPECT_TRUE(after[1].polypipe.Q == after[0].polypipe.Q);
  EXPECT_TRUE(after[0].polypipe.V == before[0].polypipe.V);  // the other model is untouched
  const SurfaceQuery surface(models[1].mesh);
  const SurfacePoint snapped = surface.closest_point(target);
  const double diag = bounding_box_diagonal(models[1].mesh.V);
  EXPECT_LT((Eigen::Vector3d(after[1].polypipe.V.row(v)) - snapped.position).norm(), 1e-12 * diag);
  EXPECT_GT((after[1].polypipe.V.row(v) - before[1].polypipe.V.row(v)).norm(), 1e-3 * diag);
  EXPECT_EQ(after[1].polypipe.surface_face[v], snapped.face);
  for (Eigen::Index i = 0; i < after[1].polypipe.V.rows(); ++i)
    if (i != v) EXPECT_TRUE(after[1].polypipe.V.row(i) == before[1].polypipe.V.row(i)) << i;
}

TEST(FeatureAlignment, QuadMeshFollowsThePlacedVertexAndStaysCompatible) {
  std::vector<ModelInput> models = humanoids();
  QuadrangulateOptions options;
  options.resample.target_quads = 1000;
  options.parameterize.smoothing_iterations = 5;
  options.compute_metrics = false;
  const std::vector<QuadrangulationResult> before = quadrangulate_compatible(models, 0, options);
  const int v = 7;
  const Eigen::Vector3d target = dragged(before[1].polypipe.polypipe, v);
  models[1].placed_vertices[v] = target;
  const std::vector<QuadrangulationResult> after = quadrangulate_compatible(models, 0, options);

  // (The chord counts may change with the moved patch sizes; the group still agrees.)
  EXPECT_TRUE(after[1].quads.mesh.Q == after[0].quads.mesh.Q);
  // A patch corner of the output sits on the snapped point, where none was before.
  const Eigen::Vector3d snapped = after[1].polypipe.polypipe.V.row(v);
  const auto nearest = [&](const RowMatrix3d& V) {
    return (V.rowwise() - snapped.transpose()).rowwise().norm().minCoeff();
  };
  const double diag = bounding_box_diagonal(models[1].mesh.V);
  EXPECT_LT(nearest(after[1].quads.mesh.V), 1e-6 * diag);
  EXPECT_GT(nearest(before[1].quads.mesh.V), 1e-3 * diag);
}

TEST(FeatureAlignment, UnknownVertexIndexNamesTheModel) {
  std::vector<ModelInput> models = humanoids();
  models[1].placed_vertices[100000] = Eigen::Vector3d::Zero();
  try {
    build_compatible_polypipes(models, 0);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'" + models[1].name + "'"), std::string::npos) << what;
    EXPECT_NE(what.find("100000"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace polypipe
