// Exact SurfacePartitions for tests, built without tracing: every layout quad
// is an n by n grid of cells on the surface, so the edge paths are grid lines
// and each patch is that quad's cells.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/parameterize.h"
#include "polypipe/partition.h"

namespace polypipe::testing {

struct SyntheticLayout {
  SurfacePartition partition;
  RowMatrix4i Q;  // #Q by 4  layout quads (poly-pipe vertex ids), CCW from outside
  int genus = 0;
  // #Q  the construction's own map of each patch: grid point (s, t) at
  // (s / n, t / n). A reference for stretch, and a chart of a different
  // triangulation-to-square map than the mean-value one.
  std::vector<PatchChart> grid_charts;
};

// A quad layout with a grid on each quad: grid point (i, j), 0 <= i, j <= n,
// of quad q (i along side 0, j along side 3 reversed) has an identity key,
// equal keys being one vertex (that is how quads share their sides), and a
// position for fractional grid coordinates (s, t) in [0, n]^2.
struct GridLayout {
  int num_layout_vertices = 0;
  RowMatrix4i Q;  // #Q by 4  CCW from outside
  int n = 1;
  std::function<std::array<int, 3>(int q, int i, int j)> key;
  std::function<Eigen::Vector3d(int q, double s, double t)> position;
};

namespace detail {

// splitmix64: a reproducible hash, so jitter is the same on every platform.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [-1, 1), a function of its arguments only.
inline double hashed_unit(std::uint32_t seed, int q, int i, int j, int axis) {
  const std::uint64_t h =
      mix(mix(mix(mix(mix(seed) + q) + i) + j) + axis);
  return static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Cell (i, j) split along alternating diagonals, CCW like its quad.
inline void add_cell(std::vector<Eigen::Vector3i>& F, int a, int b, int c, int d, bool flip) {
  if (!flip) {
    F.emplace_back(a, b, c);
    F.emplace_back(a, c, d);
  } else {
    F.emplace_back(a, b, d);
    F.emplace_back(b, c, d);
  }
}

// Grid points of side k of a quad, from corner k to corner k+1.
inline std::pair<int, int> side_grid_point(int k, int step, int n) {
  switch (k) {
    case 0: return {step, 0};
    case 1: return {n, step};
    case 2: return {n - step, n};
    default: return {0, n - step};
  }
}

}  // namespace detail

// Builds the partition; interior grid points of each quad are moved by up to
// `jitter` cells along each grid direction (deterministically from `seed`).
inline SyntheticLayout build_grid_partition(const GridLayout& layout, double jitter = 0.0,
                                            std::uint32_t seed = 1) {
  const int n = layout.n;
  const int num_quads = static_cast<int>(layout.Q.rows());
  std::map<std::array<int, 3>, int> index_of_key;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  std::vector<int> face_patch;
  // grid[q][i * (n+1) + j]: mesh vertex of grid point (i, j) of quad q;
  // grid_uv: its (jittered) grid coordinates divided by n
  std::vector<std::vector<int>> grid(num_quads, std::vector<int>((n + 1) * (n + 1)));
  std::vector<std::vector<Eigen::Vector2d>> grid_uv(num_quads, std::vector<Eigen::Vector2d>((n + 1) * (n + 1)));
  for (int q = 0; q < num_quads; ++q) {
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        const auto key = layout.key(q, i, j);
        auto [it, inserted] = index_of_key.emplace(key, static_cast<int>(V.size()));
        const bool interior = i > 0 && i < n && j > 0 && j < n;
        const double s = i + (interior ? jitter * detail::hashed_unit(seed, q, i, j, 0) : 0.0);
        const double t = j + (interior ? jitter * detail::hashed_unit(seed, q, i, j, 1) : 0.0);
        if (inserted) V.push_back(layout.position(q, s, t));
        grid[q][i * (n + 1) + j] = it->second;
        grid_uv[q][i * (n + 1) + j] = Eigen::Vector2d(s, t) / n;
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        // Local ids of the cell's corners, CCW; triangles are made on them first.
        const int cell[4] = {i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1,
                             i * (n + 1) + j + 1};
        detail::add_cell(F, cell[0], cell[1], cell[2], cell[3], (i + j) % 2 == 1);
        face_patch.push_back(q);
        face_patch.push_back(q);
      }
  }

  // Triangles so far hold per-quad grid ids: record the grid chart, then
  // turn them into mesh vertex ids.
  SyntheticLayout out;
  out.grid_charts.resize(num_quads);
  for (int q = 0; q < num_quads; ++q) {
    out.grid_charts[q].F.resize(2 * n * n, 3);
    out.grid_charts[q].UV.resize(2 * n * n, 6);
  }
  std::vector<int> row_in_chart(num_quads, 0);
  for (size_t f = 0; f < F.size(); ++f) {
    const int q = face_patch[f];
    PatchChart& chart = out.grid_charts[q];
    const int r = row_in_chart[q]++;
    for (int c = 0; c < 3; ++c) {
      chart.UV(r, 2 * c) = grid_uv[q][F[f][c]].x();
      chart.UV(r, 2 * c + 1) = grid_uv[q][F[f][c]].y();
      F[f][c] = grid[q][F[f][c]];
      chart.F(r, c) = F[f][c];
    }
  }

  out.Q = layout.Q;
  SurfacePartition& p = out.partition;
  p.mesh.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (size_t v = 0; v < V.size(); ++v) p.mesh.V.row(v) = V[v].transpose();
  p.mesh.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) p.mesh.F.row(f) = F[f].transpose();
  p.face_patch = Eigen::Map<const Eigen::VectorXi>(face_patch.data(), face_patch.size());
  p.source_face = Eigen::VectorXi::LinSpaced(p.mesh.F.rows(), 0, p.mesh.F.rows() - 1);

  p.corner_vertex = Eigen::VectorXi::Constant(layout.num_layout_vertices, -1);
  const std::pair<int, int> corner_ij[4] = {{0, 0}, {n, 0}, {n, n}, {0, n}};
  for (int q = 0; q < num_quads; ++q)
    for (int k = 0; k < 4; ++k)
      p.corner_vertex[layout.Q(q, k)] =
          grid[q][corner_ij[k].first * (n + 1) + corner_ij[k].second];

  // Edges by sorted endpoint pair; the path is stored along the edge's own
  // direction (a -> b), read from whichever quad meets it first.
  std::map<std::pair<int, int>, int> edge_of_pair;
  p.quad_edges.resize(num_quads, 4);
  std::vector<std::array<int, 2>> edges;
  for (int q = 0; q < num_quads; ++q)
    for (int k = 0; k < 4; ++k) {
      const int from = layout.Q(q, k), to = layout.Q(q, (k + 1) % 4);
      const std::pair<int, int> key{std::min(from, to), std::max(from, to)};
      auto [it, inserted] = edge_of_pair.emplace(key, static_cast<int>(edges.size()));
      p.quad_edges(q, k) = it->second;
      if (!inserted) continue;
      edges.push_back({key.first, key.second});
      std::vector<int> path;
      for (int step = 0; step <= n; ++step) {
        const auto [i, j] = detail::side_grid_point(k, step, n);
        path.push_back(grid[q][i * (n + 1) + j]);
      }
      if (from > to) std::reverse(path.begin(), path.end());
      p.edge_paths.push_back(path);
    }
  p.edges.resize(static_cast<Eigen::Index>(edges.size()), 2);
  for (size_t e = 0; e < edges.size(); ++e) p.edges.row(e) << edges[e][0], edges[e][1];
  return out;
}

// ------------------------------------------------------------- cube layouts --

// Cube vertex index = x + 2y + 4z, faces CCW seen from outside.
inline RowMatrix4i cube_quads() {
  RowMatrix4i Q(6, 4);
  Q << 0, 2, 3, 1,  //
      4, 5, 7, 6,   //
      0, 1, 5, 4,   //
      2, 6, 7, 3,   //
      0, 4, 6, 2,   //
      1, 3, 7, 5;
  return Q;
}

inline Eigen::Vector3i cube_corner(int v) { return {v & 1, (v >> 1) & 1, (v >> 2) & 1}; }

struct CubeSphereOptions {
  int n = 8;                                    // cells per cube face side
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();  // 1,1,1: the unit sphere
  double jitter = 0.0;                          // in cells, for interior grid points
  std::uint32_t seed = 1;
};

// The cube's six faces as layout quads on a sphere (or an ellipsoid: the
// sphere scaled by `radii`): the cube grid is projected centrally.
inline SyntheticLayout cube_sphere(const CubeSphereOptions& options = {}) {
  GridLayout layout;
  layout.num_layout_vertices = 8;
  layout.Q = cube_quads();
  layout.n = options.n;
  const RowMatrix4i Q = layout.Q;
  const int n = options.n;
  // Lattice point of grid (s, t) on face q: n * corner0 + s * u + t * v.
  const auto lattice = [Q, n](int q, double s, double t) -> Eigen::Vector3d {
    const Eigen::Vector3d c0 = cube_corner(Q(q, 0)).cast<double>();
    const Eigen::Vector3d u = (cube_corner(Q(q, 1)) - cube_corner(Q(q, 0))).cast<double>();
    const Eigen::Vector3d v = (cube_corner(Q(q, 3)) - cube_corner(Q(q, 0))).cast<double>();
    return n * c0 + s * u + t * v;
  };
  layout.key = [lattice](int q, int i, int j) {
    const Eigen::Vector3d l = lattice(q, i, j);
    return std::array<int, 3>{static_cast<int>(std::lround(l.x())), static_cast<int>(std::lround(l.y())),
                              static_cast<int>(std::lround(l.z()))};
  };
  const Eigen::Vector3d radii = options.radii;
  layout.position = [lattice, n, radii](int q, double s, double t) -> Eigen::Vector3d {
    const Eigen::Vector3d cube_point = lattice(q, s, t) * (2.0 / n) - Eigen::Vector3d::Ones();
    return cube_point.normalized().cwiseProduct(radii);
  };
  SyntheticLayout out = build_grid_partition(layout, options.jitter, options.seed);
  out.genus = 0;
  return out;
}

// ------------------------------------------------------------ torus layout --

struct TorusOptions {
  int ring_quads = 4;  // layout quads around the ring (>= 3, so edges are unique)
  int tube_quads = 4;  // layout quads around the tube (>= 3)
  int n = 8;           // cells per layout quad side
  double major_radius = 1.0;
  double minor_radius = 0.4;
  double jitter = 0.0;
  std::uint32_t seed = 1;
};

// A torus around the z axis with a ring_quads by tube_quads layout, every
// layout vertex of valence 4. Side 0 of each quad runs around the ring.
inline SyntheticLayout torus(const TorusOptions& options = {}) {
  const int M = options.ring_quads, K = options.tube_quads, n = options.n;
  if (M < 3 || K < 3) throw std::invalid_argument("torus layout needs at least 3 by 3 quads");
  GridLayout layout;
  layout.num_layout_vertices = M * K;
  layout.n = n;
  layout.Q.resize(M * K, 4);
  const auto vertex = [M, K](int a, int b) { return (a % M) + M * (b % K); };
  for (int b = 0; b < K; ++b)
    for (int a = 0; a < M; ++a)
      layout.Q.row(a + M * b) << vertex(a, b), vertex(a + 1, b), vertex(a + 1, b + 1), vertex(a, b + 1);
  layout.key = [M, K, n](int q, int i, int j) {
    const int a = q % M, b = q / M;
    return std::array<int, 3>{(a * n + i) % (M * n), (b * n + j) % (K * n), 0};
  };
  const double R = options.major_radius, r = options.minor_radius;
  layout.position = [M, K, n, R, r](int q, double s, double t) -> Eigen::Vector3d {
    constexpr double kTwoPi = 6.283185307179586;
    const double theta = kTwoPi * ((q % M) * n + s) / (M * n);
    const double phi = kTwoPi * ((q / M) * n + t) / (K * n);
    // d/dtheta x d/dphi points outward, so (theta, phi) order is CCW.
    return {(R + r * std::cos(phi)) * std::cos(theta), (R + r * std::cos(phi)) * std::sin(theta),
            r * std::sin(phi)};
  };
  SyntheticLayout out = build_grid_partition(layout, options.jitter, options.seed);
  out.genus = 1;
  return out;
}

}  // namespace polypipe::testing
