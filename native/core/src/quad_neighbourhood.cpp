#include "quad_neighbourhood.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/squared_distance_3.h>

#include "polypipe/metrics.h"

namespace polypipe::detail {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;

Kernel::Point_3 cgal_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

std::vector<std::vector<int>> quads_of_vertices(const QuadMesh& mesh) {
  std::vector<std::vector<int>> quads(mesh.V.rows());
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q)
    for (int k = 0; k < 4; ++k) quads.at(mesh.Q(q, k)).push_back(static_cast<int>(q));
  return quads;
}

double worst_jacobian(const QuadMesh& mesh, const std::vector<int>& quads) {
  double worst = 1.0;
  for (int q : quads) worst = std::min(worst, quad_min_scaled_jacobian(mesh, q));
  return worst;
}

bool turned_over(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal) {
  std::array<Eigen::Vector3d, 4> p;
  Eigen::Vector3d under = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    p[k] = mesh.V.row(mesh.Q(q, k)).transpose();
    under += normal[mesh.Q(q, k)];
  }
  return quad_facing_cosine(p, under) < 0;
}

int count_turned_over(const QuadMesh& mesh, const std::vector<int>& quads, const std::vector<Eigen::Vector3d>& normal) {
  return static_cast<int>(
      std::count_if(quads.begin(), quads.end(), [&](int q) { return turned_over(mesh, q, normal); }));
}

double distance_to_quads(const QuadMesh& mesh, const std::vector<int>& quads, const Eigen::Vector3d& p) {
  const Kernel::Point_3 x = cgal_point(p);
  double best = std::numeric_limits<double>::infinity();
  for (int q : quads)
    for (int k = 0; k < 4; ++k) {
      const Kernel::Triangle_3 t(cgal_point(mesh.V.row(mesh.Q(q, k))), cgal_point(mesh.V.row(mesh.Q(q, (k + 1) % 4))),
                                 cgal_point(mesh.V.row(mesh.Q(q, (k + 2) % 4))));
      if (!t.is_degenerate()) best = std::min(best, CGAL::squared_distance(x, t));
    }
  return std::sqrt(best);
}

double mean_edge_length(const QuadMesh& mesh, int v, const std::vector<int>& quads) {
  double sum = 0;
  int count = 0;
  for (int q : quads)
    for (int k = 0; k < 4; ++k)
      if (mesh.Q(q, k) == v) {
        sum += (mesh.V.row(mesh.Q(q, (k + 1) % 4)) - mesh.V.row(v)).norm() +
               (mesh.V.row(mesh.Q(q, (k + 3) % 4)) - mesh.V.row(v)).norm();
        count += 2;
      }
  return count ? sum / count : 0.0;
}

}  // namespace polypipe::detail
