#include "polypipe/fair.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Geometry>

#include <tbb/parallel_for.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "quad_neighbourhood.h"

namespace polypipe {

namespace {

using detail::count_turned_over;
using detail::distance_to_quads;
using detail::mean_edge_length;
using detail::quads_of_vertices;

// Quality floor below which fairing may not push a quad that was above it.
constexpr double kGoodEnough = 0.5;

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

// The edge neighbours of vertex c counter-clockwise about it, or empty where
// its quads do not close up into one fan.
std::vector<int> fan_of(const QuadMesh& mesh, int c, const std::vector<int>& quads) {
  // Per quad, the neighbour after c and the one before it: CCW about c the
  // quad's wedge runs from the first to the second.
  std::vector<std::pair<int, int>> wedges;
  for (int q : quads) wedges.push_back(detail::neighbours_in_quad(mesh, q, c));
  std::vector<int> fan{wedges[0].first};
  int next = wedges[0].second;
  while (next != fan.front()) {
    if (fan.size() == wedges.size()) return {};
    fan.push_back(next);
    const auto w = std::find_if(wedges.begin(), wedges.end(), [&](const auto& p) { return p.first == next; });
    if (w == wedges.end()) return {};
    next = w->second;
  }
  return fan.size() == wedges.size() ? fan : std::vector<int>{};
}

// Where the neighbours of c would be if their directions about c, in its
// tangent plane, were evenly spread (each keeps its distance), turned as a
// whole to the least-squares fit of where they are. Balances the quads'
// angles at c, which the centroid step cannot: a dart's reflex corner there
// is fixed only by turning the rows that leave c.
std::vector<Eigen::Vector3d> spread_fan(const QuadMesh& mesh, int c, const std::vector<int>& fan,
                                        const Eigen::Vector3d& normal) {
  const Eigen::Vector3d x = mesh.V.row(c);
  Eigen::Vector3d e1 = Eigen::Vector3d(mesh.V.row(fan[0])) - x;
  e1 = (e1 - e1.dot(normal) * normal).normalized();
  const Eigen::Vector3d e2 = normal.cross(e1);
  const int m = static_cast<int>(fan.size());
  std::vector<double> angle(m), radius(m);
  double offset = 0, previous = 0;
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(mesh.V.row(fan[i])) - x;
    double a = std::atan2(d.dot(e2), d.dot(e1));
    while (a < previous) a += 2 * EIGEN_PI;  // unwrapped, increasing CCW
    angle[i] = previous = a;
    radius[i] = (d - d.dot(normal) * normal).norm();
    offset += (a - 2 * EIGEN_PI * i / m) / m;
  }
  std::vector<Eigen::Vector3d> target(m);
  for (int i = 0; i < m; ++i) {
    const double a = offset + 2 * EIGEN_PI * i / m;
    target[i] = x + radius[i] * (std::cos(a) * e1 + std::sin(a) * e2);
  }
  return target;
}

// Mesh and surface state one fairing run works on.
class Fairer {
 public:
  Fairer(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed, const FairingOptions& o)
      : surface_(surface), mesh_(mesh), fixed_(fixed), options_(o), quads_(quads_of_vertices(mesh)),
        samples_(mesh.V), jacobian_(mesh.Q.rows()) {
    face_.resize(mesh.V.rows());
    normal_.resize(mesh.V.rows());
    // Independent queries, each vertex's own slots: in parallel.
    tbb::parallel_for(Eigen::Index{0}, mesh.V.rows(), [&](Eigen::Index v) {
      face_[v] = surface.closest_point(mesh.V.row(v).transpose()).face;
      normal_[v] = surface.face_normal(face_[v]);
    });
    tbb::parallel_for(Eigen::Index{0}, mesh.Q.rows(),
                      [&](Eigen::Index q) { jacobian_[q] = quad_min_scaled_jacobian(mesh, q); });
  }

  void sweep(FairingResult& result) {
    for (Eigen::Index c = 0; c < mesh_.V.rows(); ++c)
      if (fixed_[c] && !quads_[c].empty() && worst_jacobian(static_cast<int>(c)) < options_.poor_quality)
        balance_fan(static_cast<int>(c), result);
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v) {
      if (fixed_[v] || quads_[v].empty()) continue;
      if (worst_jacobian(static_cast<int>(v)) >= options_.poor_quality) continue;
      try_move(static_cast<int>(v), quad_centroid_target(mesh_, quads_[v]), result);
    }
  }

 private:
  // The smallest scaled Jacobian of v's quads, as detail::worst_jacobian
  // gives it, from the kept values.
  double worst_jacobian(int v) const {
    double worst = 1.0;
    for (int q : quads_[v]) worst = std::min(worst, jacobian_[q]);
    return worst;
  }

  void balance_fan(int c, FairingResult& result) {
    const std::vector<int> fan = fan_of(mesh_, c, quads_[c]);
    if (fan.size() < 3) return;
    const std::vector<Eigen::Vector3d> target = spread_fan(mesh_, c, fan, normal_[c]);
    for (size_t i = 0; i < fan.size(); ++i)
      if (!fixed_[fan[i]]) try_move(fan[i], target[i], result);
  }

  // Moves v part of the way to `target`, tangentially, then onto the
  // surface; undoes it if a quad of v would get worse than allowed, or if
  // v's quads would leave its sample (the surface point the map put there)
  // further than options.sample_drift of their edges: otherwise vertices
  // on a claw or ear tip slide off it and the mesh cuts the tip. Also undone
  // if it turns more of v's quads over on the surface (metrics.h,
  // surface_facing), which the scaled Jacobian about a quad's own normal
  // cannot see: a quad pulled across a fold comes out well shaped but
  // facing inwards (camel at 10,000 quads: 33 turned over after sampling,
  // 57 after fairing without this rule).
  void try_move(int v, const Eigen::Vector3d& target, FairingResult& result) {
    const Eigen::Vector3d x = mesh_.V.row(v);
    const Eigen::Vector3d n = normal_[v];
    Eigen::Vector3d d = options_.step * (target - x);
    d -= d.dot(n) * n;  // tangential only: the surface, not the mesh, says where normal is
    const double before = worst_jacobian(v);
    const int turned_before = count_turned_over(mesh_, quads_[v], normal_);
    const double reach = options_.sample_drift * mean_edge_length(mesh_, v, quads_[v]);
    const SurfacePoint to = surface_.closest_point(x + d, face_[v]);
    mesh_.V.row(v) = to.position.transpose();
    normal_[v] = surface_.face_normal(to.face);
    moved_jacobian_.clear();
    double after = 1.0;
    for (int q : quads_[v]) {
      moved_jacobian_.push_back(quad_min_scaled_jacobian(mesh_, q));
      after = std::min(after, moved_jacobian_.back());
    }
    if (after >= std::min(before, kGoodEnough) &&
        count_turned_over(mesh_, quads_[v], normal_) <= turned_before &&
        distance_to_quads(mesh_, quads_[v], samples_.row(v)) <= reach) {
      ++result.moves;
      face_[v] = to.face;
      for (size_t i = 0; i < quads_[v].size(); ++i) jacobian_[quads_[v][i]] = moved_jacobian_[i];
    } else {
      mesh_.V.row(v) = x.transpose();
      normal_[v] = n;
      ++result.rejected;
    }
  }

  const SurfaceQuery& surface_;
  QuadMesh& mesh_;
  const std::vector<char>& fixed_;
  const FairingOptions& options_;
  const std::vector<std::vector<int>> quads_;
  const RowMatrix3d samples_;  // #V  positions before fairing
  std::vector<Eigen::Vector3d> normal_;  // #V  unit surface normal under each vertex where it is now
  // #V  the triangle under each vertex: where the search for its next
  // position starts (SurfaceQuery::closest_point gives the same answer
  // from any start, sooner from a near one)
  std::vector<int> face_;
  // #Q  each quad's smallest scaled Jacobian where its corners are now: a
  // sweep asks it of every vertex's quads, four times per quad, and only a
  // kept move changes it
  std::vector<double> jacobian_;
  std::vector<double> moved_jacobian_;  // try_move's scratch: v's quads after the trial move
};

}  // namespace

FairingResult fair_quad_mesh(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                             const FairingOptions& options, const Progress& progress) {
  if (static_cast<Eigen::Index>(fixed.size()) != mesh.V.rows())
    throw Error("fairing: " + std::to_string(fixed.size()) + " fixed flags for " +
                std::to_string(mesh.V.rows()) + " vertices");
  if (!(options.step > 0 && options.step <= 1)) throw Error("fairing: step must lie in (0, 1]");
  Fairer fairer(surface, mesh, fixed, options);
  FairingResult result;
  progress.report("fair", 0.0);
  for (int sweep = 0; sweep < options.iterations; ++sweep) {
    fairer.sweep(result);
    ++result.sweeps;
    progress.report("fair", static_cast<double>(sweep + 1) / options.iterations);
  }
  return result;
}

}  // namespace polypipe
