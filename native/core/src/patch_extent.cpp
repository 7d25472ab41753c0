#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "polypipe/parameterize.h"

namespace polypipe {

namespace {

// A set of triangles (their sorted vertex ids) of known most size, open
// addressing in one array: std::unordered_set allocated a node per key
// (home_triangles took 62 M instructions on refined_elephant at 10,000
// quads, most of them there). The ids are kept whole, so any mesh size works.
class TriangleSet {
 public:
  using Key = std::array<std::uint32_t, 3>;

  explicit TriangleSet(size_t most) {
    size_t size = 16;
    while (size < 2 * most) size *= 2;
    slots_.assign(size, kEmpty);
  }

  // Whether `key` was new (and now is in).
  bool insert(const Key& key) {
    const size_t mask = slots_.size() - 1;
    const std::uint64_t mixed = ((std::uint64_t{key[0]} * 0x9E3779B97F4A7C15ull) ^ key[1]) * 0xC2B2AE3D27D4EB4Full ^ key[2];
    for (size_t i = (mixed * 0x9E3779B97F4A7C15ull) >> 20 & mask;; i = (i + 1) & mask) {
      if (slots_[i] == key) return false;
      if (slots_[i] == kEmpty) {
        slots_[i] = key;
        return true;
      }
    }
  }

 private:
  // No triangle's key: its ids are distinct.
  static constexpr Key kEmpty = {~0u, ~0u, ~0u};
  std::vector<Key> slots_;
};

}  // namespace

HomeTriangles home_triangles(const Parameterization& param) {
  HomeTriangles home;
  size_t triangles = 0;
  for (const PatchChart& chart : param.charts) triangles += chart.F.rows();
  TriangleSet seen(triangles);
  for (size_t c = 0; c < param.charts.size(); ++c) {
    const PatchChart& chart = param.charts[c];
    for (Eigen::Index k = 0; k < chart.F.rows(); ++k) {
      const double u = (chart.UV(k, 0) + chart.UV(k, 2) + chart.UV(k, 4)) / 3;
      const double v = (chart.UV(k, 1) + chart.UV(k, 3) + chart.UV(k, 5)) / 3;
      if (u < 0 || u > 1 || v < 0 || v > 1) continue;
      TriangleSet::Key ids = {static_cast<std::uint32_t>(chart.F(k, 0)), static_cast<std::uint32_t>(chart.F(k, 1)),
                              static_cast<std::uint32_t>(chart.F(k, 2))};
      std::sort(ids.begin(), ids.end());
      if (seen.insert(ids))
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
