// Surface queries on a CGAL mesh. The index copies what it needs, so the
// pipeline builds one per model and hands it to every stage, even after the
// mesh it came from is gone.
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "polypipe/surface.h"
#include "test_data.h"

namespace polypipe {
namespace {

TEST(SurfaceQuery, OutlivesItsMesh) {
  auto mesh = std::make_unique<TriMesh>(testing::cgal_mesh("man"));
  const TriMesh kept = *mesh;
  const SurfaceQuery surface(*mesh);
  mesh.reset();
  const double diag = bounding_box_diagonal(kept.V);
  for (Eigen::Index v = 0; v < kept.V.rows(); v += 101) {
    const Eigen::Vector3d p = kept.V.row(v);
    const SurfacePoint s = surface.closest_point(p);
    EXPECT_LT(s.distance, 1e-12 * diag) << "vertex " << v;
    // Its weights put the point back together on the triangle it names.
    Eigen::Vector3d rebuilt = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) rebuilt += s.barycentric[k] * kept.V.row(kept.F(s.face, k)).transpose();
    EXPECT_LT((rebuilt - s.position).norm(), 1e-9 * diag) << "vertex " << v;
  }
  // Rays from just inside a face's centroid hit that face first.
  for (Eigen::Index f = 0; f < kept.F.rows(); f += 997) {
    const Eigen::Vector3d a = kept.V.row(kept.F(f, 0)), b = kept.V.row(kept.F(f, 1)),
                          c = kept.V.row(kept.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d inner = (a + b + c) / 3 - 1e-6 * diag * n;
    const auto hit = surface.first_hit(inner, n);
    ASSERT_TRUE(hit) << "face " << f;
    EXPECT_EQ(hit->face, f);
    EXPECT_TRUE(surface.inside(inner)) << "face " << f;
  }
}

// The search that starts near a given triangle answers exactly as the global
// one (untangling's results depend on it to the last bit), from a start on
// the right triangle, next to it, or across the model.
TEST(SurfaceQuery, SearchFromANearbyTriangleFindsTheSamePoint) {
  const TriMesh mesh = testing::cgal_mesh("man");
  const SurfaceQuery surface(mesh);
  const double diag = bounding_box_diagonal(mesh.V);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> offset(-1, 1);
  const double reach[] = {0, 1e-4, 3e-3, 2e-2, 0.3};  // of the diagonal
  int cases = 0;
  for (Eigen::Index v = 0; v < mesh.V.rows(); v += 53)
    for (double r : reach) {
      const Eigen::Vector3d p =
          mesh.V.row(v).transpose() + r * diag * Eigen::Vector3d(offset(random), offset(random), offset(random));
      const SurfacePoint global = surface.closest_point(p);
      const SurfacePoint start = surface.closest_point(mesh.V.row(v).transpose());
      const int far = static_cast<int>(random() % mesh.F.rows());
      for (int near : {start.face, global.face, far}) {
        const SurfacePoint local = surface.closest_point(p, near);
        ASSERT_EQ(local.position, global.position) << "vertex " << v << " reach " << r << " from " << near;
        EXPECT_EQ(local.face, global.face) << "vertex " << v << " reach " << r << " from " << near;
        EXPECT_EQ(local.distance, global.distance);
        ++cases;
      }
    }
  EXPECT_GT(cases, 1000);
}

}  // namespace
}  // namespace polypipe
