#include <random>
#include <set>

#include <gtest/gtest.h>

#include "polypipe/partition.h"
#include "polypipe/polypipe.h"
#include "polypipe/topology.h"
#include "test_data.h"

namespace polypipe {
namespace {

using V3 = Eigen::Vector3d;

// Checks that hold for any valid partition of a closed surface.
void expect_valid_partition(const SurfacePartition& p, const PolyPipe& pp) {
  const int nq = static_cast<int>(pp.Q.rows());
  ASSERT_EQ(p.face_patch.size(), p.mesh.F.rows());
  EXPECT_GE(p.face_patch.minCoeff(), 0);
  EXPECT_LT(p.face_patch.maxCoeff(), nq);
  // The refined mesh is still a closed manifold of the same genus.
  const TopologyReport t = analyze_topology(p.mesh.F, static_cast<int>(p.mesh.V.rows()));
  EXPECT_TRUE(t.closed() && t.manifold() && t.oriented());
  const TopologyReport tp = analyze_topology(pp.Q, static_cast<int>(pp.V.rows()));
  EXPECT_EQ(t.genus(), tp.genus());
  // Paths join the right corners and share no vertex but their ends.
  std::set<int> interior;
  for (Eigen::Index e = 0; e < p.edges.rows(); ++e) {
    const auto& path = p.edge_paths[e];
    ASSERT_GE(path.size(), 2u);
    EXPECT_EQ(path.front(), p.corner_vertex[p.edges(e, 0)]);
    EXPECT_EQ(path.back(), p.corner_vertex[p.edges(e, 1)]);
    for (size_t i = 1; i + 1 < path.size(); ++i) EXPECT_TRUE(interior.insert(path[i]).second);
  }
  // Every patch is one disk: count its triangles' Euler characteristic.
  for (int q = 0; q < nq; ++q) {
    std::vector<std::vector<int>> faces;
    for (Eigen::Index f = 0; f < p.mesh.F.rows(); ++f)
      if (p.face_patch[f] == q) faces.push_back({p.mesh.F(f, 0), p.mesh.F(f, 1), p.mesh.F(f, 2)});
    const TopologyReport r = analyze_topology(faces, static_cast<int>(p.mesh.V.rows()));
    EXPECT_EQ(r.components, 1) << "patch " << q;
    EXPECT_EQ(r.euler, 1) << "patch " << q;
    EXPECT_EQ(r.nonmanifold_vertices, 0) << "patch " << q;
  }
}

TEST(Partition, StarsOnSphere) {
  for (int valence : {3, 5, 8}) {
    SCOPED_TRACE(valence);
    ModelInput m;
    m.name = "larger_sphere";
    m.mesh = testing::cgal_mesh("larger_sphere");
    std::mt19937 rng(valence);
    std::normal_distribution<double> g;
    for (int i = 0; i < valence; ++i)
      m.bones.push_back(testing::bone("arm" + std::to_string(10 + i), V3::Zero(),
                                      0.5 * V3(g(rng), g(rng), g(rng)).normalized()));
    const PolyPipeResult r = build_polypipe(m);
    const SurfacePartition p = partition_surface(m.mesh, r.polypipe);
    expect_valid_partition(p, r.polypipe);
  }
}

// The camel's tail has bones down to near its tip, on a strand with three
// mesh edges around it: the partition must trace it into valid patches
// without refining the mesh around crowded corners over and over (it used to
// stall there for minutes, the refined mesh growing with every round).
TEST(Partition, ThinCamelTailGivesValidPatches) {
  const ModelInput m = testing::fixture_model("camel", "camel.json");
  const PolyPipeResult r = build_polypipe(m);
  const SurfacePartition p = partition_surface(m.mesh, *r.surface, r.polypipe);
  expect_valid_partition(p, r.polypipe);
  EXPECT_LT(p.mesh.V.rows(), 3 * m.mesh.V.rows());
}

// The pipeline hands the poly-pipe's surface index to the partition; the
// result must not depend on which index is used (guides are traced in
// parallel, so this also pins that their order does not matter).
TEST(Partition, SharedSurfaceIndexGivesTheSamePartition) {
  const ModelInput m = testing::fixture_model("man", "man.json");
  const PolyPipeResult r = build_polypipe(m);
  ASSERT_TRUE(r.surface);
  const SurfacePartition shared = partition_surface(m.mesh, *r.surface, r.polypipe);
  const SurfacePartition own = partition_surface(m.mesh, r.polypipe);
  EXPECT_EQ(shared.mesh.V, own.mesh.V);
  EXPECT_EQ(shared.mesh.F, own.mesh.F);
  EXPECT_EQ(shared.face_patch, own.face_patch);
  EXPECT_EQ(shared.edge_paths, own.edge_paths);
  expect_valid_partition(shared, r.polypipe);
}

}  // namespace
}  // namespace polypipe
