#include "planar_untangle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include <LBFGS.h>

namespace polypipe::detail {

namespace {

// Corner k of a quad: its two edges, to corner k + 1 and to corner k - 1,
// and their reference lengths (the rectangle's sides alternate).
struct Corner {
  int at, next, previous;
  double next_length, previous_length;
};

Corner corner(const PlanarQuads& p, size_t q, int k) {
  const std::array<int, 4>& c = p.quads[q];
  const double a = p.sides[q][0], b = p.sides[q][1];
  return {c[k], c[(k + 1) % 4], c[(k + 3) % 4], k % 2 == 0 ? a : b, k % 2 == 0 ? b : a};
}

// Whether a free vertex moves the corner's triangle: one of three fixed
// vertices is as it is, whatever the free ones do.
bool movable(const PlanarQuads& p, const Corner& c) {
  return !p.fixed[c.at] || !p.fixed[c.next] || !p.fixed[c.previous];
}

double determinant(const PlanarQuads& p, const Corner& c) {
  const Eigen::Vector2d a = p.at[c.next] - p.at[c.at], b = p.at[c.previous] - p.at[c.at];
  return (a.x() * b.y() - a.y() * b.x()) / (c.next_length * c.previous_length);
}

double chi(double det, double eps) { return 0.5 * (det + std::sqrt(eps * eps + det * det)); }

// The barrier energy as a function of the free vertices' positions, packed as
// one vector (x0, y0, x1, ...).
class Energy {
 public:
  Energy(PlanarQuads& p, double area_weight) : p_(p), lambda_(area_weight), index_(p.at.size(), -1) {
    for (size_t v = 0; v < p.at.size(); ++v)
      if (!p.fixed[v]) index_[v] = static_cast<int>(free_++);
  }

  Eigen::Index size() const { return static_cast<Eigen::Index>(2 * free_); }

  Eigen::VectorXd get() const {
    Eigen::VectorXd x(size());
    for (size_t v = 0; v < p_.at.size(); ++v)
      if (index_[v] >= 0) x.segment<2>(2 * index_[v]) = p_.at[v];
    return x;
  }

  void set(const Eigen::VectorXd& x) {
    for (size_t v = 0; v < p_.at.size(); ++v)
      if (index_[v] >= 0) p_.at[v] = x.segment<2>(2 * index_[v]);
  }

  // Sum over the corners of (|J|_F^2 + lambda (det^2 + 1)) / chi(det, eps)
  // at x; its gradient into `gradient` if given.
  double value(const Eigen::VectorXd& x, double eps, Eigen::VectorXd* gradient) {
    set(x);
    if (gradient) gradient->setZero(size());
    double sum = 0;
    for (size_t q = 0; q < p_.quads.size(); ++q)
      for (int k = 0; k < 4; ++k) {
        const Corner c = corner(p_, q, k);
        if (!movable(p_, c)) continue;
        const Eigen::Vector2d a = p_.at[c.next] - p_.at[c.at], b = p_.at[c.previous] - p_.at[c.at];
        const double la2 = c.next_length * c.next_length, lb2 = c.previous_length * c.previous_length;
        const double scale = 1.0 / (c.next_length * c.previous_length);
        const double det = (a.x() * b.y() - a.y() * b.x()) * scale;
        const double root = std::sqrt(eps * eps + det * det), chi_det = 0.5 * (det + root);
        const double g = a.squaredNorm() / la2 + b.squaredNorm() / lb2 + lambda_ * (det * det + 1);
        sum += g / chi_det;
        if (!gradient) continue;
        const Eigen::Vector2d ddet_a(b.y() * scale, -b.x() * scale), ddet_b(-a.y() * scale, a.x() * scale);
        const double dchi = 0.5 * (1 + det / root);
        // d f / d det, through g's area term and chi
        const double df_det = (2 * lambda_ * det * chi_det - g * dchi) / (chi_det * chi_det);
        const Eigen::Vector2d da = 2 * a / (la2 * chi_det) + df_det * ddet_a;
        const Eigen::Vector2d db = 2 * b / (lb2 * chi_det) + df_det * ddet_b;
        add(*gradient, c.next, da);
        add(*gradient, c.previous, db);
        add(*gradient, c.at, -da - db);
      }
    return sum;
  }

 private:
  void add(Eigen::VectorXd& gradient, int v, const Eigen::Vector2d& d) const {
    if (index_[v] >= 0) gradient.segment<2>(2 * index_[v]) += d;
  }

  PlanarQuads& p_;
  const double lambda_;
  std::vector<int> index_;  // #at  free vertex number, or -1
  size_t free_ = 0;
};

// Minimizes the energy at `eps` from and into x with LBFGSpp's L-BFGS
// (memory 8, backtracking Armijo line search). The line search throws when
// it cannot go on (runtime_error: no step lowers the energy, the barrier's
// valley being narrow when eps is small; logic_error: rounding made the
// direction uphill); x is then the lowest point evaluated, as after a
// normal return. Returns the energy there.
double minimize(Energy& e, Eigen::VectorXd& x, double eps, int iterations) {
  LBFGSpp::LBFGSParam<double> param;
  param.m = 8;
  param.epsilon = 1e-9;
  param.epsilon_rel = 0;
  param.max_iterations = iterations;
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x = x;
  auto f = [&](const Eigen::VectorXd& at, Eigen::VectorXd& gradient) {
    const double value = e.value(at, eps, &gradient);
    if (value < best) best = value, best_x = at;
    return value;
  };
  LBFGSpp::LBFGSSolver<double> solver(param);
  double fx = 0;
  try {
    solver.minimize(f, x, fx);
  } catch (const std::runtime_error&) {
  } catch (const std::logic_error&) {
  }
  x = best_x;
  e.set(x);
  return best;
}

// The quads that have a free corner.
std::vector<std::array<int, 4>> movable_quads(const PlanarQuads& p) {
  std::vector<std::array<int, 4>> quads;
  for (const std::array<int, 4>& c : p.quads)
    if (std::any_of(c.begin(), c.end(), [&](int v) { return !p.fixed[v]; })) quads.push_back(c);
  return quads;
}

// Whether the stall rule gives the rounds up: `smallest` holds each round's
// smallest corner determinant so far. Not in the first 2 stall_window
// rounds, which rise unevenly (camel at 8000 quads: -0.27, -0.05, -0.09,
// -0.07, then up to 0.005).
bool stalled(const std::vector<double>& smallest, const PlanarUntangleOptions& o) {
  const int round = static_cast<int>(smallest.size()) - 1;
  if (o.stall_window <= 0 || round < 2 * o.stall_window || smallest.back() > 0) return false;
  const double rise = (smallest.back() - smallest[round - o.stall_window]) / o.stall_window;
  const double best = *std::max_element(smallest.begin(), smallest.end());
  return best + o.stall_margin * (o.rounds - 1 - round) * std::max(rise, 0.0) < 0;
}

}  // namespace

bool rim_admits_fold_free(const PlanarQuads& p) {
  const std::vector<std::array<int, 4>> quads = movable_quads(p);
  std::map<std::pair<int, int>, int> edges;  // directed, as the quads run
  for (const std::array<int, 4>& c : quads)
    for (int k = 0; k < 4; ++k) ++edges[{c[k], c[(k + 1) % 4]}];
  std::map<int, int> next;  // along the rim
  for (const auto& [e, n] : edges) {
    if (n != 1) return true;
    if (edges.count({e.second, e.first}) == 0 && !next.emplace(e.first, e.second).second) return true;
  }
  std::vector<char> used(p.at.size(), 0);
  for (const std::array<int, 4>& c : quads)
    for (int v : c) used[v] = 1;
  const long vertices = std::count(used.begin(), used.end(), 1);
  const long inner_edges = static_cast<long>(edges.size() - next.size()) / 2;
  if (next.empty() || vertices - inner_edges - static_cast<long>(next.size()) + static_cast<long>(quads.size()) != 1)
    return true;
  // Along the rim from its first edge back to it, turning at each vertex.
  double turning = 0;
  size_t steps = 0;
  const int start = next.begin()->first;
  int from = start, at = next.begin()->second;
  do {
    const auto to = next.find(at);
    if (to == next.end()) return true;
    const Eigen::Vector2d a = p.at[at] - p.at[from], b = p.at[to->second] - p.at[at];
    if (a.squaredNorm() == 0 || b.squaredNorm() == 0) return true;
    turning += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    from = at, at = to->second;
  } while (from != start && ++steps < next.size());
  // One cycle through every rim edge, else not a disc.
  if (from != start || steps + 1 != next.size()) return true;
  return std::lround(turning / (2 * EIGEN_PI)) >= 1;
}

double smallest_corner_determinant(const PlanarQuads& p) {
  double smallest = std::numeric_limits<double>::infinity();
  for (size_t q = 0; q < p.quads.size(); ++q)
    for (int k = 0; k < 4; ++k) {
      const Corner c = corner(p, q, k);
      if (movable(p, c)) smallest = std::min(smallest, determinant(p, c));
    }
  return smallest;
}

bool untangle_in_plane(PlanarQuads& p, const PlanarUntangleOptions& options) {
  Energy e(p, options.area_weight);
  if (e.size() == 0) return smallest_corner_determinant(p) > 0;
  if (!rim_admits_fold_free(p)) return false;
  Eigen::VectorXd x = e.get();
  double smallest = smallest_corner_determinant(p);
  std::vector<double> smallest_by_round;
  // The schedule of eps is the paper's: lowered while the energy falls,
  // down to 1e-10 once nothing is folded.
  double eps = std::sqrt(1e-8 + 0.04 * std::pow(std::min(smallest, 0.0), 2));
  for (int round = 0; round < options.rounds; ++round) {
    const double before = e.value(x, eps, nullptr);
    const double after = minimize(e, x, eps, options.iterations);
    smallest = smallest_corner_determinant(p);
    const double sigma = std::max(1 - after / before, 0.1);
    const double mu = (1 - sigma) * chi(smallest, eps);
    eps = smallest < mu ? 2 * std::sqrt(mu * (mu - smallest)) : 1e-10;
    if (smallest > 0 && std::abs(before - after) / after < 1e-4) break;
    smallest_by_round.push_back(smallest);
    if (stalled(smallest_by_round, options)) return false;
  }
  return smallest > 0;
}

}  // namespace polypipe::detail
