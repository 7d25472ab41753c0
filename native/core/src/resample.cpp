#include "polypipe/resample.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "chart_locator.h"
#include "find_root.h"
#include "polypipe/errors.h"
#include "quad_layout.h"

namespace polypipe {

namespace {

using detail::find_root;

// ---------------------------------------------------------------- chords --

void check_quad_edges(const RowMatrix4i& quad_edges, int num_edges) {
  if (quad_edges.size() > 0 && (quad_edges.minCoeff() < 0 || quad_edges.maxCoeff() >= num_edges))
    throw Error("quad_edges has edge indices out of range [0, " + std::to_string(num_edges) + ")");
}

int count_chords(const Eigen::VectorXi& chord) { return chord.size() ? chord.maxCoeff() + 1 : 0; }

// Segments per chord for a target edge length L: mean length / L, rounded, >= 1.
Eigen::VectorXi counts_for_length(const Eigen::VectorXd& chord_length, double L) {
  Eigen::VectorXi n(chord_length.size());
  for (Eigen::Index c = 0; c < n.size(); ++c)
    n[c] = static_cast<int>(std::max(1.0, std::round(chord_length[c] / L)));
  return n;
}

// Output quads for per-chord counts: sum over layout quads of n_u * n_v.
double quad_count(const RowMatrix4i& quad_edges, const Eigen::VectorXi& chord,
                  const Eigen::VectorXi& chord_segments) {
  double total = 0;
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
    total += static_cast<double>(chord_segments[chord[quad_edges(q, 0)]]) *
             chord_segments[chord[quad_edges(q, 1)]];
  return total;
}

// The edge length whose counts give about `target` quads. quad_count falls
// as L grows (a step function), so bisect on log L between a length giving
// too many quads and one giving one quad per layout quad; keep whichever end
// is closer to the target.
double length_for_quad_count(const RowMatrix4i& quad_edges, const Eigen::VectorXi& chord,
                             const Eigen::VectorXd& chord_length, int target) {
  const auto quads = [&](double L) {
    return quad_count(quad_edges, chord, counts_for_length(chord_length, L));
  };
  double hi = 2 * std::max(chord_length.maxCoeff(), 1e-300);  // every count 1
  if (quads(hi) >= target) return hi;
  double lo = hi;
  for (int i = 0; i < 200 && quads(lo) < target; ++i) lo /= 2;
  for (int i = 0; i < 100; ++i) {
    const double mid = std::sqrt(lo * hi);
    (quads(mid) >= target ? lo : hi) = mid;
  }
  return std::abs(quads(lo) - target) <= std::abs(quads(hi) - target) ? lo : hi;
}

// ----------------------------------------------------------- sample grid --

// How one layout quad's (n_u + 1) by (n_v + 1) grid points are numbered in
// the output: corners are the poly-pipe vertices, side points belong to the
// side's edge, the rest to the quad.
struct PatchGrid {
  std::array<int, 4> corners{};       // poly-pipe (= output) vertex ids
  std::array<int, 4> edges{};
  std::array<bool, 4> forward{};      // side runs along its edge's direction
  int n_u = 1, n_v = 1;               // segments of sides 0/2 and 1/3
  int interior_offset = 0;            // first output id of the interior points
};

// Output vertex ids: #P.V corners, then the inner points of each edge
// (edge_offset[e] + i - 1 for the point at i / n_e along edges(e,0) ->
// edges(e,1)), then the inner points of each quad's grid.
struct VertexNumbering {
  std::vector<int> edge_offset;  // #E
  std::vector<PatchGrid> grids;  // #Q
  int num_vertices = 0;
};

// Output id of grid point (i, j), 0 <= i <= n_u, 0 <= j <= n_v.
int grid_vertex(const PatchGrid& g, const VertexNumbering& numbering, const Eigen::VectorXi& segments,
                int i, int j) {
  // (side, step along it CCW) for boundary points
  int side = -1, step = 0;
  if (j == 0) {
    if (i == 0) return g.corners[0];
    if (i == g.n_u) return g.corners[1];
    side = 0, step = i;
  } else if (j == g.n_v) {
    if (i == g.n_u) return g.corners[2];
    if (i == 0) return g.corners[3];
    side = 2, step = g.n_u - i;
  } else if (i == g.n_u) {
    side = 1, step = j;
  } else if (i == 0) {
    side = 3, step = g.n_v - j;
  } else {
    return g.interior_offset + (j - 1) * (g.n_u - 1) + (i - 1);
  }
  const int e = g.edges[side];
  const int along_edge = g.forward[side] ? step : segments[e] - step;
  return numbering.edge_offset[e] + along_edge - 1;
}

void check_resample_input(const SurfacePartition& partition, const Parameterization& param,
                          const Eigen::VectorXi& segments) {
  const auto num_quads = partition.quad_edges.rows();
  const auto num_edges = partition.edges.rows();
  if (static_cast<Eigen::Index>(param.charts.size()) != num_quads)
    throw Error("parameterization has " + std::to_string(param.charts.size()) + " charts for " +
                std::to_string(num_quads) + " quads");
  if (segments.size() != num_edges)
    throw Error("edge_segments has " + std::to_string(segments.size()) + " entries for " +
                std::to_string(num_edges) + " edges");
  if (segments.size() > 0 && segments.minCoeff() < 1) throw Error("edge_segments must be >= 1");
  check_quad_edges(partition.quad_edges, static_cast<int>(num_edges));
  for (Eigen::Index q = 0; q < num_quads; ++q)
    for (int k = 0; k < 2; ++k)
      if (segments[partition.quad_edges(q, k)] != segments[partition.quad_edges(q, k + 2)])
        throw Error("poly-pipe quad " + std::to_string(q) + ": sides " + std::to_string(k) + " and " +
                    std::to_string(k + 2) + " have different segment counts");
}

VertexNumbering number_vertices(const SurfacePartition& partition, const Eigen::VectorXi& segments) {
  VertexNumbering numbering;
  int next = static_cast<int>(partition.corner_vertex.size());
  for (Eigen::Index e = 0; e < segments.size(); ++e) {
    numbering.edge_offset.push_back(next);
    next += segments[e] - 1;
  }
  for (Eigen::Index q = 0; q < partition.quad_edges.rows(); ++q) {
    PatchGrid g;
    g.corners = detail::quad_corners(partition, static_cast<int>(q));
    for (int k = 0; k < 4; ++k) {
      g.edges[k] = partition.quad_edges(q, k);
      g.forward[k] = detail::side_is_forward(partition, g.corners, static_cast<int>(q), k);
    }
    g.n_u = segments[g.edges[0]];
    g.n_v = segments[g.edges[1]];
    g.interior_offset = next;
    next += (g.n_u - 1) * (g.n_v - 1);
    numbering.grids.push_back(g);
  }
  numbering.num_vertices = next;
  return numbering;
}

// 3D point of chart point uv: barycentric interpolation on the surface
// triangle it lies in.
Eigen::Vector3d surface_point(const SurfacePartition& partition, const PatchChart& chart,
                              const detail::ChartLocator& locator, const Eigen::Vector2d& uv) {
  const detail::ChartLocation at = locator.locate(uv);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) p += at.barycentric[c] * partition.mesh.V.row(chart.F(at.triangle, c)).transpose();
  return p;
}

// Each edge's inner points, located once in the chart of the first quad that
// has the edge, so both of its quads use the very same vertices.
void sample_edges(const SurfacePartition& partition, const Parameterization& param,
                  const std::vector<std::unique_ptr<detail::ChartLocator>>& locators,
                  const Eigen::VectorXi& segments, const VertexNumbering& numbering, RowMatrix3d& V) {
  std::vector<std::array<int, 2>> owner(segments.size(), {-1, -1});  // (quad, side)
  for (Eigen::Index q = partition.quad_edges.rows() - 1; q >= 0; --q)
    for (int k = 3; k >= 0; --k) owner[partition.quad_edges(q, k)] = {static_cast<int>(q), k};
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, segments.size()),
                    [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index e = r.begin(); e < r.end(); ++e) {
      const auto [q, k] = owner[e];
      if (q < 0) throw Error("poly-pipe edge " + std::to_string(e) + " belongs to no quad");
      const PatchGrid& g = numbering.grids[q];
      const int n = segments[e];
      for (int i = 1; i < n; ++i) {
        const double t = static_cast<double>(g.forward[k] ? i : n - i) / n;
        V.row(numbering.edge_offset[e] + i - 1) =
            surface_point(partition, param.charts[q], *locators[q], detail::square_side_point(k, t));
      }
    }
  });
}

void sample_interiors(const SurfacePartition& partition, const Parameterization& param,
                      const std::vector<std::unique_ptr<detail::ChartLocator>>& locators,
                      const VertexNumbering& numbering, RowMatrix3d& V) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, numbering.grids.size()),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t q = r.begin(); q < r.end(); ++q) {
      const PatchGrid& g = numbering.grids[q];
      for (int j = 1; j < g.n_v; ++j)
        for (int i = 1; i < g.n_u; ++i)
          V.row(g.interior_offset + (j - 1) * (g.n_u - 1) + (i - 1)) = surface_point(
              partition, param.charts[q], *locators[q],
              Eigen::Vector2d(static_cast<double>(i) / g.n_u, static_cast<double>(j) / g.n_v));
    }
  });
}

}  // namespace

Eigen::VectorXi chords(const RowMatrix4i& quad_edges, int num_edges) {
  check_quad_edges(quad_edges, num_edges);
  std::vector<int> parent(num_edges);
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
    for (int k = 0; k < 2; ++k)
      parent[find_root(parent, quad_edges(q, k))] = find_root(parent, quad_edges(q, k + 2));
  // Chord ids numbered by their lowest edge, so they do not depend on union order.
  Eigen::VectorXi chord = Eigen::VectorXi::Constant(num_edges, -1);
  std::vector<int> id_of_root(num_edges, -1);
  int next = 0;
  for (int e = 0; e < num_edges; ++e) {
    int& id = id_of_root[find_root(parent, e)];
    if (id < 0) id = next++;
    chord[e] = id;
  }
  return chord;
}

Eigen::VectorXd chord_widths(const RowMatrix4i& quad_edges, const PatchExtent& extents,
                             const Eigen::VectorXd& fallback) {
  const int num_edges = static_cast<int>(fallback.size());
  if (extents.width.rows() != quad_edges.rows() || extents.area.size() != quad_edges.rows())
    throw Error("patch extents are given for " + std::to_string(extents.width.rows()) + " patches, not " +
                std::to_string(quad_edges.rows()));
  const Eigen::VectorXi chord = chords(quad_edges, num_edges);
  const int num_chords = count_chords(chord);
  Eigen::VectorXd log_sum = Eigen::VectorXd::Zero(num_chords), weight = Eigen::VectorXd::Zero(num_chords);
  for (Eigen::Index q = 0; q < quad_edges.rows(); ++q)
    for (int k = 0; k < 4; ++k) {
      const double w = extents.width(q, k % 2), a = extents.area[q];
      if (!(w > 0) || !(a > 0) || !std::isfinite(w)) continue;
      const int c = chord[quad_edges(q, k)];
      log_sum[c] += a * std::log(w);
      weight[c] += a;
    }
  Eigen::VectorXd fallback_sum = Eigen::VectorXd::Zero(num_chords), fallback_count = Eigen::VectorXd::Zero(num_chords);
  for (int e = 0; e < num_edges; ++e) {
    fallback_sum[chord[e]] += fallback[e];
    fallback_count[chord[e]] += 1;
  }
  Eigen::VectorXd width(num_edges);
  for (int e = 0; e < num_edges; ++e) {
    const int c = chord[e];
    width[e] = weight[c] > 0 ? std::exp(log_sum[c] / weight[c]) : fallback_sum[c] / fallback_count[c];
  }
  return width;
}

Eigen::VectorXd group_chord_widths(const std::vector<Eigen::VectorXd>& widths, int reference) {
  if (widths.empty() || reference < 0 || reference >= static_cast<int>(widths.size()))
    throw Error("group_chord_widths: reference " + std::to_string(reference) + " of " +
                std::to_string(widths.size()) + " models");
  const Eigen::Index num_edges = widths[reference].size();
  Eigen::VectorXd mean_square = Eigen::VectorXd::Zero(num_edges);
  for (const Eigen::VectorXd& w : widths) {
    if (w.size() != num_edges)
      throw Error("group_chord_widths: " + std::to_string(w.size()) + " widths, the reference has " +
                  std::to_string(num_edges));
    if (!(w.minCoeff() > 0) || !w.allFinite())
      throw Error("group_chord_widths: a chord width is not positive and finite");
    mean_square += (w / w.mean()).cwiseAbs2();
  }
  mean_square /= static_cast<double>(widths.size());
  return widths[reference].mean() * mean_square.cwiseSqrt();
}

Eigen::VectorXi chord_segment_counts(const RowMatrix4i& quad_edges, const Eigen::VectorXd& edge_lengths,
                                     const ResampleOptions& options) {
  const int num_edges = static_cast<int>(edge_lengths.size());
  if (!edge_lengths.allFinite() || (num_edges > 0 && edge_lengths.minCoeff() < 0))
    throw Error("edge lengths must be finite and non-negative");
  const Eigen::VectorXi chord = chords(quad_edges, num_edges);
  const int num_chords = count_chords(chord);
  Eigen::VectorXd chord_length = Eigen::VectorXd::Zero(num_chords);
  Eigen::VectorXd edges_in_chord = Eigen::VectorXd::Zero(num_chords);
  for (int e = 0; e < num_edges; ++e) {
    chord_length[chord[e]] += edge_lengths[e];
    edges_in_chord[chord[e]] += 1;
  }
  chord_length = chord_length.cwiseQuotient(edges_in_chord);  // mean per chord

  double L = options.target_edge_length;
  if (!(L > 0)) {
    if (options.target_quads < 1) throw Error("target_quads must be positive");
    L = num_chords ? length_for_quad_count(quad_edges, chord, chord_length, options.target_quads) : 1.0;
  }
  const Eigen::VectorXi per_chord = counts_for_length(chord_length, L);
  Eigen::VectorXi segments(num_edges);
  for (int e = 0; e < num_edges; ++e) segments[e] = per_chord[chord[e]];
  return segments;
}

ResampledMesh resample(const SurfacePartition& partition, const Parameterization& param,
                       const Eigen::VectorXi& edge_segments) {
  check_resample_input(partition, param, edge_segments);
  const VertexNumbering numbering = number_vertices(partition, edge_segments);

  std::vector<std::unique_ptr<detail::ChartLocator>> locators(param.charts.size());
  tbb::parallel_for(size_t{0}, param.charts.size(),
                    [&](size_t q) { locators[q] = std::make_unique<detail::ChartLocator>(param.charts[q]); });

  ResampledMesh out;
  RowMatrix3d& V = out.mesh.V;
  V.resize(numbering.num_vertices, 3);
  for (Eigen::Index c = 0; c < partition.corner_vertex.size(); ++c)
    V.row(c) = partition.mesh.V.row(partition.corner_vertex[c]);
  sample_edges(partition, param, locators, edge_segments, numbering, V);
  sample_interiors(partition, param, locators, numbering, V);

  // Grid cells CCW in (u, v), hence CCW on the surface: charts preserve orientation.
  Eigen::Index num_quads = 0;
  for (const PatchGrid& g : numbering.grids) num_quads += static_cast<Eigen::Index>(g.n_u) * g.n_v;
  out.mesh.Q.resize(num_quads, 4);
  out.quad_patch.resize(num_quads);
  Eigen::Index row = 0;
  for (size_t q = 0; q < numbering.grids.size(); ++q) {
    const PatchGrid& g = numbering.grids[q];
    const auto id = [&](int i, int j) { return grid_vertex(g, numbering, edge_segments, i, j); };
    for (int j = 0; j < g.n_v; ++j)
      for (int i = 0; i < g.n_u; ++i, ++row) {
        out.mesh.Q.row(row) << id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1);
        out.quad_patch[row] = static_cast<int>(q);
      }
  }
  return out;
}

}  // namespace polypipe
