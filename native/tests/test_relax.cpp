// Cross-patch relaxation (phase 2 of parameterize) on exact synthetic
// partitions: bijective charts, lower stretch, smoother patch boundaries.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../core/src/relax.h"
#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/parameterize.h"
#include "synthetic_partition.h"

namespace polypipe {
namespace {

using testing::CubeSphereOptions;
using testing::SyntheticLayout;
using testing::TorusOptions;
using Vec2 = Eigen::Vector2d;
using Triangle2 = std::array<Vec2, 3>;

// ------------------------------------------------------------ zig-zag sides --

// Re-traces side 0 of every layout quad along the diagonals of its first row
// of cells, (0,0) (1,1) (2,0) (3,1) ..., handing the cells' lower triangles
// to the quad across: the same surface with jagged patch boundaries, whose
// phase-1 maps have kinks there. Needs an even n (cells per side).
void zigzag_side0(SyntheticLayout& layout, int n) {
  SurfacePartition& p = layout.partition;
  const int num_quads = static_cast<int>(layout.Q.rows());
  for (int q = 0; q < num_quads; ++q) {
    const int e = p.quad_edges(q, 0);
    int across = -1;
    for (int r = 0; r < num_quads; ++r)
      for (int k = 0; k < 4; ++k)
        if (r != q && p.quad_edges(r, k) == e) across = r;
    ASSERT_GE(across, 0);
    // Cell (i, 0) of quad q is made of triangles 2 (i n) and 2 (i n) + 1
    // after those of earlier quads; the first lies below the diagonal.
    const auto lower = [&](int i) { return q * 2 * n * n + 2 * i * n; };
    std::vector<int> path{p.mesh.F(lower(0), 0)};
    for (int i = 0; i < n; ++i) {
      path.push_back(p.mesh.F(lower(i), i % 2 == 0 ? 2 : 1));
      p.face_patch[lower(i)] = across;
    }
    if (p.edges(e, 0) != layout.Q(q, 0)) std::reverse(path.begin(), path.end());
    p.edge_paths[e] = path;
  }
}

// The per-patch maps alone (parameterize's phase 1, its own defaults).
Parameterization phase_one(const SurfacePartition& p) {
  ParameterizeOptions options;
  options.smoothing_iterations = 0;
  return parameterize(p, options);
}

// ------------------------------------------------------------ chart checks --

Triangle2 chart_triangle(const PatchChart& chart, Eigen::Index r) {
  return {Vec2(chart.UV(r, 0), chart.UV(r, 1)), Vec2(chart.UV(r, 2), chart.UV(r, 3)),
          Vec2(chart.UV(r, 4), chart.UV(r, 5))};
}

double signed_area(const Triangle2& t) {
  return 0.5 * ((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[2] - t[0]).x() * (t[1] - t[0]).y());
}

// Area of the triangle inside [0,1]^2 (Sutherland-Hodgman against the four
// half-planes of the square).
double area_in_square(const Triangle2& t) {
  std::vector<Vec2> poly(t.begin(), t.end());
  for (int axis = 0; axis < 2; ++axis)
    for (double side : {0.0, 1.0}) {
      // Keep the points with sign * (x[axis] - side) <= 0 ... i.e. inside.
      const double sign = side == 0.0 ? -1.0 : 1.0;
      const auto inside = [&](const Vec2& x) { return sign * (x[axis] - side) <= 0; };
      std::vector<Vec2> out;
      for (size_t i = 0; i < poly.size(); ++i) {
        const Vec2& a = poly[i];
        const Vec2& b = poly[(i + 1) % poly.size()];
        if (inside(a)) out.push_back(a);
        if (inside(a) != inside(b)) out.push_back(a + (b - a) * ((side - a[axis]) / (b[axis] - a[axis])));
      }
      poly = std::move(out);
      if (poly.empty()) return 0.0;
    }
  double area = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % poly.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  return std::abs(area) / 2;
}

// No flipped triangle in any chart, each square covered exactly once, layout
// corners at their square corners.
void expect_bijective_charts(const SyntheticLayout& layout, const Parameterization& param) {
  const SurfacePartition& p = layout.partition;
  ASSERT_EQ(param.charts.size(), static_cast<size_t>(layout.Q.rows()));
  for (size_t q = 0; q < param.charts.size(); ++q) {
    const PatchChart& chart = param.charts[q];
    int flipped = 0;
    double covered = 0;
    for (Eigen::Index r = 0; r < chart.F.rows(); ++r) {
      const Triangle2 t = chart_triangle(chart, r);
      if (!(signed_area(t) > 0)) ++flipped;
      covered += area_in_square(t);
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 4; ++k)
          if (chart.F(r, c) == p.corner_vertex[layout.Q(q, k)]) {
            EXPECT_EQ(t[c].x(), (k == 1 || k == 2) ? 1.0 : 0.0) << "quad " << q << " corner " << k;
            EXPECT_EQ(t[c].y(), k >= 2 ? 1.0 : 0.0) << "quad " << q << " corner " << k;
          }
    }
    EXPECT_EQ(flipped, 0) << "quad " << q;
    EXPECT_NEAR(covered, 1.0, 1e-6) << "quad " << q;
  }
}

// ---------------------------------------------------------------- measures --

struct Row {
  int chart = -1;
  Eigen::Index row = -1;
};

// Every chart row of every mesh triangle, matched by its vertex ids.
std::vector<std::vector<Row>> rows_of_triangles(const SurfacePartition& p, const Parameterization& param) {
  std::map<std::array<int, 3>, int> face_of;
  const auto key = [](int a, int b, int c) {
    std::array<int, 3> k{a, b, c};
    std::rotate(k.begin(), std::min_element(k.begin(), k.end()), k.end());
    return k;
  };
  for (Eigen::Index f = 0; f < p.mesh.F.rows(); ++f)
    face_of[key(p.mesh.F(f, 0), p.mesh.F(f, 1), p.mesh.F(f, 2))] = static_cast<int>(f);
  std::vector<std::vector<Row>> rows(p.mesh.F.rows());
  for (size_t q = 0; q < param.charts.size(); ++q)
    for (Eigen::Index r = 0; r < param.charts[q].F.rows(); ++r) {
      const auto& F = param.charts[q].F;
      rows.at(face_of.at(key(F(r, 0), F(r, 1), F(r, 2)))).push_back({static_cast<int>(q), r});
    }
  return rows;
}

// The row of each triangle in the chart whose square holds its centroid:
// each triangle once, in its home chart.
std::vector<Row> home_rows(const SurfacePartition& p, const Parameterization& param) {
  const auto rows = rows_of_triangles(p, param);
  std::vector<Row> home(rows.size());
  for (size_t f = 0; f < rows.size(); ++f)
    for (const Row& r : rows[f]) {
      const Triangle2 t = chart_triangle(param.charts[r.chart], r.row);
      const Vec2 centroid = (t[0] + t[1] + t[2]) / 3;
      if (centroid.minCoeff() >= 0 && centroid.maxCoeff() <= 1) {
        home[f] = r;
        break;
      }
    }
  return home;
}

StretchResult home_stretch(const SurfacePartition& p, const Parameterization& param) {
  const std::vector<Row> home = home_rows(p, param);
  const Eigen::Index n = static_cast<Eigen::Index>(home.size());
  RowMatrix3d V3(3 * n, 3);
  RowMatrix2d UV(3 * n, 2);
  RowMatrix3i F(n, 3);
  for (Eigen::Index f = 0; f < n; ++f) {
    EXPECT_GE(home[f].chart, 0) << "triangle " << f << " has no home chart";
    if (home[f].chart < 0) continue;
    const PatchChart& chart = param.charts[home[f].chart];
    for (int c = 0; c < 3; ++c) {
      V3.row(3 * f + c) = p.mesh.V.row(chart.F(home[f].row, c));
      UV.row(3 * f + c) << chart.UV(home[f].row, 2 * c), chart.UV(home[f].row, 2 * c + 1);
      F(f, c) = static_cast<int>(3 * f + c);
    }
  }
  return parameterization_stretch(V3, UV, F);
}

// 3D Jacobian of a triangle's map uv -> plane, the plane holding its corners
// at `x` (2D, after hinging the pair flat).
Eigen::Matrix2d jacobian(const std::array<Vec2, 3>& x, const Triangle2& uv) {
  Eigen::Matrix2d P, U;
  P << x[1] - x[0], x[2] - x[0];
  U << uv[1] - uv[0], uv[2] - uv[0];
  return P * U.inverse();
}

double angle_between(const Vec2& a, const Vec2& b) {
  return std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b))) * 180.0 / 3.14159265358979323846;
}

struct KinkStats {
  double max_deg = 0, mean_deg = 0;  // over edges whose triangles have different home charts
  double max_inside_deg = 0;         // over edges inside one home chart (a baseline)
  int crossing_edges = 0, unmeasured = 0;
};

// Turn of the iso-lines at patch boundaries: for each mesh edge, both
// triangles in one chart, hinged flat about the edge; the kink is the larger
// angle between their images of d/du and of d/dv. Edges touching a layout
// corner are left out.
KinkStats kinks(const SurfacePartition& p, const Parameterization& param) {
  const auto rows = rows_of_triangles(p, param);
  const std::vector<Row> home = home_rows(p, param);
  std::map<std::pair<int, int>, int> face_of_half_edge;
  for (Eigen::Index f = 0; f < p.mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      face_of_half_edge[{p.mesh.F(f, c), p.mesh.F(f, (c + 1) % 3)}] = static_cast<int>(f);
  const auto find_row = [&](int f, int chart) -> Eigen::Index {
    for (const Row& r : rows[f])
      if (r.chart == chart) return r.row;
    return -1;
  };
  const auto uv_in_order = [&](int chart, Eigen::Index row, const std::array<int, 3>& order) {
    const PatchChart& ch = param.charts[chart];
    Triangle2 t;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        if (ch.F(row, c) == order[k]) t[k] = Vec2(ch.UV(row, 2 * c), ch.UV(row, 2 * c + 1));
    return t;
  };
  std::vector<bool> is_corner(p.mesh.V.rows(), false);
  for (Eigen::Index c = 0; c < p.corner_vertex.size(); ++c) is_corner[p.corner_vertex[c]] = true;
  KinkStats stats;
  double sum = 0;
  for (const auto& [edge, f1] : face_of_half_edge) {
    const auto [a, b] = edge;
    if (a > b) continue;
    const int f2 = face_of_half_edge.at({b, a});
    const auto third = [&](int f) {
      for (int c = 0; c < 3; ++c)
        if (p.mesh.F(f, c) != a && p.mesh.F(f, c) != b) return p.mesh.F(f, c);
      return -1;
    };
    const int c1 = third(f1), c2 = third(f2);
    // Round a corner of valence other than 4 iso-lines must turn: not a kink.
    if (is_corner[a] || is_corner[b] || is_corner[c1] || is_corner[c2]) continue;
    int chart = home[f1].chart;
    Eigen::Index r1 = home[f1].row, r2 = find_row(f2, chart);
    if (r2 < 0) {
      chart = home[f2].chart;
      r2 = home[f2].row;
      r1 = find_row(f1, chart);
    }
    const bool crossing = home[f1].chart != home[f2].chart;
    if (r1 < 0) {
      ++stats.unmeasured;
      continue;
    }
    // Hinge: a at 0, b on +x, c1 above, c2 below.
    const Eigen::Vector3d A = p.mesh.V.row(a), B = p.mesh.V.row(b);
    const Eigen::Vector3d axis = (B - A).normalized();
    const auto flat = [&](int c, double side) {
      const Eigen::Vector3d d = p.mesh.V.row(c).transpose() - A;
      const double x = d.dot(axis);
      return Vec2(x, side * (d - x * axis).norm());
    };
    const Vec2 pa(0, 0), pb((B - A).norm(), 0);
    const Eigen::Matrix2d J1 = jacobian({pa, pb, flat(c1, 1)}, uv_in_order(chart, r1, {a, b, c1}));
    const Eigen::Matrix2d J2 = jacobian({pa, pb, flat(c2, -1)}, uv_in_order(chart, r2, {a, b, c2}));
    const double kink = std::max(angle_between(J1.col(0), J2.col(0)), angle_between(J1.col(1), J2.col(1)));
    if (crossing) {
      stats.max_deg = std::max(stats.max_deg, kink);
      sum += kink;
      ++stats.crossing_edges;
    } else {
      stats.max_inside_deg = std::max(stats.max_inside_deg, kink);
    }
  }
  stats.mean_deg = stats.crossing_edges ? sum / stats.crossing_edges : 0.0;
  return stats;
}

// ------------------------------------------------------------------- runs --

struct Comparison {
  StretchResult before, after;
  KinkStats kinks_before, kinks_after;
  Parameterization relaxed;
  detail::RelaxStats stats;
  double seconds = 0;
};

// Phase 1, then the relaxation; the "before" kinks are measured on the
// phase-1 state in the relaxed output's format (0 sweeps).
Comparison compare(const SyntheticLayout& s, const std::string& name, int iterations = 50,
                   int area_blend_rings = detail::RelaxOptions{}.area_blend_rings) {
  Comparison out;
  const Parameterization phase1 = phase_one(s.partition);
  out.before = home_stretch(s.partition, phase1);
  out.kinks_before = kinks(s.partition, detail::relax_across_patches(s.partition, phase1, {0}));
  const auto start = std::chrono::steady_clock::now();
  detail::RelaxOptions options;
  options.iterations = iterations;
  options.area_blend_rings = area_blend_rings;
  out.relaxed = detail::relax_across_patches(s.partition, phase1, options, {}, &out.stats);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.after = home_stretch(s.partition, out.relaxed);
  out.kinks_after = kinks(s.partition, out.relaxed);
  std::printf(
      "[relax] %-22s %5ld tris: L2n %.4f -> %.4f, boundary kink max %.1f -> %.1f deg, mean %.2f -> %.2f "
      "(inside max %.1f -> %.1f); %d sweeps, %ld moves, %ld refused, %ld re-homed, last move %.1e; %.3f s\n",
      name.c_str(), static_cast<long>(s.partition.mesh.F.rows()), out.before.l2_normalized,
      out.after.l2_normalized, out.kinks_before.max_deg, out.kinks_after.max_deg, out.kinks_before.mean_deg,
      out.kinks_after.mean_deg, out.kinks_before.max_inside_deg, out.kinks_after.max_inside_deg,
      out.stats.sweeps, out.stats.moves, out.stats.rejected, out.stats.rehomed, out.stats.last_max_move,
      out.seconds);
  return out;
}

TEST(Relax, ZeroSweepsReproducePhaseOneAndAddNeighbours) {
  const SyntheticLayout s = testing::cube_sphere({6});
  const Parameterization phase1 = phase_one(s.partition);
  const Parameterization same = detail::relax_across_patches(s.partition, phase1, {0});
  expect_bijective_charts(s, same);
  const auto before = home_stretch(s.partition, phase1), after = home_stretch(s.partition, same);
  EXPECT_NEAR(before.l2_normalized, after.l2_normalized, 1e-12);
  Eigen::Index rows_before = 0, rows_after = 0;
  for (size_t q = 0; q < same.charts.size(); ++q) {
    EXPECT_GE(same.charts[q].F.rows(), phase1.charts[q].F.rows());
    rows_before += phase1.charts[q].F.rows();
    rows_after += same.charts[q].F.rows();
  }
  EXPECT_GT(rows_after, rows_before);  // boundary vertices bring their other side's triangles
}

TEST(Relax, CubeSphereStaysBijectiveAndDoesNotGetWorse) {
  const SyntheticLayout s = testing::cube_sphere({8});
  const Comparison c = compare(s, "cube sphere");
  expect_bijective_charts(s, c.relaxed);
  EXPECT_LE(c.after.l2_normalized, c.before.l2_normalized + 1e-9);
  EXPECT_EQ(c.after.flipped, 0);
}

TEST(Relax, ZigZagCubeSphereGetsSmoother) {
  SyntheticLayout s = testing::cube_sphere({8});
  zigzag_side0(s, 8);
  const Comparison c = compare(s, "zig-zag cube sphere");
  expect_bijective_charts(s, c.relaxed);
  EXPECT_LT(c.after.l2_normalized, c.before.l2_normalized - 1e-3);
  EXPECT_LT(c.kinks_after.max_deg, c.kinks_before.max_deg);
  EXPECT_LT(c.kinks_after.mean_deg, 0.5 * c.kinks_before.mean_deg);
  EXPECT_GT(c.stats.rehomed, 0);
}

TEST(Relax, ZigZagEllipsoidGetsSmoother) {
  CubeSphereOptions options;
  options.n = 10;
  options.radii = Eigen::Vector3d(1.6, 1.0, 0.7);
  SyntheticLayout s = testing::cube_sphere(options);
  zigzag_side0(s, 10);
  const Comparison c = compare(s, "zig-zag ellipsoid");
  expect_bijective_charts(s, c.relaxed);
  EXPECT_LT(c.after.l2_normalized, c.before.l2_normalized);
  EXPECT_LT(c.kinks_after.mean_deg, c.kinks_before.mean_deg);
}

// The torus's patches differ in 3D area (inner side smaller): keeping each
// patch's share of area trades a little L2n for not migrating boundaries;
// the unweighted descent never raises it.
TEST(Relax, TorusStaysBijectiveAndDoesNotGetWorse) {
  const SyntheticLayout s = testing::torus({});
  const Comparison weighted = compare(s, "torus");
  expect_bijective_charts(s, weighted.relaxed);
  EXPECT_LE(weighted.after.l2_normalized, weighted.before.l2_normalized * (1 + 1e-3));
  const Comparison plain = compare(s, "torus, plain L2", 50, 0);
  expect_bijective_charts(s, plain.relaxed);
  EXPECT_LE(plain.after.l2_normalized, plain.before.l2_normalized + 1e-9);
}

TEST(Relax, ZigZagTorusGetsSmoother) {
  SyntheticLayout s = testing::torus({});
  zigzag_side0(s, 8);
  const Comparison c = compare(s, "zig-zag torus");
  expect_bijective_charts(s, c.relaxed);
  EXPECT_LT(c.after.l2_normalized, c.before.l2_normalized - 1e-3);
  EXPECT_LT(c.kinks_after.max_deg, c.kinks_before.max_deg);
  EXPECT_LT(c.kinks_after.mean_deg, 0.5 * c.kinks_before.mean_deg);
}

TEST(Relax, JitteredZigZagCubeSphereStaysBijective) {
  CubeSphereOptions options;
  options.n = 12;
  options.jitter = 0.3;
  SyntheticLayout s = testing::cube_sphere(options);
  zigzag_side0(s, 12);
  const Comparison c = compare(s, "jittered zig-zag cube", 100);
  expect_bijective_charts(s, c.relaxed);
  EXPECT_LT(c.after.l2_normalized, c.before.l2_normalized);
}

TEST(Relax, ReportsProgressAndCanBeCancelled) {
  SyntheticLayout s = testing::cube_sphere({6});
  zigzag_side0(s, 6);
  const Parameterization phase1 = phase_one(s.partition);
  std::vector<double> fractions;
  detail::relax_across_patches(s.partition, phase1, {5, 0.0}, Progress([&](const std::string& stage, double f) {
                                 EXPECT_EQ(stage, "relax");
                                 fractions.push_back(f);
                                 return true;
                               }));
  ASSERT_EQ(fractions.size(), 7u);  // start, after each of 5 sweeps, end
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_THROW(detail::relax_across_patches(s.partition, phase1, {5, 0.0},
                                            Progress([](const std::string&, double f) { return f < 0.5; })),
               CancelledError);
}

TEST(Relax, RejectsChartsOfAnotherLayout) {
  const SyntheticLayout s = testing::cube_sphere({4});
  Parameterization phase1 = phase_one(s.partition);
  phase1.charts.pop_back();
  EXPECT_THROW(detail::relax_across_patches(s.partition, phase1), Error);
}

}  // namespace
}  // namespace polypipe
