#include "polypipe/fair.h"

#include <algorithm>
#include <string>

#include <Eigen/Geometry>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"

namespace polypipe {

namespace {

// Quality floor below which fairing may not push a quad that was above it.
constexpr double kGoodEnough = 0.5;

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

// Area-weighted centroid of the vertex's quads (each quad's area from its
// diagonals, so a dart still counts with its true size).
Eigen::Vector3d quad_centroid_target(const QuadMesh& mesh, const std::vector<int>& quads) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double total = 0;
  for (int q : quads) {
    const Eigen::Vector3d a = mesh.V.row(mesh.Q(q, 0)), b = mesh.V.row(mesh.Q(q, 1));
    const Eigen::Vector3d c = mesh.V.row(mesh.Q(q, 2)), d = mesh.V.row(mesh.Q(q, 3));
    const double area = 0.5 * (c - a).cross(d - b).norm();
    sum += area * (a + b + c + d) / 4;
    total += area;
  }
  return total > 0 ? Eigen::Vector3d(sum / total) : Eigen::Vector3d(mesh.V.row(mesh.Q(quads[0], 0)));
}

Eigen::Vector3d face_normal(const TriMesh& m, int f) {
  const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

}  // namespace

FairingResult fair_quad_mesh(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                             const FairingOptions& options, const Progress& progress) {
  if (static_cast<Eigen::Index>(fixed.size()) != mesh.V.rows())
    throw Error("fairing: " + std::to_string(fixed.size()) + " fixed flags for " +
                std::to_string(mesh.V.rows()) + " vertices");
  if (!(options.step > 0 && options.step <= 1)) throw Error("fairing: step must lie in (0, 1]");
  const std::vector<std::vector<int>> quads = quads_of_vertices(mesh);
  FairingResult result;
  progress.report("fair", 0.0);
  for (int sweep = 0; sweep < options.iterations; ++sweep) {
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      if (fixed[v] || quads[v].empty()) continue;
      const double before = worst_jacobian(mesh, quads[v]);
      if (before >= options.poor_quality) continue;
      const Eigen::Vector3d x = mesh.V.row(v);
      const SurfacePoint here = surface.closest_point(x);
      const Eigen::Vector3d n = face_normal(surface.mesh(), here.face);
      Eigen::Vector3d d = options.step * (quad_centroid_target(mesh, quads[v]) - x);
      d -= d.dot(n) * n;  // tangential only: the surface, not the mesh, says where normal is
      const Eigen::Vector3d moved = surface.closest_point(x + d).position;
      mesh.V.row(v) = moved.transpose();
      if (worst_jacobian(mesh, quads[v]) >= std::min(before, kGoodEnough)) {
        ++result.moves;
      } else {
        mesh.V.row(v) = x.transpose();
        ++result.rejected;
      }
    }
    ++result.sweeps;
    progress.report("fair", static_cast<double>(sweep + 1) / options.iterations);
  }
  return result;
}

}  // namespace polypipe
