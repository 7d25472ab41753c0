// Surface queries on a CGAL mesh. The index copies what it needs, so the
// pipeline builds one per model and hands it to every stage, even after the
// mesh it came from is gone.
#include <memory>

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

}  // namespace
}  // namespace polypipe
