// Segment counts that follow the error (adapt.h), on exact synthetic
// partitions: where the sampled quads miss, and the counts raised there.
#include <vector>

#include <gtest/gtest.h>

#include "polypipe/adapt.h"
#include "polypipe/errors.h"
#include "polypipe/parameterize.h"
#include "polypipe/resample.h"
#include "polypipe/surface.h"
#include "synthetic_partition.h"

namespace polypipe {
namespace {

using testing::CubeSphereOptions;
using testing::SyntheticLayout;

SyntheticLayout ellipsoid() {
  CubeSphereOptions o;
  o.n = 8;
  o.radii = {1.0, 0.6, 0.3};
  return testing::cube_sphere(o);
}

Eigen::VectorXi counts_for(const SyntheticLayout& s, int target) {
  ResampleOptions o;
  o.target_quads = target;
  return chord_segment_counts(s.partition.quad_edges, path_lengths(s.partition), o);
}

double quad_count(const RowMatrix4i& quad_edges, const Eigen::VectorXi& n) {
  double total = 0;
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q) total += static_cast<double>(n[quad_edges(q, 0)]) * n[quad_edges(q, 1)];
  return total;
}

TEST(PatchMisses, FindTheQuadLiftedOffTheSurface) {
  const SyntheticLayout s = ellipsoid();
  const SurfacePartition& p = s.partition;
  ResampledMesh out = resample(p, parameterize(p), counts_for(s, 3000));
  const SurfaceQuery surface(p.mesh);
  const int num_patches = static_cast<int>(p.quad_edges.rows());
  const Eigen::MatrixX2d on = patch_misses(p.mesh, surface, out, num_patches);
  // Sampled on the surface: only the sagitta of quads a few hundredths of
  // the diagonal long (about 0.2 % of the diagonal here).
  EXPECT_LT(on.maxCoeff(), 0.004);

  // One inner vertex lifted off by 2 % of the diagonal: its quads' patch
  // misses by about that much, in both directions (near-square quads).
  const int v = out.mesh.Q(out.mesh.Q.rows() / 2, 2), patch = out.quad_patch[out.mesh.Q.rows() / 2];
  const Eigen::Vector3d outward = out.mesh.V.row(v).normalized();
  out.mesh.V.row(v) += 0.02 * bounding_box_diagonal(p.mesh.V) * outward.transpose();
  const Eigen::MatrixX2d lifted = patch_misses(p.mesh, surface, out, num_patches);
  EXPECT_GT(lifted.row(patch).maxCoeff(), 0.01);
  EXPECT_GT(lifted.row(patch).minCoeff(), 0.005);
  EXPECT_THROW(patch_misses(p.mesh, surface, out, patch), Error);
}

TEST(CountsWhereMissed, RaiseTheMissedChordAndKeepTheTotal) {
  const SyntheticLayout s = testing::cube_sphere({6});
  const RowMatrix4i& quad_edges = s.partition.quad_edges;
  const Eigen::VectorXi before = counts_for(s, 6000);
  const Eigen::VectorXi chord = chords(quad_edges, static_cast<int>(before.size()));
  const AdaptOptions options;

  Eigen::MatrixX2d misses = Eigen::MatrixX2d::Constant(quad_edges.rows(), 2, 0.2 * options.miss_distance);
  EXPECT_EQ(counts_where_missed(quad_edges, before, misses, options), before);  // nothing missed

  misses(0, 0) = 2 * options.miss_distance;  // patch 0 misses along u
  const Eigen::VectorXi after = counts_where_missed(quad_edges, before, misses, options);
  const int missed = chord[quad_edges(0, 0)];
  for (Eigen::Index e = 0; e < before.size(); ++e) {
    if (chord[e] == missed) {
      EXPECT_GT(after[e], before[e]);
      EXPECT_LE(after[e], options.max_boost * before[e] + 1);
    } else {
      EXPECT_LE(after[e], before[e]);
    }
  }
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q) {
    EXPECT_EQ(after[quad_edges(q, 0)], after[quad_edges(q, 2)]);
    EXPECT_EQ(after[quad_edges(q, 1)], after[quad_edges(q, 3)]);
  }
  // Given back to the count nearest the first (within half a chord's quads).
  EXPECT_LE(quad_count(quad_edges, after), 1.03 * quad_count(quad_edges, before));
  EXPECT_GT(quad_count(quad_edges, after), 0.97 * quad_count(quad_edges, before));

  EXPECT_THROW(counts_where_missed(quad_edges, before, misses.topRows(1), options), Error);
  AdaptOptions bad;
  bad.max_boost = 0.5;
  EXPECT_THROW(counts_where_missed(quad_edges, before, misses, bad), Error);
}

// Where no chord that was not raised can give a segment back without missing
// by more than lower_below x miss_distance, the raised chords give back what
// they added beyond the first count: the total stays within 3 % of it.
TEST(CountsWhereMissed, KeepTheTotalWhenTheOthersCannotGiveBack) {
  const SyntheticLayout s = testing::cube_sphere({6});
  const RowMatrix4i& quad_edges = s.partition.quad_edges;
  const Eigen::VectorXi before = counts_for(s, 6000);
  const AdaptOptions options;
  Eigen::MatrixX2d misses =
      Eigen::MatrixX2d::Constant(quad_edges.rows(), 2, options.lower_below * options.miss_distance);
  misses.topRows(2).setConstant(2 * options.miss_distance);  // patches 0 and 1 miss both ways
  const Eigen::VectorXi after = counts_where_missed(quad_edges, before, misses, options);
  const double first = quad_count(quad_edges, before), total = quad_count(quad_edges, after);
  EXPECT_LE(total, 1.03 * first);
  EXPECT_GE(total, 0.97 * first);
}

// A later sampling's counts start from the raised ones of the sampling before
// but give segments back until the total is that of the first sampling's
// counts, so samplings after the second do not grow the mesh.
TEST(CountsWhereMissed, LaterSamplingsGiveBackToTheFirstTotal) {
  const SyntheticLayout s = testing::cube_sphere({6});
  const RowMatrix4i& quad_edges = s.partition.quad_edges;
  const Eigen::VectorXi first = counts_for(s, 6000);
  const Eigen::VectorXi chord = chords(quad_edges, static_cast<int>(first.size()));
  Eigen::VectorXi raised = first;
  for (Eigen::Index e = 0; e < raised.size(); ++e) raised[e] += 3 * (chord[e] == chord[quad_edges(0, 0)]);
  ASSERT_GT(quad_count(quad_edges, raised), 1.05 * quad_count(quad_edges, first));
  const AdaptOptions options;
  const Eigen::MatrixX2d misses = Eigen::MatrixX2d::Constant(quad_edges.rows(), 2, 0.2 * options.miss_distance);

  EXPECT_EQ(counts_where_missed(quad_edges, raised, misses, options), raised);  // its own total: nothing to give
  const Eigen::VectorXi back = counts_where_missed(quad_edges, raised, misses, options, first);
  EXPECT_LE(quad_count(quad_edges, back), quad_count(quad_edges, first));
  EXPECT_GT(quad_count(quad_edges, back), 0.97 * quad_count(quad_edges, first));
  for (Eigen::Index e = 0; e < back.size(); ++e) EXPECT_LE(back[e], raised[e]);
}

}  // namespace
}  // namespace polypipe
