// Internal: how the sides of each poly-pipe quad sit in a SurfacePartition
// and in the quad's unit square. Shared by parameterize.cpp and resample.cpp
// so both agree on orientation to the bit.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "polypipe/errors.h"
#include "polypipe/partition.h"

namespace polypipe::detail {

// Corner k of the unit square: 0 (0,0), 1 (1,0), 2 (1,1), 3 (0,1).
inline Eigen::Vector2d square_corner(int k) {
  static constexpr double u[4] = {0, 1, 1, 0};
  static constexpr double v[4] = {0, 0, 1, 1};
  return {u[k & 3], v[k & 3]};
}

// The point at fraction t of side k (from corner k to corner k+1). The
// coordinate that is constant along the side comes out exactly 0 or 1.
inline Eigen::Vector2d square_side_point(int k, double t) {
  return square_corner(k) + t * (square_corner(k + 1) - square_corner(k));
}

// Poly-pipe vertex at each corner of quad q, recovered from quad_edges:
// corner k+1 is the endpoint shared by sides k and k+1. Throws Error when two
// consecutive sides share no endpoint or both (a layout too degenerate to
// orient).
inline std::array<int, 4> quad_corners(const SurfacePartition& partition, int q) {
  std::array<int, 4> corners{};
  for (int k = 0; k < 4; ++k) {
    const int e0 = partition.quad_edges(q, k);
    const int e1 = partition.quad_edges(q, (k + 1) % 4);
    int shared = -1, count = 0;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        if (partition.edges(e0, a) == partition.edges(e1, b)) {
          shared = partition.edges(e0, a);
          ++count;
        }
    if (count != 1)
      throw Error("poly-pipe quad " + std::to_string(q) + ": sides " + std::to_string(k) +
                  " and " + std::to_string((k + 1) % 4) + " share " + std::to_string(count) +
                  " vertices instead of one");
    corners[(k + 1) % 4] = shared;
  }
  return corners;
}

// Whether side k of a quad with these corners runs along its edge's own
// direction edges(e,0) -> edges(e,1).
inline bool side_is_forward(const SurfacePartition& partition, const std::array<int, 4>& corners,
                            int q, int k) {
  return partition.edges(partition.quad_edges(q, k), 0) == corners[k];
}

}  // namespace polypipe::detail
