#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <tbb/task_arena.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "polypipe/pipeline.h"
#include "polypipe/surface.h"
#include "polypipe/untangle.h"
#include "../core/src/quad_neighbourhood.h"
#include "morph_alignment.h"
#include "planar_grid.h"
#include "test_data.h"

namespace polypipe {
namespace {

using testing::expect_moved_within_plane;
using testing::planar_grid;
using testing::PlanarGrid;

TEST(Untangle, FoldedGridInThePlane) {
  PlanarGrid g = planar_grid(6);
  // Three vertices pushed past their diagonal neighbours: darts and folds.
  g.quads.V.row(g.id(2, 2)) << 3.4, 3.3, 0;
  g.quads.V.row(g.id(3, 2)) << 3.2, 2.1, 0;
  g.quads.V.row(g.id(3, 4)) << 3.5, 3.4, 0;
  const QuadQualityResult before = quad_quality(g.quads);
  ASSERT_GT(before.inverted_quads, 2);
  const QuadMesh start = g.quads;
  const SurfaceQuery plane(g.plane);
  UntangleOptions o;
  o.sample_drift = 10;  // about untangling here, not about staying near the samples
  const UntangleResult r = untangle_quad_mesh(plane, g.quads, g.fixed, o);
  const QuadQualityResult after = quad_quality(g.quads);
  EXPECT_GT(r.moves, 0);
  EXPECT_EQ(after.inverted_quads, 0);
  EXPECT_GE(after.min_scaled_jacobian, o.target);
  EXPECT_EQ(r.poor_after, 0);
  EXPECT_LT(r.worst_before, 0);
  EXPECT_NEAR(r.worst_after, after.min_scaled_jacobian, 1e-12);
  expect_moved_within_plane(g, start);
  // Deterministic: the same input gives the same vertices.
  QuadMesh again = start;
  untangle_quad_mesh(plane, again, g.fixed, o);
  EXPECT_EQ(again.V, g.quads.V);
}

TEST(Untangle, LeavesGoodQuadsAlone) {
  PlanarGrid g = planar_grid(5);
  g.quads.V.row(g.id(2, 2)) << 2.2, 1.9, 0;  // a little off, still well above the target
  const QuadMesh start = g.quads;
  const SurfaceQuery plane(g.plane);
  const UntangleResult r = untangle_quad_mesh(plane, g.quads, g.fixed);
  EXPECT_EQ(r.moves, 0);
  EXPECT_EQ(g.quads.V, start.V);
}

// The half-way blend with another mesh of the same quads counts too: here
// the other one's vertex sits far past its diagonal neighbour, so the blend
// folds while this mesh alone is a perfect grid.
TEST(Untangle, HalfWayBlendIsUntangledAsWell) {
  PlanarGrid g = planar_grid(6);
  RowMatrix3d other = g.quads.V;
  other.row(g.id(3, 3)) << 4.6, 4.5, 0;
  const SurfaceQuery plane(g.plane);
  const auto blend_inverted = [&] {
    QuadMesh half = g.quads;
    half.V = 0.5 * (g.quads.V + other);
    return quad_quality(half).inverted_quads;
  };
  ASSERT_GT(blend_inverted(), 0);
  ASSERT_EQ(quad_quality(g.quads).inverted_quads, 0);
  UntangleOptions o;
  o.sample_drift = 10;
  const UntangleResult r = untangle_quad_mesh(plane, g.quads, g.fixed, o, {other});
  EXPECT_LT(r.worst_before, 0);
  EXPECT_GT(r.worst_after, 0);
  EXPECT_EQ(blend_inverted(), 0);
  EXPECT_EQ(quad_quality(g.quads).inverted_quads, 0);
  // Without the blend in the objective nothing would move.
  QuadMesh alone = planar_grid(6).quads;
  EXPECT_EQ(untangle_quad_mesh(plane, alone, g.fixed, o).moves, 0);
}

// In the group pass a model's blend folds at one vertex while the model
// itself is a perfect grid: the blend's fold may not open by folding the
// model (it did, one quad of a inverted, before moves were held to the
// mesh's own count too), and both end with no inverted quad, nor has their
// half-way blend.
TEST(Untangle, CompatibleGroupOpensTheBlendNotByFoldingAModel) {
  PlanarGrid a = planar_grid(8);
  QuadMesh b = a.quads;
  b.V.row(a.id(2, 2)) << 4.6, 4.5, 0;
  const SurfaceQuery plane(a.plane);
  const auto inverted = [&](const RowMatrix3d& V) {
    QuadMesh m = a.quads;
    m.V = V;
    return quad_quality(m).inverted_quads;
  };
  ASSERT_GT(inverted(0.5 * (a.quads.V + b.V)), 0);
  ASSERT_EQ(inverted(a.quads.V), 0);
  const QuadMesh start = a.quads;
  UntangleOptions o;
  o.sample_drift = 10;
  std::vector<QuadMesh*> meshes = {&a.quads, &b};
  const std::vector<UntangleResult> r = untangle_compatible({&plane, &plane}, meshes, 0, a.fixed, o);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_LT(r[0].worst_before, 0);
  EXPECT_GE(r[0].worst_after, r[0].worst_before);
  EXPECT_GT(r[1].worst_after, 0);
  EXPECT_EQ(inverted(a.quads.V), 0);
  EXPECT_EQ(inverted(b.V), 0);
  EXPECT_EQ(inverted(0.5 * (a.quads.V + b.V)), 0);
  expect_moved_within_plane(a, start);
}

// Two humanoids, faired only: the group pass on real surfaces opens quads of
// their half-way blend without inverting more of either model's own, keeps
// the moved vertices on their own surfaces and takes no quad further off it
// than the quads were or than the guards allow (the searches remember the
// surface distances about each vertex until one of its vertices moves).
TEST(Untangle, CompatibleHumanoidsOpenTheBlendOnTheirSurfaces) {
  std::vector<ModelInput> models;
  for (const std::string name : {"armadillo", "homer"})
    models.push_back(testing::fixture_model(name, "humanoid/" + name + ".json"));
  QuadrangulateOptions options;
  options.resample.target_quads = 2000;
  options.parameterize.smoothing_iterations = 5;
  options.untangle.iterations = 0;  // the group pass runs below
  options.tips.enabled = false;
  options.compute_metrics = false;
  std::vector<QuadrangulationResult> results = quadrangulate_compatible(models, 1, options);
  std::vector<const SurfaceQuery*> surfaces;
  std::vector<QuadMesh*> meshes;
  for (QuadrangulationResult& r : results) {
    surfaces.push_back(r.polypipe.surface.get());
    meshes.push_back(&r.quads.mesh);
  }
  std::vector<char> fixed(meshes[1]->V.rows(), 0);
  std::fill_n(fixed.begin(), results[1].partition.corner_vertex.size(), 1);
  const auto inverted = [&](const RowMatrix3d& V) {
    QuadMesh m = *meshes[1];
    m.V = V;
    return quad_quality(m).inverted_quads;
  };
  const auto onto_reference = [&](const RowMatrix3d& V) {
    const Eigen::Matrix4d M = Eigen::umeyama(V.transpose(), meshes[1]->V.transpose(), true);
    return RowMatrix3d((V * M.topLeftCorner<3, 3>().transpose()).rowwise() + M.topRightCorner<3, 1>().transpose());
  };
  const auto blend_inverted = [&] {
    return inverted(0.5 * (testing::aligned_onto(meshes[0]->V, meshes[1]->V) + testing::aligned_onto(meshes[1]->V, meshes[1]->V)));
  };
  // Farthest quad centre or edge midpoint from the surface, and the longest edge.
  const auto off_surface = [&](size_t i) {
    const QuadMesh& m = *meshes[i];
    double far = 0, longest = 0;
    for (Eigen::Index q = 0; q < m.Q.rows(); ++q) {
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d a = m.V.row(m.Q(q, k)).transpose(), b = m.V.row(m.Q(q, (k + 1) % 4)).transpose();
        centre += a / 4;
        longest = std::max(longest, (b - a).norm());
        far = std::max(far, surfaces[i]->closest_point(0.5 * (a + b)).distance);
      }
      far = std::max(far, surfaces[i]->closest_point(centre).distance);
    }
    return std::make_pair(far, longest);
  };
  const std::vector<int> own_before = {inverted(meshes[0]->V), inverted(meshes[1]->V)};
  const int blend_before = blend_inverted();
  ASSERT_GT(blend_before, 0);  // else this test no longer tests anything
  const std::vector<std::pair<double, double>> gap_before = {off_surface(0), off_surface(1)};
  const std::vector<RowMatrix3d> faired = {meshes[0]->V, meshes[1]->V};

  const UntangleOptions o;
  const std::vector<UntangleResult> u = untangle_compatible(surfaces, meshes, 1, fixed, o);
  ASSERT_EQ(u.size(), 2u);
  EXPECT_LT(blend_inverted(), blend_before);
  for (size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(results[i].polypipe.model);
    EXPECT_GT(u[i].moves, 0);
    EXPECT_GE(u[i].worst_after, u[i].worst_before);
    EXPECT_LE(inverted(meshes[i]->V), own_before[i]);
    const auto [far, longest] = off_surface(i);
    EXPECT_LE(far, std::max(gap_before[i].first, 2 * o.surface_gap * std::max(longest, gap_before[i].second)));
    const double diagonal = bounding_box_diagonal(models[i].mesh.V);
    for (Eigen::Index v = 0; v < faired[i].rows(); ++v)
      if (faired[i].row(v) != meshes[i]->V.row(v))
        EXPECT_LT(surfaces[i]->closest_point(meshes[i]->V.row(v).transpose()).distance, 1e-9 * diagonal) << v;
  }
}

TEST(Untangle, RejectsBadArguments) {
  PlanarGrid g = planar_grid(2);
  const SurfaceQuery plane(g.plane);
  EXPECT_THROW(untangle_quad_mesh(plane, g.quads, std::vector<char>(3, 0)), Error);
  EXPECT_THROW(untangle_quad_mesh(plane, g.quads, g.fixed, {}, {RowMatrix3d::Zero(2, 3)}), Error);
  UntangleOptions o;
  o.directions = 2;
  EXPECT_THROW(untangle_quad_mesh(plane, g.quads, g.fixed, o), Error);
  o = {};
  o.unfold_rings = -1;
  EXPECT_THROW(untangle_quad_mesh(plane, g.quads, g.fixed, o), Error);
}

// A CGAL model quadrangulated at `quads` without untangling (measured with
// `samples` per surface), and its poly-pipe corners as fixed flags.
struct Faired {
  ModelInput model;
  QuadrangulateOptions options;
  QuadrangulationResult result;
  std::vector<char> fixed;
};

Faired without_untangling(const std::string& name, int quads, int samples) {
  Faired f;
  f.model = testing::fixture_model(name, name + ".json");
  f.options.resample.target_quads = quads;
  f.options.distance.samples = samples;
  f.options.untangle.iterations = 0;
  f.options.tips.enabled = false;  // the state untangling starts from
  f.options.turn_back.passes = 0;
  f.result = quadrangulate(f.model, f.options);
  f.fixed.assign(f.result.quads.mesh.V.rows(), 0);
  std::fill_n(f.fixed.begin(), f.result.partition.corner_vertex.size(), 1);
  return f;
}

// How many of the first `corners` vertices (the poly-pipe corners) moved
// from `start` to `now`; each no further than UntangleOptions::corner_slide
// times its mean edge length in `start`.
int corners_slid(const QuadMesh& start, const QuadMesh& now, Eigen::Index corners) {
  const std::vector<std::vector<int>> quads_of = detail::quads_of_vertices(start);
  int moved = 0;
  for (Eigen::Index c = 0; c < corners; ++c) {
    const double edge = detail::mean_edge_length(start, static_cast<int>(c), quads_of[c]);
    const double shift = (now.V.row(c) - start.V.row(c)).norm();
    moved += shift > 0;
    EXPECT_LE(shift, UntangleOptions{}.corner_slide * edge) << "corner " << c;
  }
  return moved;
}

// CGAL's man at 8000 quads, where fairing leaves about fifty inverted quads
// (fingers, armpit, toes): untangling leaves at most one in 2000 (three,
// slivers that would open only by turning over; none with the old objective,
// which turned them over; the target is none), leaves no more quads turned
// over than it was given (judged by the surface normals where the vertices
// are now; 36 -> 41 when they were those where the vertices had been), never
// lowers the minimum scaled Jacobian,
// keeps the poly-pipe corners (but a few that polishing releases at slivers
// left near 0) and costs no fidelity beyond sampling noise.
TEST(Untangle, ManAt8000QuadsKeepsAlmostNoInvertedQuad) {
  Faired f = without_untangling("man", 8000, 100000);
  const ModelInput& model = f.model;
  QuadrangulationResult& r = f.result;
  const QualityReport before = r.metrics;
  ASSERT_GT(before.quads.inverted_quads, 10);  // else this test no longer tests anything
  const QuadMesh faired = r.quads.mesh;

  const Eigen::Index corners = r.partition.corner_vertex.size();
  const UntangleResult u = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed);
  const QualityReport after = measure(model.mesh, r, f.options.distance);

  EXPECT_LE(after.quads.inverted_quads, 0.0005 * faired.Q.rows());
  EXPECT_LE(u.turned_over_after, u.turned_over_before);
  EXPECT_LE(after.facing.turned_over_quads, 45);
  EXPECT_GE(after.quads.min_scaled_jacobian, before.quads.min_scaled_jacobian);
  EXPECT_GE(u.worst_after, u.worst_before);
  EXPECT_LE(after.distance.hausdorff_relative, 1.02 * before.distance.hausdorff_relative);
  EXPECT_LE(after.distance.rms_relative, 1.02 * before.distance.rms_relative);
  EXPECT_EQ(r.quads.mesh.Q, faired.Q);
  EXPECT_LE(corners_slid(faired, r.quads.mesh, corners), 4);  // released at the slivers polished
  // Moved vertices are on the input surface (the samples themselves sit on the partition's refined copy).
  const double diagonal = bounding_box_diagonal(model.mesh.V);
  for (Eigen::Index v = 0; v < faired.V.rows(); ++v)
    if (faired.V.row(v) != r.quads.mesh.V.row(v))
      EXPECT_LT(r.polypipe.surface->closest_point(r.quads.mesh.V.row(v).transpose()).distance, 1e-9 * diagonal) << v;
}

// CGAL's man at 9000 quads: quads turned over on the surface (metrics.h,
// surface_facing) at the fingers, the armpits, the ears and the toes, most of
// them already in the sampled grid. Fairing turns none over (measured 37
// sampled, 22 faired), untangling, which judges the facing where the
// vertices are now, takes them further down (14; 38 in all before), and
// leaves at most one quad inverted (as before) at no cost in fidelity.
TEST(Untangle, ManAt9000QuadsTurnsFewQuadsOver) {
  Faired f = without_untangling("man", 9000, 100000);
  QuadrangulationResult& r = f.result;
  const QualityReport faired = r.metrics;
  EXPECT_LE(faired.facing.turned_over_quads, 25);
  const UntangleResult u = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed);
  const QualityReport after = measure(f.model.mesh, r, f.options.distance);
  EXPECT_EQ(u.turned_over_before, faired.facing.turned_over_quads);
  EXPECT_LT(after.facing.turned_over_quads, faired.facing.turned_over_quads);
  EXPECT_LE(after.facing.turned_over_quads, 16);
  EXPECT_LE(after.quads.inverted_quads, 1);
  EXPECT_LE(after.distance.hausdorff_relative, 1.02 * faired.distance.hausdorff_relative);
  EXPECT_LE(after.distance.rms_relative, 1.02 * faired.distance.rms_relative);
}

// CGAL's refined_elephant at 8000 quads: the sweeps alone leave one quad
// inverted (of 22 after fairing); re-embedding the rings round it and, last,
// letting poly-pipe corners slide opens it, turning no quad over. (This was bunny00 until its fixture became
// an artist's skeleton, data/skeletons/bunny00.json, whose sweeps leave no
// inverted quad at 8000 quads.)
TEST(Untangle, RefinedElephantAt8000QuadsKeepsNoInvertedQuad) {
  Faired f = without_untangling("refined_elephant", 8000, 100000);
  QuadrangulationResult& r = f.result;
  const QualityReport faired = r.metrics;
  const QuadMesh start = r.quads.mesh;
  const std::vector<char>& fixed = f.fixed;

  UntangleOptions without;
  without.unfold_rings = 0;  // the sweeps alone
  without.corner_slide = 0;
  without.polish = 0;
  untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, fixed, without);
  ASSERT_GE(quad_quality(r.quads.mesh).inverted_quads, 1);  // else this test no longer tests anything

  r.quads.mesh = start;
  const UntangleResult u = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, fixed);
  const QualityReport after = measure(f.model.mesh, r, f.options.distance);
  EXPECT_EQ(after.quads.inverted_quads, 0);
  EXPECT_LE(after.facing.turned_over_quads, faired.facing.turned_over_quads);
  EXPECT_GT(u.worst_after, 0);
  EXPECT_EQ(r.quads.mesh.Q, start.Q);
  EXPECT_LE(after.distance.hausdorff_relative, 1.03 * faired.distance.hausdorff_relative);
  EXPECT_LE(after.distance.rms_relative, 1.01 * faired.distance.rms_relative);
}

// CGAL's elephant at 10,000 quads: after sweeps and unfolding, one sliver
// stays folded at a valence-3 poly-pipe corner whose two patch boundaries
// leave it in nearly one direction; with the corner fixed nothing opens it.
// Released, the corner gives way by a small part of an edge and the sliver
// opens; every other corner stays put.
TEST(Untangle, ElephantAt10000QuadsReleasesACornerToOpenASliver) {
  Faired f = without_untangling("elephant", 10000, 100000);
  QuadrangulationResult& r = f.result;
  const QualityReport faired = r.metrics;
  const QuadMesh start = r.quads.mesh;
  const Eigen::Index corners = r.partition.corner_vertex.size();

  UntangleOptions kept;
  kept.corner_slide = 0;
  untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed, kept);
  const QuadQualityResult with_fixed = quad_quality(r.quads.mesh);
  ASSERT_GE(with_fixed.inverted_quads, 1);  // else this test no longer tests anything
  bool at_corner = false;
  for (Eigen::Index q = 0; q < start.Q.rows(); ++q)
    if (with_fixed.per_quad_scaled_jacobian[q] < 0)
      for (int k = 0; k < 4; ++k) at_corner |= r.quads.mesh.Q(q, k) < corners;
  ASSERT_TRUE(at_corner);

  r.quads.mesh = start;
  const UntangleResult u = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed);
  const QualityReport after = measure(f.model.mesh, r, f.options.distance);
  EXPECT_EQ(after.quads.inverted_quads, 0);
  EXPECT_GT(u.worst_after, 0);
  EXPECT_EQ(r.quads.mesh.Q, start.Q);
  const int moved = corners_slid(start, r.quads.mesh, corners);
  EXPECT_GE(moved, 1);
  EXPECT_LE(moved, 4);  // the released corners only
  EXPECT_LE(after.distance.hausdorff_relative, 1.03 * faired.distance.hausdorff_relative);
  EXPECT_LE(after.distance.rms_relative, 1.01 * faired.distance.rms_relative);
}

// CGAL's refined_elephant at 10,000 quads: its poor quads lie in a few
// places far apart, whose regions the sweeps search side by side (on two
// threads); the quads are bit for bit those of the sweeps in index order,
// with as many sweeps and moves.
TEST(Untangle, RefinedElephantRegionsSideBySideMoveAsInIndexOrder) {
  Faired f = without_untangling("refined_elephant", 10000, 1000);
  QuadrangulationResult& r = f.result;
  QuadMesh in_order = r.quads.mesh;
  UntangleOptions serial;
  serial.regions_in_parallel = false;
  const UntangleResult a = untangle_quad_mesh(*r.polypipe.surface, in_order, f.fixed, serial);
  UntangleResult b;
  tbb::task_arena(2).execute([&] { b = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed); });
  EXPECT_EQ(a.sweeps_side_by_side, 0);
  EXPECT_GE(b.sweeps_side_by_side, 3);  // else this test no longer tests anything
  EXPECT_GT(a.moves, 100);
  EXPECT_EQ(b.moves, a.moves);
  EXPECT_EQ(b.sweeps, a.sweeps);
  EXPECT_TRUE(r.quads.mesh.V == in_order.V);  // bit for bit
}

// At 9000 quads the sweeps, the re-embedding, the released corners and the
// trade each left one quad of man (at a finger), armadillo and camel
// inverted: a sliver stalled at a scaled Jacobian just below 0, which rises
// only by steps finer than 1/64 of an edge, by gains below 1e-3 or with a
// poly-pipe corner of a quad beside it that is not inverted. Polishing
// (UntangleOptions::polish) opens it, turns no more quads over, leaves the
// smallest scaled Jacobian above 0 and costs no fidelity.
// `without` is untangling without the step that opens it.
void expect_untangling_opens_the_last_sliver(const std::string& name, int quads, const UntangleOptions& without) {
  Faired f = without_untangling(name, quads, 100000);
  QuadrangulationResult& r = f.result;
  const QuadMesh start = r.quads.mesh;

  untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed, without);
  const QualityReport before = measure(f.model.mesh, r, f.options.distance);
  ASSERT_GE(before.quads.inverted_quads, 1);  // else this test no longer tests anything

  r.quads.mesh = start;
  const UntangleResult u = untangle_quad_mesh(*r.polypipe.surface, r.quads.mesh, f.fixed);
  const QualityReport after = measure(f.model.mesh, r, f.options.distance);
  EXPECT_EQ(after.quads.inverted_quads, 0);
  EXPECT_GT(u.worst_after, 0);
  EXPECT_GT(after.quads.min_scaled_jacobian, before.quads.min_scaled_jacobian);
  EXPECT_LE(after.facing.turned_over_quads, before.facing.turned_over_quads);
  EXPECT_EQ(r.quads.mesh.Q, start.Q);
  EXPECT_LE(after.distance.hausdorff_relative, 1.01 * before.distance.hausdorff_relative);
  EXPECT_LE(after.distance.rms_relative, 1.01 * before.distance.rms_relative);
}

void expect_polishing_opens_the_last_sliver(const std::string& name, int quads) {
  UntangleOptions unpolished;
  unpolished.polish = 0;
  unpolished.pull_in = false;  // which opens man's and camel's without polishing too
  expect_untangling_opens_the_last_sliver(name, quads, unpolished);
}

TEST(Untangle, ManAt9000QuadsPolishingOpensTheLastSliver) { expect_polishing_opens_the_last_sliver("man", 9000); }

TEST(Untangle, ArmadilloAt9000QuadsPolishingOpensTheLastSliver) {
  expect_polishing_opens_the_last_sliver("armadillo", 9000);
}

TEST(Untangle, CamelAt9000QuadsPolishingOpensTheLastSliver) { expect_polishing_opens_the_last_sliver("camel", 9000); }

// CGAL's man at 6000 quads: after polishing one quad stays inverted at the
// root of a finger (scaled Jacobian -0.013, its corners' surface normals 108
// degrees apart, two of them 0.2 of an edge apart), at a local max-min of
// every search. A corner pulled half way in towards the other three, the
// quads round it searched again, opens it (UntangleOptions::pull_in), turns
// no more quads over and costs no fidelity; the whole pipeline then leaves
// man valid at 6000 quads (0 inverted, 0 turned over; main: 1 inverted).
TEST(Untangle, ManAt6000QuadsPullsACornerInToOpenTheLastSliver) {
  UntangleOptions without;
  without.pull_in = false;
  expect_untangling_opens_the_last_sliver("man", 6000, without);

  const ModelInput model = testing::fixture_model("man", "man.json");
  QuadrangulateOptions o;
  o.resample.target_quads = 6000;
  o.distance.samples = 100000;
  const QualityReport whole = quadrangulate(model, o).metrics;
  EXPECT_EQ(whole.quads.inverted_quads, 0);
  EXPECT_EQ(whole.facing.turned_over_quads, 0);
  EXPECT_GT(whole.quads.min_scaled_jacobian, 0);
}

}  // namespace
}  // namespace polypipe
