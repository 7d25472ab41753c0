#include "polypipe/tips.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>

#include <tbb/parallel_for.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "grouped_by_key.h"
#include "quad_neighbourhood.h"

namespace polypipe {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The two-sided distances round a move: from the input points there to the
// quads, and from the changed quads' centres and edge midpoints to the surface.
struct Local {
  double tip = 0;            // the tip's own distance to the quads
  std::vector<double> each;  // every distance, in order
  double squares = 0;        // sum of all the squared distances
};

// What TipReacher::run() finds of every input vertex, kept from round to
// round of reach_tips: a round moves a few dozen quad vertices, and only what
// reads one of them is found again (the rest ends as a new search would).
struct Scan {
  explicit Scan(const QuadMesh& mesh) : quads(detail::quads_of_vertices(mesh)) {}
  const std::vector<std::vector<int>> quads;  // #V  quads at each vertex (the moves keep the connectivity)
  // Breadth first from each component's first vertex (found by brute force,
  // parent -1), each later one walked to from its parent's nearest quad vertex.
  std::vector<int> order, parent;  // #input V
  std::vector<int> nearest;        // #input V  nearest quad vertex (TipReacher::find_nearest)
  // The quad vertices each walk went through (its start to its end), in `order`
  detail::Grouped<int> path;
  std::vector<double> ratio;  // #input V  distance to the quads round `nearest`, in its edge_
  RowMatrix3d at;             // the quads' vertices when found
  std::vector<double> edge;   // edge_ then
};

class TipReacher {
 public:
  // `faces_at`: the input faces at each input vertex; `scan`: the last
  // round's (empty before the first).
  TipReacher(const TriMesh& input, const detail::Grouped<int>& faces_at, const SurfaceQuery& surface, QuadMesh& mesh,
             const std::vector<char>& fixed, const TipOptions& options, const std::vector<RowMatrix3d>& blend_with,
             Scan& scan)
      : input_(input), faces_at_(faces_at), surface_(surface), mesh_(mesh), fixed_(fixed), options_(options),
        blend_with_(blend_with), scan_(scan), quads_(scan.quads), nearest_(scan.nearest), edge_(mesh.V.rows(), 0.0),
        moved_(mesh.V.rows(), 0), face_(mesh.V.rows(), -1), normal_(mesh.V.rows(), Eigen::Vector3d::Zero()) {
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
      if (!quads_[v].empty()) edge_[v] = detail::mean_edge_length(mesh, static_cast<int>(v), quads_[v]);
    // Where the quads are longer than most (stretched over a claw), the
    // whole mesh's mean is the unit: half a long edge is no small distance.
    double mean = 0;
    for (double e : edge_) mean += e / edge_.size();
    for (double& e : edge_) e = std::min(e, mean);
  }

  TipResult run() {
    TipResult result;
    const Eigen::Index n = input_.V.rows();
    const bool first = scan_.order.empty();
    const std::vector<char> near_moved = first ? std::vector<char>() : near_moved_vertices();
    std::vector<char> changed(n, 0);  // nearest_ changed
    find_nearest(near_moved, changed);
    // Per input vertex, its distance to the quads round its nearest quad
    // vertex, in their mean edge length: an upper bound of its distance to
    // the quads. Only past min_distance is it measured on the quads' triangles:
    // within a quad every point lies within 0.36 of its edge (for a square)
    // of a corner, an edge midpoint or the centre. After a round, only where
    // that vertex, its quads or its edge_ changed.
    std::vector<double>& ratio = scan_.ratio;
    ratio.resize(n, 0.0);
    tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index i) {
      const int v = nearest_[i];
      if (!first && !changed[i] && !near_moved[v] && edge_[v] == scan_.edge[v]) return;
      ratio[i] = 0;
      if (edge_[v] <= 0) return;
      const Eigen::Vector3d p = input_.V.row(i).transpose();
      double d = (mesh_.V.row(v).transpose() - p).norm();
      for (int q : quads_[v]) {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        for (int k = 0; k < 4; ++k) {
          centre += mesh_.V.row(mesh_.Q(q, k)).transpose() / 4;
          if (mesh_.Q(q, k) == v)
            d = std::min(d, (0.5 * (mesh_.V.row(v) + mesh_.V.row(mesh_.Q(q, (k + 1) % 4))).transpose() - p).norm());
        }
        d = std::min(d, (centre - p).norm());
      }
      if (d > options_.min_distance * edge_[v]) d = detail::distance_to_quads(mesh_, quads_[v], p);
      ratio[i] = d / edge_[v];
    });
    scan_.at = mesh_.V;
    scan_.edge = edge_;
    // The input vertices nearest to each quad vertex: those a move there may
    // bring nearer or farther.
    bucket_ = detail::grouped_by_key<int>(mesh_.V.rows(), [&](auto&& emit) {
      for (Eigen::Index i = 0; i < n; ++i) emit(nearest_[i], static_cast<int>(i));
    });
    std::vector<int> candidates;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(ratio[i] > options_.min_distance)) continue;
      bool peak = true;
      for_input_neighbours(static_cast<int>(i), [&](int j) {
        peak = peak && (ratio[j] < ratio[i] || (ratio[j] == ratio[i] && j >= i));
      });
      if (peak) candidates.push_back(static_cast<int>(i));
    }
    std::sort(candidates.begin(), candidates.end(),
              [&](int a, int b) { return ratio[a] > ratio[b] || (ratio[a] == ratio[b] && a < b); });
    std::vector<int> tips;
    for (int c : candidates) {
      const Eigen::Vector3d tip = input_.V.row(c).transpose();
      // Measured again after the moves before (which may have reached this
      // one already).
      std::vector<int> round;
      const double d = tip_distance(tip, &round);
      if (d <= options_.min_distance) continue;
      tips.push_back(c);
      result.worst_before = std::max(result.worst_before, d);
      if (reach(c, tip, round))
        ++result.moved;
      else
        ++result.refused;
    }
    result.candidates = static_cast<int>(tips.size());
    for (int c : tips) result.worst_after = std::max(result.worst_after, tip_distance(input_.V.row(c).transpose()));
    return result;
  }

 private:
  // The tip's distance to the quads round its nearest quad vertex of all, in
  // that vertex's unit edge_; `round` (if given) gets that vertex's quads'
  // corners. The walk of find_nearest() may have stopped on a thin part's
  // other side: from the nearest of all (a few candidates, a few
  // microseconds each) it is measured again.
  double tip_distance(const Eigen::Vector3d& tip, std::vector<int>* round = nullptr) const {
    const int near = nearest_of_all(tip);
    std::vector<int> corners = detail::corners_of(mesh_, quads_[near]);
    const double d = detail::distance_to_quads(mesh_, detail::quads_of(quads_, corners), tip) / edge_[near];
    if (round) *round = std::move(corners);
    return d;
  }

  template <class F>
  void for_input_neighbours(int i, const F& f) const {
    for (size_t at = faces_at_.start[i]; at < faces_at_.start[i + 1]; ++at)
      for (int k = 0; k < 3; ++k)
        if (input_.F(faces_at_.values[at], k) != i) f(input_.F(faces_at_.values[at], k));
  }

  // From `start`, along the quads to nearer vertices while there is one: the
  // quad vertex nearest to p but for a thin part's other side (which is not
  // the side that matters). `path` gets the vertices whose quads it looked at.
  int walk(const Eigen::Vector3d& p, int start, std::vector<int>& path) const {
    int at = start;
    double best = (mesh_.V.row(at).transpose() - p).squaredNorm();
    for (int from = -1; from != at;) {
      from = at;
      path.push_back(from);
      for (int q : quads_[from])
        for (int k = 0; k < 4; ++k) {
          const int u = mesh_.Q(q, k);
          const double d = (mesh_.V.row(u).transpose() - p).squaredNorm();
          if (d < best) best = d, at = u;
        }
    }
    return at;
  }

  int nearest_of_all(const Eigen::Vector3d& p) const {
    int best = 0;
    double best_distance = kInfinity;
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v) {
      const double d = (mesh_.V.row(v).transpose() - p).squaredNorm();
      if (d < best_distance && !quads_[v].empty()) best_distance = d, best = static_cast<int>(v);
    }
    return best;
  }

  // The quad vertices that share a quad with one moved since the last scan:
  // the walks and distances that read no other are as they were.
  std::vector<char> near_moved_vertices() const {
    std::vector<char> near(mesh_.V.rows(), 0);
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v)
      if (mesh_.V.row(v) != scan_.at.row(v))
        for (int q : quads_[v])
          for (int k = 0; k < 4; ++k) near[mesh_.Q(q, k)] = 1;
    return near;
  }

  // The breadth-first order of the input vertices from one per component
  // (the first not reached yet), each with the neighbour it is reached from.
  void order_input() {
    const Eigen::Index n = input_.V.rows();
    scan_.parent.assign(n, -1);
    std::vector<char> reached(n, 0);
    for (Eigen::Index s = 0; s < n; ++s) {
      if (reached[s]) continue;
      reached[s] = 1;
      const size_t head_start = scan_.order.size();
      scan_.order.push_back(static_cast<int>(s));
      for (size_t head = head_start; head < scan_.order.size(); ++head)
        for_input_neighbours(scan_.order[head], [&](int j) {
          if (reached[j]) return;
          reached[j] = 1;
          scan_.parent[j] = scan_.order[head];
          scan_.order.push_back(j);
        });
    }
  }

  // nearest_ for every input vertex: walked to from an edge neighbour's, in
  // breadth-first order from one vertex per component found by brute force.
  // After a round, a walk is walked again only where its start changed or it
  // looked at the quads of a vertex `near_moved` (it read a moved position);
  // `changed` marks where nearest_ changed.
  void find_nearest(const std::vector<char>& near_moved, std::vector<char>& changed) {
    const bool first = scan_.order.empty();
    if (first) order_input();
    std::vector<int>& nearest = scan_.nearest;
    nearest.resize(input_.V.rows(), -1);
    detail::Grouped<int> path;
    path.start.push_back(0);
    for (size_t t = 0; t < scan_.order.size(); ++t) {
      const int j = scan_.order[t], parent = scan_.parent[j];
      const Eigen::Vector3d p = input_.V.row(j).transpose();
      const auto old_path = scan_.path.values.begin() + (first ? 0 : scan_.path.start[t]);
      const auto old_end = scan_.path.values.begin() + (first ? 0 : scan_.path.start[t + 1]);
      int found;
      if (parent < 0) {
        found = nearest_of_all(p);
      } else if (!first && !changed[parent] && std::none_of(old_path, old_end, [&](int u) { return near_moved[u]; })) {
        found = nearest[j];
        path.values.insert(path.values.end(), old_path, old_end);
      } else {
        found = walk(p, nearest[parent], path.values);
      }
      changed[j] = first || found != nearest[j];
      nearest[j] = found;
      path.start.push_back(path.values.size());
    }
    scan_.path = std::move(path);
  }

  // Tries the free quad vertices among `round` nearest to the tip (input
  // vertex c), each moved the fractions of the way there, alone and then
  // with the rings round it pulled after it; keeps the first move accepted.
  bool reach(int c, const Eigen::Vector3d& tip, std::vector<int> round) {
    round.erase(std::remove_if(round.begin(), round.end(), [&](int v) { return fixed_[v] || moved_[v]; }),
                round.end());
    std::sort(round.begin(), round.end(), [&](int a, int b) {
      const double da = (mesh_.V.row(a).transpose() - tip).norm(), db = (mesh_.V.row(b).transpose() - tip).norm();
      return da < db || (da == db && a < b);
    });
    const size_t tried = std::min(round.size(), static_cast<size_t>(options_.vertices_tried));
    for (size_t k = 0; k < tried; ++k)
      for (double fraction : options_.fractions)
        for (double pull : options_.pulls)
          if (try_move(c, tip, round[k], fraction, pull)) return true;
    return false;
  }

  // v and, with a pull, the free vertices up to pull_rings edges from it,
  // each with the share of v's move it follows (pull^ring).
  std::vector<std::pair<int, double>> moving_with(int v, double pull) const {
    std::vector<std::pair<int, double>> moving = {{v, 1.0}};
    std::vector<int> ring = {v}, seen = {v};
    for (int r = 1; pull > 0 && r <= options_.pull_rings; ++r) {
      std::vector<int> next;
      for (int a : ring)
        for (int q : quads_[a])
          for (int k = 0; k < 4; ++k)
            if (mesh_.Q(q, k) == a)
              for (int side : {1, 3}) {
                const int u = mesh_.Q(q, (k + side) % 4);
                if (std::find(seen.begin(), seen.end(), u) != seen.end()) continue;
                seen.push_back(u);
                next.push_back(u);
                if (!fixed_[u] && !moved_[u]) moving.emplace_back(u, std::pow(pull, r));
              }
      ring = next;
    }
    return moving;
  }

  // Moves v `fraction` of the way onto the tip (input vertex c), the
  // vertices round it by their share of that (then onto the surface);
  // undone unless no quad there (nor its blends) gets inverted, poorer than
  // the target or turned over, the tip's distance to the quads falls by the
  // gain, the summed squared two-sided distances round it do not grow and
  // none of them grows past the threshold and the tip's new distance.
  bool try_move(int c, const Eigen::Vector3d& tip, int v, double fraction, double pull) {
    const std::vector<std::pair<int, double>> moving = moving_with(v, pull);
    std::vector<int> moved;
    for (const auto& m : moving) moved.push_back(m.first);
    const std::vector<int> changed = detail::quads_of(quads_, moved);
    const std::vector<double> quality_before = qualities(changed);
    const std::vector<char> turned_before = turned(changed);
    const Placement saved = placement_of(moved);
    const auto place = [&] {
      put(v, surface_.closest_point(saved.position[0] + fraction * (tip - saved.position[0]), saved.face[0]));
      const Eigen::Vector3d step = mesh_.V.row(v).transpose() - saved.position[0];
      for (size_t k = 1; k < moving.size(); ++k)
        put(moved[k], surface_.closest_point(saved.position[k] + moving[k].second * step, saved.face[k]));
      // Then the pulled ones are smoothed half-way to their neighbours' mean
      // at a time, v held at the tip: pulled alone they crowd against it.
      for (int sweep = 0; moving.size() > 1 && sweep < options_.relax_sweeps; ++sweep)
        for (size_t k = 1; k < moving.size(); ++k) {
          const Eigen::Vector3d x = mesh_.V.row(moved[k]).transpose();
          const Eigen::Vector3d mean = detail::neighbour_mean(mesh_, quads_[moved[k]], moved[k]);
          put(moved[k], surface_.closest_point(x + 0.5 * (mean - x), face_of(moved[k])));
        }
    };
    // The shape and facing first: they refuse most trials, and cost least.
    place();
    bool keep = true;
    const std::vector<double> quality_after = qualities(changed);
    for (size_t k = 0; keep && k < quality_after.size(); ++k)
      keep = quality_after[k] >= std::min(quality_before[k], options_.target);
    const std::vector<char> turned_after = turned(changed);
    for (size_t k = 0; keep && k < turned_after.size(); ++k) keep = turned_after[k] <= turned_before[k];
    if (keep) {
      // The distances before are measured with the vertices put back (once
      // for all trials that change these quads), then the move is put again
      // as placed, not placed anew.
      const Placement placed = placement_of(moved);
      restore(moved, saved);
      const Before& before = before_move(c, changed);
      restore(moved, placed);
      // Nor may another point or quad there get farther than the threshold,
      // the tip now, and it was: a move that uncovers a nose while reaching a
      // chin is no gain.
      keep = gains(before, moved, options_.min_distance * edge_[v]);
    }
    if (!keep) {
      restore(moved, saved);
      return false;
    }
    for (int u : moved) moved_[u] = 1;
    before_.clear();  // the quads have moved
    before_distance_.clear();
    return true;
  }

  // Where `vertices` stand: positions and the triangles under them.
  struct Placement {
    std::vector<Eigen::Vector3d> position;
    std::vector<int> face;
  };
  Placement placement_of(const std::vector<int>& vertices) {
    Placement p;
    for (int u : vertices) {
      p.position.push_back(mesh_.V.row(u).transpose());
      p.face.push_back(face_of(u));
    }
    return p;
  }
  void restore(const std::vector<int>& vertices, const Placement& p) {
    for (size_t k = 0; k < vertices.size(); ++k) {
      mesh_.V.row(vertices[k]) = p.position[k].transpose();
      face_[vertices[k]] = p.face[k];
      normal_[vertices[k]] = surface_.face_normal(p.face[k]);
    }
  }

  // Bounding spheres of quads (spheres()).
  struct Spheres {
    std::vector<Eigen::Vector3d> centre;
    std::vector<double> radius;
  };

  // The two-sided distances round a move of the quads `changed` before it,
  // for the tip (input vertex c): the input points round it (c first: those
  // whose nearest quad vertex is a corner of a changed quad), the quads round
  // them that do not move (`still`), and Local. The same for every trial on
  // these quads until a move is kept (before_.clear()), so measured once:
  // the trials of one tip differ mostly in how far they move, not in what.
  // A point's distance to the still quads (`fixed_distance`) is measured
  // only as far as its distance to the changed ones (kInfinity if no nearer):
  // most points lie on the changed quads, and only a trial taking those
  // farther needs it farther (gains()).
  struct Before {
    int tip = -1;
    std::vector<int> changed, still;
    Spheres still_spheres;
    std::vector<int> points;
    std::vector<double> fixed_distance;
    Local local;
  };
  const Before& before_move(int c, const std::vector<int>& changed) {
    for (const Before& b : before_)
      if (b.tip == c && b.changed == changed) return b;
    Before b;
    b.tip = c;
    b.changed = changed;
    const std::vector<int> around = detail::corners_of(mesh_, changed);
    const std::vector<int> nearby = detail::quads_of(quads_, around);
    std::set_difference(nearby.begin(), nearby.end(), changed.begin(), changed.end(), std::back_inserter(b.still));
    b.points = {c};
    for (int u : around)
      b.points.insert(b.points.end(), bucket_.values.begin() + bucket_.start[u],
                      bucket_.values.begin() + bucket_.start[u + 1]);
    b.still_spheres = spheres(b.still);
    const Spheres changed_spheres = spheres(changed);
    std::vector<double> point_distance;
    for (int i : b.points) {
      const double to_changed = distance_before(i, changed, changed_spheres, kInfinity);
      const double nearest = distance_before(i, b.still, b.still_spheres, to_changed);
      b.fixed_distance.push_back(nearest < to_changed ? nearest : kInfinity);
      point_distance.push_back(nearest);
    }
    b.local = local(point_distance, changed, changed_spheres);
    before_.push_back(std::move(b));
    return before_.back();
  }

  // Whether the move of `moved` just placed passes try_move's test of the
  // distances against `before`: the tip's falls below `gain` of what it was,
  // none passes both what it was and max(threshold, the tip's new distance),
  // the squares' sum does not grow. Measured as local() does, in its order
  // (so the sum is the same), but stopping at the first that fails (most
  // fail at the tip), and the midpoints of edges that did not move are
  // before's.
  bool gains(const Before& before, const std::vector<int>& moved, double threshold) {
    const std::vector<int>& changed = before.changed;
    const Spheres changed_spheres = spheres(changed);
    const auto distance_of = [&](size_t k) {
      const Eigen::Vector3d p = input_.V.row(before.points[k]).transpose();
      const double d = distance(p, changed, changed_spheres, before.fixed_distance[k]);
      // Farther from the changed quads than it was from any: the still ones
      // count now, measured as far as d.
      if (before.fixed_distance[k] == kInfinity && d > before.local.each[k])
        return distance(p, before.still, before.still_spheres, d);
      return d;
    };
    const double tip = distance_of(0);
    if (!(tip < options_.gain * before.local.tip)) return false;
    threshold = std::max(threshold, tip);
    // The changed quads' own samples (edge midpoints, centres) may leave the
    // surface up to the chord allowance: a strip stretched onto a tail tip
    // sags between its ends.
    const double chord_threshold = std::max(threshold, options_.chord_allowance * before.local.tip);
    double squares = 0;
    size_t at = 0;  // in before.local.each
    const auto within = [&](double d, double limit) {
      squares += d * d;
      return d <= std::max(before.local.each[at++], limit);
    };
    within(tip, threshold);
    for (size_t k = 1; k < before.points.size(); ++k)
      if (!within(distance_of(k), threshold)) return false;
    const auto moves = [&](int u) { return std::find(moved.begin(), moved.end(), u) != moved.end(); };
    for (size_t j = 0; j < changed.size(); ++j) {
      const int q = changed[j];
      for (int k = 0; k < 4; ++k) {
        const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
        const double d = moves(a) || moves(b) ? surface_distance(0.5 * (mesh_.V.row(a) + mesh_.V.row(b)).transpose(), a)
                                               : before.local.each[at];
        if (!within(d, chord_threshold)) return false;
      }
      if (!within(surface_distance(changed_spheres.centre[j], mesh_.Q(q, 0)), chord_threshold)) return false;
    }
    return squares <= before.local.squares;
  }

  // p's distance to the surface, asked from the triangle under quad vertex v.
  double surface_distance(const Eigen::Vector3d& p, int v) {
    return surface_.closest_point(p, face_of(v)).distance;
  }

  // Each quad's bounding sphere about its centre.
  Spheres spheres(const std::vector<int>& quads) const {
    Spheres s;
    for (int q : quads) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k = 0; k < 4; ++k) c += mesh_.V.row(mesh_.Q(q, k)).transpose() / 4;
      double r = 0;
      for (int k = 0; k < 4; ++k) r = std::max(r, (mesh_.V.row(mesh_.Q(q, k)).transpose() - c).norm());
      s.centre.push_back(c);
      s.radius.push_back(r);
    }
    return s;
  }

  // The smaller of `bound` and p's distance to `quads` (with their spheres):
  // a quad whose sphere is no nearer than the best so far is not measured,
  // and the quad whose sphere is nearest is measured first (the others are
  // mostly farther: most then go unmeasured).
  double distance(const Eigen::Vector3d& p, const std::vector<int>& quads, const Spheres& s, double bound) const {
    return nearest_quad(p, quads, s, bound, [&](int q) { return detail::distance_to_quad(mesh_, q, p); });
  }

  // distance() of input vertex i before a move: each of its distances to a
  // quad is remembered until a move is kept (before_distance_), since the
  // trials round one tip, and the tips after it, ask the same points of the
  // same quads again (man at 2000 quads: 485,000 asked, 202,000 different).
  double distance_before(int i, const std::vector<int>& quads, const Spheres& s, double bound) {
    const Eigen::Vector3d p = input_.V.row(i).transpose();
    return nearest_quad(p, quads, s, bound, [&](int q) {
      const auto known = before_distance_.try_emplace(static_cast<uint64_t>(i) << 32 | static_cast<uint32_t>(q), 0.0);
      if (known.second) known.first->second = detail::distance_to_quad(mesh_, q, p);
      return known.first->second;
    });
  }

  // distance() with `measure` (quad -> its distance to p).
  template <class Measure>
  double nearest_quad(const Eigen::Vector3d& p, const std::vector<int>& quads, const Spheres& s, double bound,
                      const Measure& measure) const {
    lower_.resize(quads.size());
    size_t first = 0;
    for (size_t j = 0; j < quads.size(); ++j) {
      lower_[j] = (p - s.centre[j]).norm() - s.radius[j];
      if (lower_[j] < lower_[first]) first = j;
    }
    if (quads.empty() || !(lower_[first] < bound)) return bound;
    bound = std::min(bound, measure(quads[first]));
    for (size_t j = 0; j < quads.size(); ++j)
      if (j != first && lower_[j] < bound) bound = std::min(bound, measure(quads[j]));
    return bound;
  }

  // The points' distances to the quads (`point_distance`, the first the
  // tip's), then the quads `changed`'s (with their spheres) edge midpoints
  // and centres to the surface.
  Local local(const std::vector<double>& point_distance, const std::vector<int>& changed,
              const Spheres& changed_spheres) {
    Local l;
    l.tip = point_distance[0];
    for (double d : point_distance) {
      l.each.push_back(d);
      l.squares += d * d;
    }
    for (size_t j = 0; j < changed.size(); ++j) {
      const int q = changed[j];
      for (int k = 0; k < 4; ++k) {
        const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
        const double d = surface_distance(0.5 * (mesh_.V.row(a) + mesh_.V.row(b)).transpose(), a);
        l.each.push_back(d);
        l.squares += d * d;
      }
      const double d = surface_distance(changed_spheres.centre[j], mesh_.Q(q, 0));
      l.each.push_back(d);
      l.squares += d * d;
    }
    return l;
  }

  // Per quad of `quads`, its scaled Jacobian in the mesh and in each blend.
  std::vector<double> qualities(const std::vector<int>& quads) const {
    std::vector<double> values;
    std::array<Eigen::Vector3d, 4> p, blend;
    for (int q : quads) {
      for (int k = 0; k < 4; ++k) p[k] = mesh_.V.row(mesh_.Q(q, k)).transpose();
      values.push_back(quad_min_scaled_jacobian(p));
      for (const RowMatrix3d& other : blend_with_) {
        for (int k = 0; k < 4; ++k) blend[k] = 0.5 * (p[k] + other.row(mesh_.Q(q, k)).transpose());
        values.push_back(quad_min_scaled_jacobian(blend));
      }
    }
    return values;
  }

  std::vector<char> turned(const std::vector<int>& quads) {
    std::vector<char> t;
    for (int q : quads) {
      for (int k = 0; k < 4; ++k) face_of(mesh_.Q(q, k));
      t.push_back(detail::turned_over(mesh_, q, normal_));
    }
    return t;
  }

  // The input triangle under quad vertex v (asked once, then kept by put()).
  int face_of(int v) {
    if (face_[v] < 0) {
      face_[v] = surface_.closest_point(mesh_.V.row(v).transpose()).face;
      normal_[v] = surface_.face_normal(face_[v]);
    }
    return face_[v];
  }

  void put(int v, const SurfacePoint& p) {
    mesh_.V.row(v) = p.position.transpose();
    face_[v] = p.face;
    normal_[v] = surface_.face_normal(p.face);
  }

  const TriMesh& input_;
  const detail::Grouped<int>& faces_at_;  // #input V  input faces at each input vertex
  const SurfaceQuery& surface_;
  QuadMesh& mesh_;
  const std::vector<char>& fixed_;
  const TipOptions& options_;
  const std::vector<RowMatrix3d>& blend_with_;
  Scan& scan_;
  const std::vector<std::vector<int>>& quads_;  // scan_.quads
  const std::vector<int>& nearest_;             // #input V  scan_.nearest: nearest quad vertex before the moves (walk)
  std::vector<double> edge_;              // #V  unit of distance: mean edge length before the moves, at most the mesh's
  std::vector<char> moved_;               // #V  moved by this stage
  std::vector<int> face_;                 // #V  input triangle under each vertex (-1: not asked yet)
  std::vector<Eigen::Vector3d> normal_;   // #V  its unit normal
  detail::Grouped<int> bucket_;           // #V  input vertices nearest to each
  std::vector<Before> before_;            // before_move()'s, since the last move kept
  std::unordered_map<uint64_t, double> before_distance_;  // distance_before()'s, by input vertex << 32 | quad
  mutable std::vector<double> lower_;     // distance()'s lower bounds, kept to save allocations
};

void check(const TipOptions& o) {
  const auto within = [](const std::vector<double>& values, double lo, double hi, bool open) {
    return std::all_of(values.begin(), values.end(), [&](double x) { return (open ? x > lo : x >= lo) && x <= hi; });
  };
  if (!(o.min_distance > 0) || !(o.gain > 0 && o.gain <= 1) || !(o.chord_allowance >= 0) || !(o.target <= 1) ||
      o.vertices_tried < 0 ||
      o.rounds < 0 || o.pull_rings < 0 || o.relax_sweeps < 0 || !within(o.fractions, 0, 1, true) ||
      !within(o.pulls, 0, 1, false))
    throw Error("reaching tips: min_distance > 0, 0 < gain <= 1, chord_allowance >= 0, target <= 1, "
                "vertices_tried >= 0, rounds >= 0, "
                "pull_rings >= 0, relax_sweeps >= 0, fractions in (0, 1] and pulls in [0, 1] are needed");
}

}  // namespace

TipResult reach_tips(const TriMesh& input, const SurfaceQuery& surface, QuadMesh& mesh,
                     const std::vector<char>& fixed, const TipOptions& options,
                     const std::vector<RowMatrix3d>& blend_with) {
  check(options);
  if (static_cast<Eigen::Index>(fixed.size()) != mesh.V.rows())
    throw Error("reaching tips: " + std::to_string(fixed.size()) + " fixed flags for " +
                std::to_string(mesh.V.rows()) + " vertices");
  if (!options.enabled || mesh.Q.rows() == 0 || input.V.rows() == 0) return {};
  const detail::Grouped<int> faces_at = detail::grouped_by_key<int>(input.V.rows(), [&](auto&& emit) {
    for (Eigen::Index f = 0; f < input.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) emit(input.F(f, k), static_cast<int>(f));
  });
  // Again from the new quads while a round moves something: a tip several
  // edges out is reached in steps, each vertex moving once per round.
  TipResult total;
  Scan scan(mesh);
  for (int round = 0; round < options.rounds; ++round) {
    const TipResult r = TipReacher(input, faces_at, surface, mesh, fixed, options, blend_with, scan).run();
    if (round == 0) total.candidates = r.candidates, total.worst_before = r.worst_before;
    total.moved += r.moved;
    total.refused = r.refused;
    total.worst_after = r.worst_after;
    if (r.moved == 0) break;
  }
  return total;
}

std::vector<TipResult> reach_tips_compatible(const std::vector<const TriMesh*>& inputs,
                                             const std::vector<const SurfaceQuery*>& surfaces,
                                             std::vector<QuadMesh*>& meshes, int reference,
                                             const std::vector<char>& fixed, const TipOptions& options) {
  const size_t n = meshes.size();
  if (inputs.size() != n || surfaces.size() != n || reference < 0 || static_cast<size_t>(reference) >= n)
    throw Error("reaching tips: " + std::to_string(inputs.size()) + " inputs and " + std::to_string(surfaces.size()) +
                " surfaces for " + std::to_string(n) + " meshes, reference " + std::to_string(reference));
  std::vector<TipResult> results(n);
  for (size_t i = 0; i < n; ++i)
    results[i] = reach_tips(*inputs[i], *surfaces[i], *meshes[i], fixed, options,
                            detail::blend_partners(meshes, reference, i));
  return results;
}

}  // namespace polypipe
