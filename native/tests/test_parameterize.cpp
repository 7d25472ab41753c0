// Per-patch mean-value maps onto the unit square, on exact synthetic partitions
// and on one fixture's.
#include <array>
#include <cstdio>
#include <utility>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "../core/src/relax.h"
#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/parameterize.h"
#include "polypipe/pipeline.h"
#include "synthetic_partition.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::CubeSphereOptions;
using testing::SyntheticLayout;
using testing::TorusOptions;

double uv_signed_area(const PatchChart& chart, Eigen::Index t) {
  const double u0 = chart.UV(t, 0), v0 = chart.UV(t, 1);
  return ((chart.UV(t, 2) - u0) * (chart.UV(t, 5) - v0) - (chart.UV(t, 4) - u0) * (chart.UV(t, 3) - v0)) / 2;
}

// Every chart one-to-one onto the square: no flipped or flat triangle, total
// area 1, every uv inside [0,1]^2, corner vertices at their square corners.
// These check the per-patch maps (phase 1), before relaxation moves
// vertices across patch boundaries.
Parameterization per_patch_maps(const SurfacePartition& partition) {
  ParameterizeOptions options;
  options.smoothing_iterations = 0;
  return parameterize(partition, options);
}

void expect_charts_cover_squares(const SyntheticLayout& layout, const Parameterization& param) {
  const SurfacePartition& p = layout.partition;
  ASSERT_EQ(param.charts.size(), static_cast<size_t>(layout.Q.rows()));
  const double corner_u[4] = {0, 1, 1, 0}, corner_v[4] = {0, 0, 1, 1};
  for (size_t q = 0; q < param.charts.size(); ++q) {
    const PatchChart& chart = param.charts[q];
    ASSERT_EQ(chart.F.rows(), (p.face_patch.array() == static_cast<int>(q)).count());
    double area = 0;
    int flipped = 0;
    for (Eigen::Index t = 0; t < chart.F.rows(); ++t) {
      const double a = uv_signed_area(chart, t);
      if (!(a > 0)) ++flipped;
      area += a;
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 4; ++k)
          if (chart.F(t, c) == p.corner_vertex[layout.Q(q, k)]) {
            EXPECT_EQ(chart.UV(t, 2 * c), corner_u[k]) << "quad " << q << " corner " << k;
            EXPECT_EQ(chart.UV(t, 2 * c + 1), corner_v[k]) << "quad " << q << " corner " << k;
          }
        EXPECT_GE(chart.UV(t, 2 * c), 0.0);
        EXPECT_LE(chart.UV(t, 2 * c), 1.0);
        EXPECT_GE(chart.UV(t, 2 * c + 1), 0.0);
        EXPECT_LE(chart.UV(t, 2 * c + 1), 1.0);
      }
    }
    EXPECT_EQ(flipped, 0) << "quad " << q;
    EXPECT_NEAR(area, 1.0, 1e-9) << "quad " << q;
  }
}

// All charts as one triangle soup (a boundary vertex has one uv per chart).
StretchResult stretch_of(const SurfacePartition& p, const std::vector<PatchChart>& charts) {
  Eigen::Index total = 0;
  for (const auto& c : charts) total += c.F.rows();
  RowMatrix3d V3(3 * total, 3);
  RowMatrix2d UV(3 * total, 2);
  RowMatrix3i F(total, 3);
  Eigen::Index t = 0;
  for (const auto& chart : charts)
    for (Eigen::Index r = 0; r < chart.F.rows(); ++r, ++t)
      for (int c = 0; c < 3; ++c) {
        V3.row(3 * t + c) = p.mesh.V.row(chart.F(r, c));
        UV.row(3 * t + c) << chart.UV(r, 2 * c), chart.UV(r, 2 * c + 1);
        F(t, c) = static_cast<int>(3 * t + c);
      }
  return parameterization_stretch(V3, UV, F);
}

TEST(SyntheticPartition, MeshesAreClosedManifoldsOfTheRightGenus) {
  for (const SyntheticLayout& s : {testing::cube_sphere({8}), testing::torus({})}) {
    EXPECT_EQ(validate_input_mesh(s.partition.mesh, "synthetic"), s.genus);
    EXPECT_EQ(s.partition.edges.rows(), s.genus == 0 ? 12 : 32);
    for (size_t e = 0; e < s.partition.edge_paths.size(); ++e) {
      EXPECT_EQ(s.partition.edge_paths[e].front(), s.partition.corner_vertex[s.partition.edges(e, 0)]);
      EXPECT_EQ(s.partition.edge_paths[e].back(), s.partition.corner_vertex[s.partition.edges(e, 1)]);
    }
  }
}

TEST(Parameterize, CubeSphereChartsCoverTheSquareOnce) {
  const SyntheticLayout s = testing::cube_sphere({12});
  expect_charts_cover_squares(s, per_patch_maps(s.partition));
}

TEST(Parameterize, JitteredCubeSphereChartsCoverTheSquareOnce) {
  CubeSphereOptions o;
  o.n = 10;
  o.jitter = 0.2;
  o.seed = 7;
  const SyntheticLayout s = testing::cube_sphere(o);
  expect_charts_cover_squares(s, per_patch_maps(s.partition));
}

TEST(Parameterize, EllipsoidChartsCoverTheSquareOnce) {
  CubeSphereOptions o;
  o.n = 12;
  o.radii = {1.0, 0.6, 0.3};
  const SyntheticLayout s = testing::cube_sphere(o);
  expect_charts_cover_squares(s, per_patch_maps(s.partition));
}

TEST(Parameterize, TorusChartsCoverTheSquareOnce) {
  const SyntheticLayout s = testing::torus({});
  expect_charts_cover_squares(s, per_patch_maps(s.partition));
}

TEST(Parameterize, OneCellPerQuadHasNoInteriorVertices) {
  const SyntheticLayout s = testing::cube_sphere({1});
  expect_charts_cover_squares(s, per_patch_maps(s.partition));
}

// The reference is the construction's own grid chart (the cube grid pushed
// to the surface, or the torus's angle grid). For the sphere that is the
// gnomonic cube map, whose area distortion (3^(3/2) between face centre and
// corner) no per-patch map onto the square can remove. The mean-value map
// must stay within `slack` of it; the absolute bounds are the measured values
// (printed) plus about 1%.
void expect_stretch_near_grid_chart(const SyntheticLayout& s, double bound, double slack) {
  const StretchResult mean_value = stretch_of(s.partition, parameterize(s.partition).charts);
  const StretchResult grid = stretch_of(s.partition, s.grid_charts);
  std::printf("L2n mean-value %.6f (Linf_n %.4f), grid chart %.6f\n", mean_value.l2_normalized,
              mean_value.linf_normalized, grid.l2_normalized);
  EXPECT_TRUE(mean_value.locally_injective());
  EXPECT_LT(mean_value.l2_normalized, grid.l2_normalized * (1 + slack));
  EXPECT_LT(mean_value.l2_normalized, bound);
}

// Measured 1.0139 (grid chart 1.0784).
TEST(Parameterize, CubeSphereStretchIsLow) {
  expect_stretch_near_grid_chart(testing::cube_sphere({16}), 1.025, 0.0);
}

// Measured 1.1563 (grid chart 1.2547): the ellipsoid's faces are up to 3.3:1
// rectangles mapped to squares.
TEST(Parameterize, EllipsoidStretchIsBounded) {
  CubeSphereOptions o;
  o.n = 16;
  o.radii = {1.0, 0.6, 0.3};
  expect_stretch_near_grid_chart(testing::cube_sphere(o), 1.17, 0.0);
}

// Measured 1.3411 (grid chart 1.3246). Intrinsic to the 4 by 4 layout: an
// outer patch is about 2.2 by 0.63 on the surface, and a 3.5:1 rectangle
// mapped onto a square alone has L2n sqrt((3.5^2 + 1) / 7) = 1.38. The angle
// grid is nearly conformal there, which mean-value weights approach but do
// not match; 3% slack.
TEST(Parameterize, TorusStretchIsBounded) {
  expect_stretch_near_grid_chart(testing::torus({}), 1.355, 0.03);
}

Parameterization per_patch_maps_stopping_after(const SurfacePartition& partition, int rises) {
  ParameterizeOptions options;
  options.smoothing_iterations = 0;
  options.stretch_stop_after_rises = rises;
  return parameterize(partition, options);
}

// The pipeline up to the per-patch maps: no relaxation, fairing, untangling,
// tips or metrics.
QuadrangulateOptions per_patch_maps_only() {
  QuadrangulateOptions options;
  options.parameterize.smoothing_iterations = 0;
  options.fairing.iterations = 0;
  options.untangle.iterations = 0;
  options.tips.enabled = false;
  options.compute_metrics = false;
  return options;
}

bool same_charts(const Parameterization& a, const Parameterization& b) {
  if (a.charts.size() != b.charts.size()) return false;
  for (size_t q = 0; q < a.charts.size(); ++q)
    if (a.charts[q].F != b.charts[q].F || a.charts[q].UV != b.charts[q].UV) return false;
  return true;
}

// man's 194 patches: no patch's best Yoshizawa round comes after four rounds
// in a row of rising stretch, so stopping there keeps every chart bit for
// bit; stopping at the first rise loses a later best on ten of them.
TEST(Parameterize, StoppingAfterFourRisesKeepsManBestRounds) {
  QuadrangulateOptions options = per_patch_maps_only();
  options.parameterize.stretch_stop_after_rises = 0;
  const QuadrangulationResult all_rounds = quadrangulate(testing::fixture_model("man", "man.json"), options);
  ASSERT_GT(all_rounds.parameterization.charts.size(), 100u);
  EXPECT_TRUE(same_charts(per_patch_maps_stopping_after(all_rounds.partition, 4), all_rounds.parameterization));
  EXPECT_FALSE(same_charts(per_patch_maps_stopping_after(all_rounds.partition, 1), all_rounds.parameterization));
}

// The relaxation keeps each vertex's polar images and each triangle's chart
// between visits (RelaxOptions::keep_known). On man (194 patches, corners of
// valence 3 and 5, where both are used) its charts are bit for bit those of
// recomputing them at every use.
TEST(Parameterize, RelaxationKeepingImagesAndChartsMatchesRecomputingThem) {
  const QuadrangulationResult maps =
      quadrangulate(testing::fixture_model("man", "man.json"), per_patch_maps_only());
  detail::RelaxOptions recompute;
  recompute.keep_known = false;
  const Parameterization kept = detail::relax_across_patches(maps.partition, maps.parameterization);
  EXPECT_FALSE(same_charts(kept, maps.parameterization));  // the sweeps did move vertices
  const Parameterization recomputed =
      detail::relax_across_patches(maps.partition, maps.parameterization, recompute);
  EXPECT_TRUE(same_charts(kept, recomputed));
}

// The sweeps move each colour's vertices in parallel and wake the next
// sweep's in parallel. On refined_elephant (44,000 vertices, corners of
// valence 3 and 5, triangles whose corner chart is chosen by position) the
// relaxed charts are bit for bit the same on one thread as on two.
TEST(Parameterize, RelaxationIsTheSameOnOneThreadAsOnTwo) {
  const QuadrangulationResult maps = quadrangulate(
      testing::fixture_model("refined_elephant", "refined_elephant.json"), per_patch_maps_only());
  Parameterization one, two;
  tbb::task_arena(1).execute([&] { one = detail::relax_across_patches(maps.partition, maps.parameterization); });
  tbb::task_arena(2).execute([&] { two = detail::relax_across_patches(maps.partition, maps.parameterization); });
  EXPECT_FALSE(same_charts(one, maps.parameterization));  // the sweeps did move vertices
  EXPECT_TRUE(same_charts(one, two));
}

TEST(Parameterize, ReportsProgressAndCanBeCancelled) {
  const SyntheticLayout s = testing::cube_sphere({4});
  double last = -1;
  parameterize(s.partition, {}, Progress([&](const std::string&, double f) {
                 EXPECT_GE(f, last);
                 last = f;
                 return true;
               }));
  EXPECT_DOUBLE_EQ(last, 1.0);
  EXPECT_THROW(parameterize(s.partition, {}, Progress([](const std::string&, double f) { return f < 0.5; })),
               CancelledError);
}

TEST(Parameterize, RejectsAPathThatIsNotItsPatchBoundary) {
  SyntheticLayout s = testing::cube_sphere({4});
  // Cut the path short: its two patches are no longer bounded by it.
  s.partition.edge_paths[0] = {s.partition.edge_paths[0].front(), s.partition.edge_paths[0].back()};
  EXPECT_THROW(parameterize(s.partition), Error);
}

TEST(Parameterize, RejectsAReversedTriangle) {
  SyntheticLayout s = testing::cube_sphere({4});
  std::swap(s.partition.mesh.F(0, 1), s.partition.mesh.F(0, 2));
  EXPECT_THROW(parameterize(s.partition), Error);
}

// One planar layout quad, corners c0..c3 = vertices 0..3 of the unit square,
// side 0 bent through vertex 4 = (0.5, -0.1). Triangles given by the caller.
SurfacePartition bent_square(const RowMatrix3i& F) {
  SurfacePartition p;
  p.mesh.V.resize(5, 3);
  p.mesh.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, -0.1, 0;
  p.mesh.F = F;
  p.face_patch = Eigen::VectorXi::Zero(F.rows());
  p.source_face = Eigen::VectorXi::LinSpaced(F.rows(), 0, static_cast<int>(F.rows()) - 1);
  p.corner_vertex = Eigen::Vector4i(0, 1, 2, 3);
  p.edges.resize(4, 2);
  p.edges << 0, 1, 1, 2, 2, 3, 0, 3;
  p.quad_edges.resize(1, 4);
  p.quad_edges << 0, 1, 2, 3;
  p.edge_paths = {{0, 4, 1}, {1, 2}, {2, 3}, {0, 3}};
  return p;
}

TEST(Parameterize, MapsABentSquareWithInnerEdgesAcrossSides) {
  RowMatrix3i F(3, 3);
  F << 0, 4, 2, 4, 1, 2, 0, 2, 3;
  const Parameterization param = parameterize(bent_square(F));
  ASSERT_EQ(param.charts.size(), 1u);
  double area = 0;
  for (Eigen::Index t = 0; t < 3; ++t) {
    EXPECT_GT(uv_signed_area(param.charts[0], t), 0);
    area += uv_signed_area(param.charts[0], t);
  }
  EXPECT_NEAR(area, 1.0, 1e-12);
}

// Triangle (c0, vertex 4, c1) has all three corners on side 0: flat in the
// square, so the map would not be one-to-one.
TEST(Parameterize, RejectsAnInnerEdgeJoiningOneSide) {
  RowMatrix3i F(3, 3);
  F << 0, 4, 1, 0, 1, 2, 0, 2, 3;
  EXPECT_THROW(parameterize(bent_square(F)), Error);
}

// ---------------------------------------------------------- patch extents --

// One chart, the unit square mapped affinely onto a parallelogram:
// x = 3u + v, y = 2v. Its iso-lines are 3 long along u and sqrt(1 + 4) along
// v; its area is 6. A copy of one triangle pushed outside the square (as
// relaxed charts carry neighbours' triangles) must not count.
TEST(PatchExtents, OfAnAffineChartAreItsIsoLineLengths) {
  SurfacePartition partition;
  partition.mesh.V.resize(4, 3);
  partition.mesh.V << 0, 0, 0, 3, 0, 0, 4, 2, 0, 1, 2, 0;
  Parameterization param;
  PatchChart chart;
  chart.F.resize(3, 3);
  chart.F << 0, 1, 2, 0, 2, 3, 0, 1, 2;
  chart.UV.resize(3, 6);
  chart.UV << 0, 0, 1, 0, 1, 1,  //
      0, 0, 1, 1, 0, 1,          //
      1, 0, 2, 0, 2, 1;          // outside: not home here
  param.charts = {chart};
  const PatchExtent e = patch_extents(partition, param, home_triangles(param));
  EXPECT_NEAR(e.width(0, 0), 3.0, 1e-12);
  EXPECT_NEAR(e.width(0, 1), std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(e.area[0], 6.0, 1e-12);
}

// Triangles are told apart by their whole vertex ids: (0, 2, 2^21 + 5) and
// (0, 3, 5) are two triangles (packing three ids in 21 bits each, as the
// set once did, made them one key and dropped the second).
TEST(HomeTriangles, TellsApartTrianglesWithLargeVertexIds) {
  Parameterization param;
  PatchChart chart;
  chart.F.resize(3, 3);
  chart.F << 0, 2, (1 << 21) + 5,  //
      0, 3, 5,                     //
      5, 3, 0;                     // the second again, another order: not twice
  chart.UV.resize(3, 6);
  for (int k = 0; k < 3; ++k) chart.UV.row(k) << 0.1, 0.1, 0.9, 0.1, 0.1, 0.9;
  param.charts = {chart};
  const HomeTriangles home = home_triangles(param);
  ASSERT_EQ(home.size(), 2u);
  EXPECT_EQ(home[0].second, 0);
  EXPECT_EQ(home[1].second, 1);
}

// On a real layout the widths add up: over the cube sphere, every patch's
// width times its other width is about its area (near-conformal charts).
TEST(PatchExtents, OfTheCubeSphereMatchTheirAreas) {
  const SyntheticLayout s = testing::cube_sphere({12});
  const Parameterization param = parameterize(s.partition);
  const PatchExtent e = patch_extents(s.partition, param, home_triangles(param));
  for (Eigen::Index q = 0; q < e.width.rows(); ++q) {
    EXPECT_NEAR(e.width(q, 0) / e.width(q, 1), 1.0, 0.05) << "patch " << q;
    EXPECT_NEAR(e.width(q, 0) * e.width(q, 1) / e.area[q], 1.0, 0.15) << "patch " << q;
  }
}

}  // namespace
}  // namespace polypipe
