#include "chart_locator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "polypipe/errors.h"

namespace polypipe::detail {

namespace {

double signed_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return ((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())) / 2;
}

// Points on a shared edge come out a few ulps negative in one of the two
// triangles; anything above this counts as inside.
constexpr double kInsideTolerance = 1e-12;

}  // namespace

Eigen::Vector2d ChartLocator::corner(int t, int c) const {
  return {chart_.UV(t, 2 * c), chart_.UV(t, 2 * c + 1)};
}

Eigen::Vector3d ChartLocator::barycentric(int t, const Eigen::Vector2d& p) const {
  const Eigen::Vector2d a = corner(t, 0), b = corner(t, 1), c = corner(t, 2);
  const double area = signed_area(a, b, c);
  return Eigen::Vector3d(signed_area(p, b, c), signed_area(a, p, c), signed_area(a, b, p)) / area;
}

int ChartLocator::cell_index(double x, int axis) const {
  const double cell = std::floor((x - min_[axis]) / cell_size_[axis]);
  if (!(cell >= 0)) return 0;  // also NaN
  return static_cast<int>(std::min<double>(cell, cells_ - 1));
}

ChartLocator::ChartLocator(const PatchChart& chart) : chart_(chart) {
  const int num_triangles = static_cast<int>(chart.F.rows());
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (int t = 0; t < num_triangles; ++t) {
    if (!(signed_area(corner(t, 0), corner(t, 1), corner(t, 2)) > 0)) continue;
    usable_.push_back(t);
    for (int c = 0; c < 3; ++c) {
      lo = lo.cwiseMin(corner(t, c));
      hi = hi.cwiseMax(corner(t, c));
    }
  }
  if (usable_.empty()) throw Error("a patch chart has no triangle of positive area");

  // About one triangle per cell; bounding boxes are grown a little so that
  // a point on a triangle's edge finds it.
  cells_ = std::clamp(static_cast<int>(std::ceil(std::sqrt(static_cast<double>(usable_.size())))), 1, 2048);
  const Eigen::Vector2d extent = (hi - lo).cwiseMax(1e-300);
  const double pad = 1e-9 * extent.maxCoeff();
  min_ = lo;
  cell_size_ = extent / cells_;
  std::vector<std::array<int, 4>> ranges;  // per usable triangle: cell x0 x1 y0 y1
  cell_start_.assign(static_cast<size_t>(cells_) * cells_ + 1, 0);
  for (int t : usable_) {
    Eigen::Vector2d a = corner(t, 0).cwiseMin(corner(t, 1)).cwiseMin(corner(t, 2));
    Eigen::Vector2d b = corner(t, 0).cwiseMax(corner(t, 1)).cwiseMax(corner(t, 2));
    const std::array<int, 4> r = {cell_index(a.x() - pad, 0), cell_index(b.x() + pad, 0),
                                  cell_index(a.y() - pad, 1), cell_index(b.y() + pad, 1)};
    ranges.push_back(r);
    for (int y = r[2]; y <= r[3]; ++y)
      for (int x = r[0]; x <= r[1]; ++x) ++cell_start_[y * cells_ + x + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_triangles_.resize(cell_start_.back());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < usable_.size(); ++i) {
    const auto& r = ranges[i];
    for (int y = r[2]; y <= r[3]; ++y)
      for (int x = r[0]; x <= r[1]; ++x) cell_triangles_[fill[y * cells_ + x]++] = usable_[i];
  }
}

ChartLocation ChartLocator::locate(const Eigen::Vector2d& p) const {
  ChartLocation best;
  double best_depth = -std::numeric_limits<double>::infinity();
  const auto consider = [&](int t) {
    const Eigen::Vector3d w = barycentric(t, p);
    if (w.minCoeff() > best_depth) {
      best_depth = w.minCoeff();
      best.triangle = t;
      best.barycentric = w;
    }
  };
  const int cell = cell_index(p.y(), 1) * cells_ + cell_index(p.x(), 0);
  for (int i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) consider(cell_triangles_[i]);
  if (best_depth < -kInsideTolerance)  // outside its cell's triangles: rare, so scan all
    for (int t : usable_) consider(t);
  best.barycentric = best.barycentric.cwiseMax(0.0);
  best.barycentric /= best.barycentric.sum();
  return best;
}

}  // namespace polypipe::detail
