#include <gtest/gtest.h>

#include "../core/src/planar_untangle.h"

namespace polypipe {
namespace {

// An n by n grid of unit squares, its rim fixed.
detail::PlanarQuads unit_grid(int n) {
  detail::PlanarQuads p;
  const auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      p.at.emplace_back(i, j);
      p.fixed.push_back(i == 0 || j == 0 || i == n || j == n);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      p.quads.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      p.sides.push_back({1.0, 1.0});
    }
  return p;
}

TEST(PlanarUntangle, LeavesTheUnitGridAsItIs) {
  detail::PlanarQuads p = unit_grid(3);
  EXPECT_DOUBLE_EQ(detail::smallest_corner_determinant(p), 1.0);
  const detail::PlanarQuads start = p;
  EXPECT_TRUE(detail::untangle_in_plane(p));
  for (size_t v = 0; v < p.at.size(); ++v) EXPECT_LT((p.at[v] - start.at[v]).norm(), 1e-4) << v;
}

// A pleat: two inner vertices of a 4 x 4 grid pushed past their
// neighbours, so four quads are folded; the untangled grid has every
// corner counter-clockwise again and the inner vertices back near their
// places (the rim allows only the regular grid as the fold-free minimum of
// equal squares).
TEST(PlanarUntangle, UnfoldsAPleat) {
  detail::PlanarQuads p = unit_grid(4);
  p.at[1 * 5 + 2] << 3.4, 1.0;
  p.at[2 * 5 + 2] << 3.5, 2.0;
  ASSERT_LT(detail::smallest_corner_determinant(p), -0.3);
  EXPECT_TRUE(detail::untangle_in_plane(p));
  EXPECT_GT(detail::smallest_corner_determinant(p), 0.5);
  EXPECT_LT((p.at[1 * 5 + 2] - Eigen::Vector2d(2, 1)).norm(), 0.2);
}

// A rim turned inside out (its vertices mirrored) leaves no fold-free
// layout: false, and the rim still where it was.
TEST(PlanarUntangle, FailsWhereTheRimIsFolded) {
  detail::PlanarQuads p = unit_grid(3);
  for (size_t v = 0; v < p.at.size(); ++v)
    if (p.at[v].x() == 3) p.at[v].x() = 0.5;
  EXPECT_FALSE(detail::untangle_in_plane(p));
  EXPECT_EQ(p.at[3], Eigen::Vector2d(0.5, 0));
}

// A rim twisted into a figure eight (the right part of the 3 x 3 grid's rim
// mirrored top to bottom: its two loops turn opposite ways, 0 turns in
// all): no layout inside has every corner counter-clockwise, and the rim
// says so before any round. The square rim and that of a pleat do not.
TEST(PlanarUntangle, KnowsATwistedRimHasNoFoldFreeLayout) {
  detail::PlanarQuads p = unit_grid(3);
  EXPECT_TRUE(detail::rim_admits_fold_free(p));
  for (size_t v = 0; v < p.at.size(); ++v)
    if (p.fixed[v] && p.at[v].x() >= 2) p.at[v].y() = 3 - p.at[v].y();
  EXPECT_FALSE(detail::rim_admits_fold_free(p));
  const detail::PlanarQuads start = p;
  EXPECT_FALSE(detail::untangle_in_plane(p));
  for (size_t v = 0; v < p.at.size(); ++v) EXPECT_EQ(p.at[v], start.at[v]) << v;
}

TEST(PlanarUntangle, APleatsRimAdmitsAFoldFreeLayout) {
  detail::PlanarQuads p = unit_grid(4);
  p.at[1 * 5 + 2] << 3.4, 1.0;
  p.at[2 * 5 + 2] << 3.5, 2.0;
  EXPECT_TRUE(detail::rim_admits_fold_free(p));
}

// Quads with no free corner are left out, folded or not: a 4 x 4 grid
// with its two lowest vertex rows fixed and the lowest row's second and
// third vertices swapped past each other (with them the rim would turn 0
// times) has a fold-free layout, the grid itself.
TEST(PlanarUntangle, LeavesQuadsWithNoFreeCornerOut) {
  detail::PlanarQuads p = unit_grid(4);
  for (size_t v = 0; v < p.at.size(); ++v)
    if (p.at[v].y() <= 1) p.fixed[v] = 1;
  p.at[1] << 2.5, -0.3;
  p.at[2] << 0.5, -0.3;
  EXPECT_TRUE(detail::rim_admits_fold_free(p));
  EXPECT_TRUE(detail::untangle_in_plane(p));
}

}  // namespace
}  // namespace polypipe
