// A flat test case for the stages that move quad vertices on a surface
// (fairing, untangling): an n by n grid of unit quads in the plane z = 0,
// its boundary fixed, over a plane of two triangles.
#pragma once

#include <vector>

#include <gtest/gtest.h>

#include "polypipe/mesh.h"

namespace polypipe::testing {

struct PlanarGrid {
  QuadMesh quads;
  TriMesh plane;
  std::vector<char> fixed;  // #V  1 on the grid's boundary
  int n = 0;
  int id(int i, int j) const { return j * (n + 1) + i; }
};

inline PlanarGrid planar_grid(int n) {
  PlanarGrid g;
  g.n = n;
  g.quads.V.resize((n + 1) * (n + 1), 3);
  g.fixed.assign((n + 1) * (n + 1), 0);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      g.quads.V.row(g.id(i, j)) << i, j, 0;
      g.fixed[g.id(i, j)] = i == 0 || j == 0 || i == n || j == n;
    }
  g.quads.Q.resize(n * n, 4);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      g.quads.Q.row(j * n + i) << g.id(i, j), g.id(i + 1, j), g.id(i + 1, j + 1), g.id(i, j + 1);
  g.plane.V.resize(4, 3);
  g.plane.V << -1, -1, 0, n + 1, -1, 0, n + 1, n + 1, 0, -1, n + 1, 0;
  g.plane.F.resize(2, 3);
  g.plane.F << 0, 1, 2, 0, 2, 3;
  return g;
}

// What a stage that moves vertices on the plane may do to the grid it was
// given as `start`: the same quads, every vertex still on the plane, the
// fixed ones where they were.
inline void expect_moved_within_plane(const PlanarGrid& g, const QuadMesh& start) {
  EXPECT_EQ(g.quads.Q, start.Q);
  for (Eigen::Index v = 0; v < g.quads.V.rows(); ++v) {
    EXPECT_NEAR(g.quads.V(v, 2), 0.0, 1e-12) << "vertex " << v << " left the plane";
    if (g.fixed[v]) EXPECT_EQ(g.quads.V.row(v), start.V.row(v)) << "fixed vertex " << v << " moved";
  }
}

}  // namespace polypipe::testing
