#include "polypipe/adapt.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"

namespace polypipe {

namespace {

Eigen::Vector3d point(const RowMatrix3d& V, int v) { return V.row(v).transpose(); }

// Per output quad, the distance to the input of the farthest input vertex
// nearest to it.
std::vector<double> farthest_input_vertex(const TriMesh& input, const TriMesh& triangles, Eigen::Index num_quads) {
  const SurfaceQuery quads(triangles);
  std::vector<SurfacePoint> nearest(input.V.rows());
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, input.V.rows()), [&](const auto& r) {
    for (Eigen::Index v = r.begin(); v < r.end(); ++v) nearest[v] = quads.closest_point(point(input.V, v));
  });
  std::vector<double> farthest(num_quads, 0.0);
  for (const SurfacePoint& p : nearest) farthest[p.face / 2] = std::max(farthest[p.face / 2], p.distance);
  return farthest;
}

// Barycentric points of a triangle where a sagging quad is farthest from the
// surface: the centroid, the edge midpoints, the points halfway from the
// centroid to each corner.
constexpr double kTrianglePoints[7][3] = {{1. / 3, 1. / 3, 1. / 3}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5},
                                          {2. / 3, 1. / 6, 1. / 6}, {1. / 6, 2. / 3, 1. / 6}, {1. / 6, 1. / 6, 2. / 3}};

// Per output quad, the distance to the input of the farthest of its
// triangles' kTrianglePoints (where a chord sags off the surface).
std::vector<double> farthest_own_point(const SurfaceQuery& surface, const TriMesh& triangles) {
  std::vector<double> farthest(triangles.F.rows() / 2, 0.0);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, triangles.F.rows() / 2), [&](const auto& r) {
    for (Eigen::Index q = r.begin(); q < r.end(); ++q)
      for (int t = 0; t < 2; ++t) {
        const auto f = triangles.F.row(2 * q + t);
        const std::array<Eigen::Vector3d, 3> c = {point(triangles.V, f[0]), point(triangles.V, f[1]),
                                                  point(triangles.V, f[2])};
        for (const auto& w : kTrianglePoints)
          farthest[q] = std::max(farthest[q], surface.closest_point(w[0] * c[0] + w[1] * c[1] + w[2] * c[2]).distance);
      }
  });
  return farthest;
}

// Mean length of a quad's sides k and k + 2.
double side_length(const QuadMesh& mesh, Eigen::Index q, int k) {
  const auto length = [&](int a, int b) { return (point(mesh.V, mesh.Q(q, a)) - point(mesh.V, mesh.Q(q, b))).norm(); };
  return (length(k, k + 1) + length((k + 3) % 4, k + 2)) / 2;
}

// A layout's chords and the output quads of per-chord counts.
struct ChordLayout {
  ChordLayout(const RowMatrix4i& quad_edges, const Eigen::VectorXi& segments)
      : quad_edges(quad_edges), chord(chords(quad_edges, static_cast<int>(segments.size()))),
        num_chords(chord.size() ? chord.maxCoeff() + 1 : 0) {}

  Eigen::VectorXi per_chord(const Eigen::VectorXi& per_edge) const {
    Eigen::VectorXi n(num_chords);
    for (Eigen::Index e = 0; e < per_edge.size(); ++e) n[chord[e]] = per_edge[e];
    return n;
  }

  double quads(const Eigen::VectorXi& n) const {
    double total = 0;
    for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
      total += static_cast<double>(n[chord[quad_edges(q, 0)]]) * n[chord[quad_edges(q, 1)]];
    return total;
  }

  // Quads one more segment on each chord adds: the other counts of its patches.
  Eigen::VectorXd cost(const Eigen::VectorXi& n) const {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(num_chords);
    for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
      for (int d = 0; d < 2; ++d) c[chord[quad_edges(q, d)]] += n[chord[quad_edges(q, 1 - d)]];
    return c;
  }

  // Per chord, the largest miss of the patches it crosses along it.
  Eigen::VectorXd worst_miss(const Eigen::MatrixX2d& misses) const {
    Eigen::VectorXd worst = Eigen::VectorXd::Zero(num_chords);
    for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
      for (int d = 0; d < 2; ++d) worst[chord[quad_edges(q, d)]] = std::max(worst[chord[quad_edges(q, d)]], misses(q, d));
    return worst;
  }

  const RowMatrix4i& quad_edges;
  const Eigen::VectorXi chord;
  const Eigen::Index num_chords;
};

// One segment at a time to the missed chord whose edges it shortens most per
// added quad (miss / (n * cost)), each up to min(max_boost, miss /
// miss_distance) times its first count, while the quads stay within the budget.
Eigen::VectorXi raise_missed(const ChordLayout& layout, const Eigen::VectorXi& first, const Eigen::VectorXd& worst,
                             const AdaptOptions& options) {
  const Eigen::VectorXd cost = layout.cost(first);
  const double most = (1 + options.budget) * layout.quads(first);
  Eigen::VectorXi n = first;
  for (;;) {
    Eigen::Index best = -1;
    double best_gain = 0;
    for (Eigen::Index c = 0; c < layout.num_chords; ++c) {
      const double wanted = std::min(options.max_boost, worst[c] / options.miss_distance) * first[c];
      const double gain = worst[c] / (n[c] * cost[c]);
      if (worst[c] > options.miss_distance && n[c] < wanted && gain > best_gain) best = c, best_gain = gain;
    }
    if (best < 0) return n;
    ++n[best];
    if (layout.quads(n) > most) {
      --n[best];
      return n;
    }
  }
}

// One segment at a time off the chord of the lowest `key(c)` (infinite: may
// not give), while the quads are above `total`; only from chords whose
// segment lands the count nearer `total` than it was (cost below twice the
// excess), so it stops within half a chord's quads of it.
template <typename Key>
void give_back(const ChordLayout& layout, Eigen::VectorXi& n, double total, Key&& key) {
  for (double over = layout.quads(n) - total; over > 0; over = layout.quads(n) - total) {
    const Eigen::VectorXd cost = layout.cost(n);
    Eigen::Index best = -1;
    double best_key = std::numeric_limits<double>::infinity();
    for (Eigen::Index c = 0; c < layout.num_chords; ++c) {
      if (n[c] <= 1 || !(cost[c] < 2 * over)) continue;
      const double k = key(c);
      if (k < best_key) best = c, best_key = k;
    }
    if (best < 0) return;
    --n[best];
  }
}

// Back to `total`: first the chords not raised, the one whose miss, grown as
// the square of its edges' length (a sag), stays smallest and below
// lower_below * miss_distance first; then the raised ones, the segment that
// shortened its edges least per added quad (raise_missed's gain) first.
Eigen::VectorXi give_back_to(const ChordLayout& layout, const Eigen::VectorXi& first, Eigen::VectorXi n,
                             const Eigen::VectorXd& worst, double total, const AdaptOptions& options) {
  constexpr double kNot = std::numeric_limits<double>::infinity();
  const double below = options.lower_below * options.miss_distance;
  give_back(layout, n, total, [&](Eigen::Index c) {
    if (n[c] > first[c]) return kNot;
    const double grown = worst[c] * std::pow(static_cast<double>(first[c]) / (n[c] - 1), 2);
    return grown < below ? grown : kNot;
  });
  const Eigen::VectorXd cost = layout.cost(first);
  give_back(layout, n, total, [&](Eigen::Index c) {
    return n[c] > first[c] ? worst[c] / ((n[c] - 1) * cost[c]) : kNot;
  });
  return n;
}

}  // namespace

Eigen::MatrixX2d patch_misses(const TriMesh& input, const SurfaceQuery& surface, const ResampledMesh& quads,
                              int num_patches) {
  const QuadMesh& mesh = quads.mesh;
  if (quads.quad_patch.size() != mesh.Q.rows() ||
      (mesh.Q.rows() > 0 && (quads.quad_patch.minCoeff() < 0 || quads.quad_patch.maxCoeff() >= num_patches)))
    throw Error("patch_misses: quad_patch does not give a poly-pipe quad below " + std::to_string(num_patches) +
                " for each of the " + std::to_string(mesh.Q.rows()) + " quads");
  Eigen::MatrixX2d misses = Eigen::MatrixX2d::Zero(num_patches, 2);
  if (mesh.Q.rows() == 0) return misses;
  const TriMesh triangles = triangulate_shorter_diagonal(mesh);
  const std::vector<double> from_input = farthest_input_vertex(input, triangles, mesh.Q.rows());
  const std::vector<double> from_quads = farthest_own_point(surface, triangles);
  const double diagonal = bounding_box_diagonal(input.V);
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    const double miss = std::max(from_input[q], from_quads[q]) / diagonal;
    // Output quads run along u from corner 0 to 1, along v from 1 to 2 (resample).
    const std::array<double, 2> along = {side_length(mesh, q, 0), side_length(mesh, q, 1)};
    const double longer = std::max(along[0], along[1]);
    if (!(longer > 0)) continue;
    for (int d = 0; d < 2; ++d)
      misses(quads.quad_patch[q], d) = std::max(misses(quads.quad_patch[q], d), miss * along[d] / longer);
  }
  return misses;
}

Eigen::VectorXi counts_where_missed(const RowMatrix4i& quad_edges, const Eigen::VectorXi& segments,
                                    const Eigen::MatrixX2d& misses, const AdaptOptions& options,
                                    const Eigen::VectorXi& original) {
  if (misses.rows() != quad_edges.rows())
    throw Error("counts_where_missed: misses for " + std::to_string(misses.rows()) + " patches, not " +
                std::to_string(quad_edges.rows()));
  if (!(options.miss_distance > 0) || !(options.max_boost >= 1) || !(options.budget >= 0))
    throw Error("counts_where_missed: miss_distance must be positive, max_boost at least 1, budget not negative");
  const ChordLayout layout(quad_edges, segments);
  const Eigen::VectorXd worst = layout.worst_miss(misses);
  const Eigen::VectorXi first = layout.per_chord(segments);
  const double total = layout.quads(layout.per_chord(original.size() ? original : segments));
  const Eigen::VectorXi after =
      give_back_to(layout, first, raise_missed(layout, first, worst, options), worst, total, options);
  Eigen::VectorXi result(segments.size());
  for (Eigen::Index e = 0; e < segments.size(); ++e) result[e] = after[layout.chord[e]];
  return result;
}

}  // namespace polypipe
