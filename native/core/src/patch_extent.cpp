#include <algorithm>
#include <array>
#include <cstdint>
#include <unordered_set>

#include <Eigen/Dense>

#include "polypipe/parameterize.h"

namespace polypipe {

HomeTriangles home_triangles(const Parameterization& param) {
  HomeTriangles home;
  std::unordered_set<std::uint64_t> seen;
  for (size_t c = 0; c < param.charts.size(); ++c) {
    const PatchChart& chart = param.charts[c];
    for (Eigen::Index k = 0; k < chart.F.rows(); ++k) {
      const double u = (chart.UV(k, 0) + chart.UV(k, 2) + chart.UV(k, 4)) / 3;
      const double v = (chart.UV(k, 1) + chart.UV(k, 3) + chart.UV(k, 5)) / 3;
      if (u < 0 || u > 1 || v < 0 || v > 1) continue;
      std::array<std::uint64_t, 3> ids = {static_cast<std::uint64_t>(chart.F(k, 0)),
                                          static_cast<std::uint64_t>(chart.F(k, 1)),
                                          static_cast<std::uint64_t>(chart.F(k, 2))};
      std::sort(ids.begin(), ids.end());
      if (seen.insert((ids[0] << 42) | (ids[1] << 21) | ids[2]).second)
        home.emplace_back(static_cast<int>(c), k);
    }
  }
  return home;
}

PatchExtent patch_extents(const SurfacePartition& partition, const Parameterization& param,
                          const HomeTriangles& home) {
  const Eigen::Index num_patches = static_cast<Eigen::Index>(param.charts.size());
  PatchExtent extent;
  extent.width = RowMatrix2d::Zero(num_patches, 2);
  extent.area = Eigen::VectorXd::Zero(num_patches);
  Eigen::VectorXd uv_area = Eigen::VectorXd::Zero(num_patches);
  for (const auto& [q, k] : home) {
    const PatchChart& chart = param.charts[q];
    const Eigen::Vector3d x0 = partition.mesh.V.row(chart.F(k, 0));
    Eigen::Matrix<double, 3, 2> dx;
    Eigen::Matrix2d duv;
    for (int j = 0; j < 2; ++j) {
      dx.col(j) = partition.mesh.V.row(chart.F(k, j + 1)).transpose() - x0;
      duv.col(j) << chart.UV(k, 2 * j + 2) - chart.UV(k, 0), chart.UV(k, 2 * j + 3) - chart.UV(k, 1);
    }
    const double a2 = 0.5 * std::abs(duv.determinant());
    if (!(a2 > 0)) continue;  // a flat image has no derivative; measure flags it
    // The affine map's derivative: columns dx/du and dx/dv.
    const Eigen::Matrix<double, 3, 2> J = dx * duv.inverse();
    extent.width(q, 0) += a2 * J.col(0).norm();
    extent.width(q, 1) += a2 * J.col(1).norm();
    uv_area[q] += a2;
    extent.area[q] += 0.5 * dx.col(0).cross(dx.col(1)).norm();
  }
  // Divide by the uv area found (1 up to rounding and triangles reaching
  // beyond the square) so the widths are means over the square.
  for (Eigen::Index q = 0; q < num_patches; ++q)
    if (uv_area[q] > 0) extent.width.row(q) /= uv_area[q];
  return extent;
}

}  // namespace polypipe
