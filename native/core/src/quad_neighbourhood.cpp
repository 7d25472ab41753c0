#include "quad_neighbourhood.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/squared_distance_3.h>

#include "polypipe/metrics.h"

namespace polypipe::detail {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;

Kernel::Point_3 cgal_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// Squared distance from p to quad q as the four triangles of its two
// diagonal splits (infinite if all four are degenerate).
double squared_distance_to_quad(const QuadMesh& mesh, int q, const Eigen::Vector3d& p) {
  const Kernel::Point_3 x = cgal_point(p);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 4; ++k) {
    const Kernel::Triangle_3 t(cgal_point(mesh.V.row(mesh.Q(q, k))), cgal_point(mesh.V.row(mesh.Q(q, (k + 1) % 4))),
                               cgal_point(mesh.V.row(mesh.Q(q, (k + 2) % 4))));
    if (!t.is_degenerate()) best = std::min(best, CGAL::squared_distance(x, t));
  }
  return best;
}

}  // namespace

std::vector<std::vector<int>> quads_of_vertices(const QuadMesh& mesh) {
  std::vector<std::vector<int>> quads(mesh.V.rows());
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q)
    for (int k = 0; k < 4; ++k) quads.at(mesh.Q(q, k)).push_back(static_cast<int>(q));
  return quads;
}

std::vector<int> corners_of(const QuadMesh& mesh, const std::vector<int>& quads) {
  std::vector<int> corners;
  for (int q : quads)
    for (int k = 0; k < 4; ++k) corners.push_back(mesh.Q(q, k));
  std::sort(corners.begin(), corners.end());
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  return corners;
}

std::vector<int> quads_of(const std::vector<std::vector<int>>& quads_of_vertex, const std::vector<int>& vertices) {
  std::vector<int> quads;
  for (int v : vertices) quads.insert(quads.end(), quads_of_vertex[v].begin(), quads_of_vertex[v].end());
  std::sort(quads.begin(), quads.end());
  quads.erase(std::unique(quads.begin(), quads.end()), quads.end());
  return quads;
}

double worst_jacobian(const QuadMesh& mesh, const std::vector<int>& quads) {
  double worst = 1.0;
  for (int q : quads) worst = std::min(worst, quad_min_scaled_jacobian(mesh, q));
  return worst;
}

double facing_cosine(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal) {
  std::array<Eigen::Vector3d, 4> p;
  Eigen::Vector3d under = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    p[k] = mesh.V.row(mesh.Q(q, k)).transpose();
    under += normal[mesh.Q(q, k)];
  }
  return quad_facing_cosine(p, under);
}

bool turned_over(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal) {
  return facing_cosine(mesh, q, normal) < 0;
}

int count_turned_over(const QuadMesh& mesh, const std::vector<int>& quads, const std::vector<Eigen::Vector3d>& normal) {
  return static_cast<int>(
      std::count_if(quads.begin(), quads.end(), [&](int q) { return turned_over(mesh, q, normal); }));
}

double distance_to_quads(const QuadMesh& mesh, const std::vector<int>& quads, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int q : quads) best = std::min(best, squared_distance_to_quad(mesh, q, p));
  return std::sqrt(best);
}

double distance_to_quad(const QuadMesh& mesh, int q, const Eigen::Vector3d& p) {
  return std::sqrt(squared_distance_to_quad(mesh, q, p));
}

std::pair<int, int> neighbours_in_quad(const QuadMesh& mesh, int q, int v) {
  int k = 0;
  while (mesh.Q(q, k) != v) ++k;
  return {mesh.Q(q, (k + 1) % 4), mesh.Q(q, (k + 3) % 4)};
}

Eigen::Vector3d neighbour_mean(const QuadMesh& mesh, const std::vector<int>& quads, int v) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (int q : quads)
    for (int k = 0; k < 4; ++k)
      if (mesh.Q(q, k) == v) {
        sum += mesh.V.row(mesh.Q(q, (k + 1) % 4)).transpose() + mesh.V.row(mesh.Q(q, (k + 3) % 4)).transpose();
        count += 2;
      }
  return sum / count;
}

Eigen::Vector3d pulled_towards_others(const QuadMesh& mesh, int q, int k, double t) {
  Eigen::Vector3d others = Eigen::Vector3d::Zero();
  for (int j = 1; j < 4; ++j) others += mesh.V.row(mesh.Q(q, (k + j) % 4)).transpose() / 3;
  return others + t * (mesh.V.row(mesh.Q(q, k)).transpose() - others);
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

double mean_edge_length_of(const QuadMesh& mesh, const std::vector<int>& vertices,
                           const std::vector<std::vector<int>>& quads_of_vertex) {
  double edge = 0;
  for (int v : vertices) edge += mean_edge_length(mesh, v, quads_of_vertex[v]) / vertices.size();
  return edge;
}

std::vector<Eigen::Vector3d> compass_steps(const Eigen::Vector3d& n, double step, int directions) {
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<Eigen::Vector3d> steps;
  for (int k = 0; k < directions; ++k) {
    const double a = 2 * EIGEN_PI * k / directions;
    steps.push_back(step * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  return steps;
}

std::vector<RowMatrix3d> blend_partners(const std::vector<QuadMesh*>& meshes, int reference, size_t i) {
  // Alignments again for each model: the moves before change them a little.
  std::vector<Eigen::Matrix4d> onto_reference(meshes.size());
  for (size_t k = 0; k < meshes.size(); ++k)
    onto_reference[k] = Eigen::umeyama(meshes[k]->V.transpose(), meshes[reference]->V.transpose(), true);
  std::vector<RowMatrix3d> partners;
  for (size_t j = 0; j < meshes.size(); ++j) {
    if (j == i) continue;
    const Eigen::Matrix4d M = onto_reference[i].inverse() * onto_reference[j];
    partners.push_back(
        ((meshes[j]->V * M.topLeftCorner<3, 3>().transpose()).rowwise() + M.topRightCorner<3, 1>().transpose()).eval());
  }
  return partners;
}

}  // namespace polypipe::detail
