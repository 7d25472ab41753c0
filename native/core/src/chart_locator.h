// Internal: 2D point location in a patch chart's triangles, with a uniform
// grid of buckets over the chart's bounding box.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "polypipe/parameterize.h"

namespace polypipe::detail {

struct ChartLocation {
  int triangle = -1;                                      // row of the chart
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  // >= 0, summing to 1
};

class ChartLocator {
 public:
  // Keeps a reference to `chart`: it must outlive this object. Triangles of
  // zero or negative uv area are left out (they contain no point). Throws
  // Error if no triangle is left.
  explicit ChartLocator(const PatchChart& chart);

  // The triangle containing p. A point on an edge or vertex goes to the
  // triangle in which it is deepest; a point outside every triangle (only by
  // rounding, for points of the square) to the nearest in barycentric terms,
  // its weights clamped to the triangle.
  ChartLocation locate(const Eigen::Vector2d& p) const;

 private:
  Eigen::Vector2d corner(int t, int c) const;
  // Weights of p in triangle t (may be negative outside it).
  Eigen::Vector3d barycentric(int t, const Eigen::Vector2d& p) const;
  int cell_index(double x, int axis) const;

  const PatchChart& chart_;
  Eigen::Vector2d min_, cell_size_;
  int cells_ = 1;                       // per axis
  std::vector<int> cell_start_;         // #cells^2 + 1  offsets into cell_triangles_
  std::vector<int> cell_triangles_;
  std::vector<int> usable_;             // triangles of positive area
};

}  // namespace polypipe::detail
