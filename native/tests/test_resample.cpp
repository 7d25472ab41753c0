// Chords, segment counts and sampling of parameterized patches into one
// welded quad mesh, on exact synthetic partitions.
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/parameterize.h"
#include "polypipe/partition.h"
#include "polypipe/resample.h"
#include "polypipe/surface.h"
#include "polypipe/topology.h"
#include "synthetic_partition.h"

namespace polypipe {
namespace {

using testing::CubeSphereOptions;
using testing::SyntheticLayout;
using testing::TorusOptions;

SyntheticLayout ellipsoid(int n) {
  CubeSphereOptions o;
  o.n = n;
  o.radii = {1.0, 0.6, 0.3};
  return testing::cube_sphere(o);
}

ResampleOptions quads(int target) {
  ResampleOptions o;
  o.target_quads = target;
  return o;
}

// Every chord's edges, as sets, for checking their sizes.
std::vector<std::set<int>> chord_members(const Eigen::VectorXi& chord) {
  std::vector<std::set<int>> members(chord.maxCoeff() + 1);
  for (Eigen::Index e = 0; e < chord.size(); ++e) members[chord[e]].insert(static_cast<int>(e));
  return members;
}

void expect_opposite_sides_equal(const RowMatrix4i& quad_edges, const Eigen::VectorXi& per_edge) {
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q) {
    EXPECT_EQ(per_edge[quad_edges(q, 0)], per_edge[quad_edges(q, 2)]) << "quad " << q;
    EXPECT_EQ(per_edge[quad_edges(q, 1)], per_edge[quad_edges(q, 3)]) << "quad " << q;
  }
}

// #corners + sum over edges (n_e - 1) + sum over quads (n_u - 1)(n_v - 1):
// the count of a welded mesh in which no shared point is made twice.
int expected_vertex_count(const SurfacePartition& p, const Eigen::VectorXi& segments) {
  int count = static_cast<int>(p.corner_vertex.size());
  for (Eigen::Index e = 0; e < segments.size(); ++e) count += segments[e] - 1;
  for (Eigen::Index q = 0; q < p.quad_edges.rows(); ++q)
    count += (segments[p.quad_edges(q, 0)] - 1) * (segments[p.quad_edges(q, 1)] - 1);
  return count;
}

double max_distance_to_surface(const TriMesh& surface, const RowMatrix3d& points) {
  const SurfaceQuery query(surface);
  double worst = 0;
  for (Eigen::Index v = 0; v < points.rows(); ++v)
    worst = std::max(worst, (query.closest_point(points.row(v).transpose()).position -
                             points.row(v).transpose()).norm());
  return worst;
}

double mean_edge_length(const QuadMesh& m) {
  double sum = 0;
  for (Eigen::Index q = 0; q < m.Q.rows(); ++q)
    for (int k = 0; k < 4; ++k) sum += (m.V.row(m.Q(q, k)) - m.V.row(m.Q(q, (k + 1) % 4))).norm();
  return sum / (4.0 * m.Q.rows());
}

// The whole stage on one layout: valid, welded, on the surface, close to it.
// Every output vertex lies on the input, so the distance between the two is
// the sagitta of output faces over the curved input: d^2 k / 8 for a chord
// of length d and curvature k. Bounded by h^2 k_max (chords up to 2.8 h, h
// the mean edge length), with k_max the surface's largest curvature; the
// input's own faceting is smaller (finer input).
void expect_good_resampling(const SyntheticLayout& s, int target_quads, double max_curvature) {
  const SurfacePartition& p = s.partition;
  const Eigen::VectorXi segments = chord_segment_counts(p.quad_edges, path_lengths(p), quads(target_quads));
  const ResampledMesh out = resample(p, parameterize(p), segments);
  const QuadMesh& m = out.mesh;

  const ValidityReport valid = validity(m, s.genus);
  EXPECT_TRUE(valid.valid()) << "closed " << valid.closed << " manifold " << valid.manifold << " oriented "
                             << valid.oriented << " genus " << valid.genus << " inverted "
                             << valid.inverted_quads;
  EXPECT_EQ(m.V.rows(), expected_vertex_count(p, segments));
  EXPECT_EQ(analyze_topology(m.Q, static_cast<int>(m.V.rows())).num_vertices, m.V.rows());
  EXPECT_NEAR(static_cast<double>(m.Q.rows()), target_quads, 0.15 * target_quads);
  EXPECT_EQ(out.quad_patch.size(), m.Q.rows());

  const QuadQualityResult quality = quad_quality(m);
  EXPECT_EQ(quality.inverted_quads, 0);
  EXPECT_GT(quality.min_scaled_jacobian, 0.0);

  EXPECT_LT(max_distance_to_surface(p.mesh, m.V), 1e-9);
  SurfaceDistanceOptions d;
  d.samples = 20000;
  const SurfaceDistanceResult distance = surface_distance(p.mesh, m, d);
  const StretchResult stretch = quad_mesh_stretch(m);
  const double h = mean_edge_length(m);
  const double sagitta_scale = h * h * max_curvature;
  std::printf("quads %d (target %d), vertices %d, Hausdorff %.2e of diagonal = %.3f h^2 k_max, "
              "min scaled Jacobian %.3f, mean |angle - 90| %.2f, quad L2n %.4f\n",
              static_cast<int>(m.Q.rows()), target_quads, static_cast<int>(m.V.rows()),
              distance.hausdorff_relative, distance.hausdorff / sagitta_scale, quality.min_scaled_jacobian,
              quality.mean_angle_deviation, stretch.l2_normalized);
  EXPECT_LT(distance.hausdorff, sagitta_scale);
}

// ---------------------------------------------------------------- chords --

TEST(Chords, CubeHasThreeChordsOfFourEdges) {
  const SyntheticLayout s = testing::cube_sphere({2});
  const Eigen::VectorXi chord = chords(s.partition.quad_edges, 12);
  const auto members = chord_members(chord);
  ASSERT_EQ(members.size(), 3u);
  for (const auto& m : members) EXPECT_EQ(m.size(), 4u);
  expect_opposite_sides_equal(s.partition.quad_edges, chord);
}

TEST(Chords, FourByFourTorusHasEightChordsOfFourEdges) {
  const SyntheticLayout s = testing::torus({});
  const Eigen::VectorXi chord = chords(s.partition.quad_edges, 32);
  const auto members = chord_members(chord);
  ASSERT_EQ(members.size(), 8u);
  for (const auto& m : members) EXPECT_EQ(m.size(), 4u);
  expect_opposite_sides_equal(s.partition.quad_edges, chord);
}

TEST(Chords, RejectsEdgeIndicesOutOfRange) {
  const SyntheticLayout s = testing::cube_sphere({2});
  EXPECT_THROW(chords(s.partition.quad_edges, 11), Error);
}

// --------------------------------------------------------- chord widths --

// Every chord of the cube runs through four faces; one face 4 wide along its
// side 0 (the rest 1 wide, all of area 1) makes that chord sqrt(2) wide, the
// geometric mean, and leaves the other chords at 1.
TEST(ChordWidths, AreAreaWeightedGeometricMeansOverTheChord) {
  const SyntheticLayout s = testing::cube_sphere({2});
  const RowMatrix4i& quad_edges = s.partition.quad_edges;
  PatchExtent extents;
  extents.width = RowMatrix2d::Ones(6, 2);
  extents.area = Eigen::VectorXd::Ones(6);
  extents.width(0, 0) = 4;
  const Eigen::VectorXd w = chord_widths(quad_edges, extents, Eigen::VectorXd::Ones(12));
  const Eigen::VectorXi chord = chords(quad_edges, 12);
  for (int e = 0; e < 12; ++e)
    EXPECT_NEAR(w[e], chord[e] == chord[quad_edges(0, 0)] ? std::sqrt(2.0) : 1.0, 1e-12) << "edge " << e;

  // Area weights: the wide face counting three times makes it 4^(3/6) = 2.
  extents.area[0] = 3;
  EXPECT_NEAR(chord_widths(quad_edges, extents, Eigen::VectorXd::Ones(12))[quad_edges(0, 0)], 2.0, 1e-12);
}

TEST(ChordWidths, FallBackOnTheEdgeLengthsWhereNothingWasMeasured) {
  const SyntheticLayout s = testing::cube_sphere({2});
  PatchExtent extents;
  extents.width = RowMatrix2d::Zero(6, 2);
  extents.area = Eigen::VectorXd::Zero(6);
  const Eigen::VectorXd lengths = path_lengths(s.partition);
  const Eigen::VectorXd w = chord_widths(s.partition.quad_edges, extents, lengths);
  const Eigen::VectorXi chord = chords(s.partition.quad_edges, 12);
  for (const auto& members : chord_members(chord)) {
    double mean = 0;
    for (int e : members) mean += lengths[e] / members.size();
    for (int e : members) EXPECT_NEAR(w[e], mean, 1e-12);
  }
  extents.area.resize(5);
  EXPECT_THROW(chord_widths(s.partition.quad_edges, extents, lengths), Error);
}

// ------------------------------------------------------- group widths --

// A model 200 times the size of the others (CGAL's armadillo beside the man)
// must not set the group's proportions: only shapes count, in the
// reference's units.
TEST(GroupChordWidths, AreScaleFreeQuadraticMeansInTheReferencesUnits) {
  Eigen::VectorXd small(3), big(3), other(3);
  small << 1, 2, 4;
  big = 200 * small;
  other << 4, 2, 1;
  const Eigen::VectorXd same = group_chord_widths({small, big}, 0);
  for (int e = 0; e < 3; ++e) EXPECT_NEAR(same[e], small[e], 1e-12);
  EXPECT_NEAR(group_chord_widths({small, big}, 1)[2], 800.0, 1e-9);
  // Mirrored proportions: the chords where either model is wide stay wider
  // than the geometric mean (2) would make them, sqrt((1 + 16) / 2).
  const Eigen::VectorXd mixed = group_chord_widths({small, 100 * other}, 0);
  EXPECT_NEAR(mixed[0], std::sqrt(8.5), 1e-12);
  EXPECT_NEAR(mixed[1], 2.0, 1e-12);
  EXPECT_NEAR(mixed[2], std::sqrt(8.5), 1e-12);
  EXPECT_THROW(group_chord_widths({small, Eigen::VectorXd::Ones(2)}, 0), Error);
  EXPECT_THROW(group_chord_widths({small, -small}, 0), Error);
  EXPECT_THROW(group_chord_widths({small}, 1), Error);
}

// ------------------------------------------------------- segment counts --

TEST(ChordSegmentCounts, HitTheQuadTargetAndAgreeOnOppositeSides) {
  for (const SyntheticLayout& s : {testing::cube_sphere({8}), ellipsoid(8), testing::torus({})})
    for (int target : {100, 2000, 20000}) {
      const Eigen::VectorXi n = chord_segment_counts(s.partition.quad_edges, path_lengths(s.partition),
                                                     quads(target));
      expect_opposite_sides_equal(s.partition.quad_edges, n);
      long total = 0;
      for (Eigen::Index q = 0; q < s.partition.quad_edges.rows(); ++q)
        total += static_cast<long>(n[s.partition.quad_edges(q, 0)]) * n[s.partition.quad_edges(q, 1)];
      EXPECT_NEAR(static_cast<double>(total), target, 0.15 * target) << "genus " << s.genus;
    }
}

TEST(ChordSegmentCounts, FollowTheTargetEdgeLength) {
  const SyntheticLayout s = ellipsoid(8);
  const Eigen::VectorXd lengths = path_lengths(s.partition);
  ResampleOptions o;
  o.target_edge_length = 0.05;
  const Eigen::VectorXi n = chord_segment_counts(s.partition.quad_edges, lengths, o);
  const Eigen::VectorXi chord = chords(s.partition.quad_edges, static_cast<int>(lengths.size()));
  for (const auto& members : chord_members(chord)) {
    double mean = 0;
    for (int e : members) mean += lengths[e] / members.size();
    for (int e : members) EXPECT_EQ(n[e], std::max(1L, std::lround(mean / 0.05)));
  }
}

TEST(ChordSegmentCounts, AreAtLeastOne) {
  const SyntheticLayout s = testing::cube_sphere({2});
  const Eigen::VectorXi n = chord_segment_counts(s.partition.quad_edges, path_lengths(s.partition), quads(1));
  EXPECT_EQ(n.minCoeff(), 1);
  EXPECT_EQ(n.maxCoeff(), 1);
  EXPECT_THROW(chord_segment_counts(s.partition.quad_edges, path_lengths(s.partition), quads(0)), Error);
}

// -------------------------------------------------------------- resample --

// Inputs finer than the outputs, so the Hausdorff distance is mostly the
// output's own sagitta (see expect_good_resampling).
TEST(Resample, CubeSphereIsWeldedClosedGenusZeroAndOnTheSurface) {
  expect_good_resampling(testing::cube_sphere({32}), 2000, 1.0);
}

TEST(Resample, JitteredCubeSphereIsWeldedClosedGenusZeroAndOnTheSurface) {
  CubeSphereOptions o;
  o.n = 24;
  o.jitter = 0.2;
  o.seed = 3;
  expect_good_resampling(testing::cube_sphere(o), 1500, 1.0);
}

TEST(Resample, EllipsoidIsWeldedClosedGenusZeroAndOnTheSurface) {
  // Largest curvature a / c^2 at the ends of the long axis.
  expect_good_resampling(ellipsoid(32), 2000, 1.0 / (0.3 * 0.3));
}

TEST(Resample, TorusIsWeldedClosedGenusOneAndOnTheSurface) {
  TorusOptions o;
  o.n = 24;
  // Largest curvature 1 / r around the tube.
  expect_good_resampling(testing::torus(o), 2000, 1.0 / o.minor_radius);
}

TEST(Resample, CoarserThanTheLayoutIsStillValid) {
  const SyntheticLayout s = testing::cube_sphere({4});
  const ResampledMesh out = resample(s.partition, parameterize(s.partition), Eigen::VectorXi::Ones(12));
  EXPECT_EQ(out.mesh.Q.rows(), 6);
  EXPECT_EQ(out.mesh.V.rows(), 8);
  EXPECT_TRUE(validity(out.mesh, 0).valid());
}

// Sampling the construction's own grid charts at the grid's resolution must
// give back the grid: a known answer for point location and numbering.
TEST(Resample, GridChartsAtGridResolutionReproduceTheGrid) {
  const SyntheticLayout s = testing::torus({});
  Parameterization grid;
  grid.charts = s.grid_charts;
  const ResampledMesh out = resample(s.partition, grid, Eigen::VectorXi::Constant(32, 8));
  ASSERT_EQ(out.mesh.V.rows(), s.partition.mesh.V.rows());
  ASSERT_EQ(out.mesh.Q.rows(), s.partition.mesh.F.rows() / 2);
  const SurfaceQuery query(s.partition.mesh);
  for (Eigen::Index v = 0; v < out.mesh.V.rows(); ++v) {
    const SurfacePoint at = query.closest_point(out.mesh.V.row(v).transpose());
    const Eigen::Vector3i corners = s.partition.mesh.F.row(at.face);
    double nearest = 1e300;
    for (int c = 0; c < 3; ++c)
      nearest = std::min(nearest, (s.partition.mesh.V.row(corners[c]) - out.mesh.V.row(v)).norm());
    EXPECT_LT(nearest, 1e-12) << "vertex " << v;
  }
}

TEST(Resample, RejectsUnequalCountsOnOppositeSides) {
  const SyntheticLayout s = testing::cube_sphere({4});
  Eigen::VectorXi n = Eigen::VectorXi::Constant(12, 3);
  n[s.partition.quad_edges(0, 0)] = 4;
  EXPECT_THROW(resample(s.partition, parameterize(s.partition), n), Error);
}

TEST(Resample, RejectsMismatchedSizes) {
  const SyntheticLayout s = testing::cube_sphere({4});
  const Parameterization param = parameterize(s.partition);
  EXPECT_THROW(resample(s.partition, param, Eigen::VectorXi::Constant(11, 2)), Error);
  Parameterization fewer = param;
  fewer.charts.pop_back();
  EXPECT_THROW(resample(s.partition, fewer, Eigen::VectorXi::Constant(12, 2)), Error);
}

}  // namespace
}  // namespace polypipe
