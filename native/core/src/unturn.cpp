#include "polypipe/unturn.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "planar_untangle.h"
#include "quad_neighbourhood.h"

namespace polypipe {

namespace {

// Smallest fall of the facing shortfall that counts as progress.
constexpr double kMinGain = 1e-4;
// Accepted moves per step length before the step is halved anyway.
constexpr int kMovesPerLevel = 8;
// Turned-over quads beside one whose edge is mirrored (TurnBack::strip), each way at most.
constexpr int kStripQuads = 3;
// Rounds of reshaping the vertices round a mirror (TurnBack::jump).
constexpr int kReshapeRounds = 2;
// Grid vertices beyond a pleat's strip each way that unfolding it moves, at most (TurnBack::unfolded).
constexpr int kUnfoldReach = 3;
// Rings of quads round a turned-over one laid flat and untangled (TurnBack::laid_flat), at most.
constexpr int kFlatRings = 6;
// Laid flat only where every corner's surface normal is within acos(this) of their mean: one tangent plane.
constexpr double kFlatCosine = 0.05;

// How the quads round the moved vertices face: how many are turned over and
// by how much in all their facing cosines fall below 0.
struct Facing {
  int turned_over = 0;
  double shortfall = 0.0;
};

std::vector<int> all_quads(const QuadMesh& mesh) {
  std::vector<int> quads(mesh.Q.rows());
  std::iota(quads.begin(), quads.end(), 0);
  return quads;
}

class TurnBack {
 public:
  TurnBack(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed, const TurnBackOptions& o)
      : surface_(surface), mesh_(mesh), fixed_(fixed), held_(fixed), slide_(fixed.size(), 0.0), options_(o),
        quads_(detail::quads_of_vertices(mesh)), anchors_(mesh.V),
        worst_at_start_(detail::worst_jacobian(mesh, all_quads(mesh))),
        floor_(std::max(o.target, worst_at_start_)) {
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      const SurfacePoint p = surface.closest_point(mesh.V.row(v).transpose());
      face_.push_back(p.face);
      normal_.push_back(surface.face_normal(p.face));
    }
  }

  int count_turned_over() const { return detail::count_turned_over(mesh_, all_quads(mesh_), normal_); }

  // From now on a quad may fall to `target` (never below the mesh's worst at
  // the start); every quad is tried again.
  void lower_floor(double target) {
    floor_ = std::max(target, worst_at_start_);
    lowered_ = true;
    settled_.clear();
  }

  // From now on the poly-pipe corners of the quads turned over now may move,
  // each up to `slide` of its mean edge length from where it was, the
  // mirrors and unfoldings are judged with the layouts' drift and surface
  // bounds, and a corner is also pulled part of the way in or out
  // (pulled_in()); every quad is tried again.
  void loosen(double slide) {
    for (Eigen::Index q = 0; slide > 0 && q < mesh_.Q.rows(); ++q)
      for (int k = 0; k < 4; ++k) {
        const int v = mesh_.Q(q, k);
        if (!held_[v] || !detail::turned_over(mesh_, static_cast<int>(q), normal_)) continue;
        held_[v] = 0;
        slide_[v] = slide * detail::mean_edge_length(mesh_, v, quads_[v]);
      }
    loose_ = true;
    settled_.clear();
  }

  // One pass over the quads turned over now: mirrors (flip()), then, while
  // the quad is still turned over, its free corners alone, together, and
  // each edge's free ends (improve()). Accepted moves.
  // A quad whose attempt kept nothing is not tried again until a vertex it
  // reads has moved: it would find nothing again.
  long pass() {
    long moves = 0;
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) {
      const int i = static_cast<int>(q);
      if (!detail::turned_over(mesh_, i, normal_) || unchanged_since_settled(i)) continue;
      const long m = attempt(i);
      moves += m;
      if (m == 0)
        settle(i);
      else
        settled_.erase(i);
    }
    return moves;
  }

 private:
  // Where the vertices an attempt at quad q reads stood when it last kept
  // nothing.
  struct Settled {
    std::vector<int> vertices;
    RowMatrix3d at;
  };

  // The vertices an attempt at quad q reads: those within the strip's reach
  // (kStripQuads; once the floor is lowered also an unfolded line's,
  // kUnfoldReach + 1, and the rings laid flat, kFlatRings) and the two rings
  // round a mirror's moved vertices, and one ring more.
  std::vector<int> read_by(int q) const {
    const int reach = lowered_ ? std::max({kStripQuads, kUnfoldReach + 1, kFlatRings}) : kStripQuads;
    std::vector<int> vertices = detail::corners_of(mesh_, {q});
    for (int ring = 0; ring < reach + 3; ++ring)
      vertices = detail::corners_of(mesh_, detail::quads_of(quads_, vertices));
    return vertices;
  }

  void settle(int q) {
    Settled& s = settled_[q];
    s.vertices = read_by(q);
    s.at.resize(static_cast<Eigen::Index>(s.vertices.size()), 3);
    for (size_t k = 0; k < s.vertices.size(); ++k) s.at.row(static_cast<Eigen::Index>(k)) = mesh_.V.row(s.vertices[k]);
  }

  bool unchanged_since_settled(int q) const {
    const auto found = settled_.find(q);
    if (found == settled_.end()) return false;
    const Settled& s = found->second;
    for (size_t k = 0; k < s.vertices.size(); ++k)
      if (s.at.row(static_cast<Eigen::Index>(k)) != mesh_.V.row(s.vertices[k])) return false;
    return true;
  }

  // Quad q's mirrors (flip()), then, while it is still turned over, its free
  // corners alone, together, and each edge's free ends (improve()). Accepted
  // moves.
  long attempt(int q) {
    std::vector<int> free;
    for (int k = 0; k < 4; ++k)
      if (!held_[mesh_.Q(q, k)]) free.push_back(mesh_.Q(q, k));
    long moves = flip(q);
    if (!detail::turned_over(mesh_, q, normal_)) return moves;
    for (int v : free) moves += improve({v});
    if (!detail::turned_over(mesh_, q, normal_)) return moves;
    if (free.size() > 1) moves += improve(free);
    for (int k = 0; k < 4; ++k) {
      const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
      if (!held_[a] && !held_[b] && detail::turned_over(mesh_, q, normal_)) moves += improve({a, b});
    }
    return moves;
  }

  // A quad lying flat but turned over on the surface, between two folds of
  // the grid, cannot turn back by small steps: on its way it would pass
  // through a sliver. So first some of its corners jump to their mirror
  // images: an edge's ends across the line of the opposite edge (with the
  // turned-over quads beside it in that strip, a pleat being a few quads
  // wide), or a diagonal's across the other diagonal (in the tangent plane),
  // the mirror turning the quads the right way round. Once the floor is
  // lowered, also the grid lines across such a strip unfolded (unfolded())
  // and the rings round it untangled in their tangent plane (laid_flat()),
  // or a corner pulled in towards the others (pulled_in()); once loosened,
  // also half way. The first kept (jump()) wins. Accepted moves (0 or 1).
  long flip(int q) {
    const auto corner = [&](int k) { return mesh_.Q(q, (k + 4) % 4); };
    const Guards loose = {options_.flat_sample_drift, options_.flat_surface_gap};
    // Once loosened, mirrors and unfoldings are judged as the layouts are.
    const Guards near = loose_ ? loose : Guards{options_.sample_drift, options_.surface_gap};
    for (int k = 0; k < 4; ++k) {
      std::vector<Mirror> mirrors = {{{corner(k), corner(k + 1)}, {corner(k + 3), corner(k + 2)}, corner(k + 3), corner(k + 2)}};
      if (k < 2) mirrors.push_back({{corner(k), corner(k + 2)}, {}, corner(k + 1), corner(k + 3)});  // k + 2's is the same
      Mirror wide = strip(q, k);
      if (wide.moving.size() > 2) mirrors.push_back(std::move(wide));
      for (const Mirror& m : mirrors) {
        if (std::any_of(m.moving.begin(), m.moving.end(), [&](int v) { return held_[v] != 0; })) continue;
        if (jump(m.moving, mirrored(m.moving, m.a, m.b), near)) return 1;
      }
    }
    for (int reach = 1; lowered_ && reach <= kUnfoldReach; ++reach)
      for (int k = 0; k < 2; ++k) {
        std::vector<int> vertices;
        std::vector<SurfacePoint> to;
        if (unfolded(strip(q, k), reach, vertices, to) && jump(vertices, to, near)) return 1;
      }
    if (!lowered_) return 0;
    for (int rings = 1; rings <= kFlatRings; ++rings) {
      std::vector<int> vertices;
      std::vector<SurfacePoint> to;
      if (laid_flat(q, rings, vertices, to) && jump(vertices, to, loose)) return 1;
    }
    for (int k = 0; k < 4; ++k)
      if (!held_[mesh_.Q(q, k)] && jump({mesh_.Q(q, k)}, {pulled_in(q, k)}, loose)) return 1;
    for (int k = 0; loose_ && k < 4; ++k)
      if (!held_[mesh_.Q(q, k)] && jump({mesh_.Q(q, k)}, {pulled_in(q, k, 0.5)}, loose)) return 1;
    return 0;
  }

  // Quad q's corner k moved to the surface point closest to the mean of its
  // other three corners: a quad straddling a part narrower than itself
  // (armadillo's q5353 at 8000 quads, its corners' normals 103 degrees
  // apart) has a corner on the part's far side, which no tangent plane
  // holds; pulled in, it lies on the near side with the others. With `t`
  // above 0 it goes that fraction of the way back towards where it is (man's
  // q2700 at 10,000 quads, at a finger, turns back half way in only).
  SurfacePoint pulled_in(int q, int k, double t = 0) const {
    return surface_.closest_point(detail::pulled_towards_others(mesh_, q, k, t), face_[mesh_.Q(q, k)]);
  }

  // The quads within `rings` rings of quad q laid flat in the tangent plane
  // of their corners' mean normal, untangled there with the rim held
  // (planar_untangle.h: every corner triangle counter-clockwise, each quad
  // near the rectangle of its mean opposite edge lengths), and put back onto
  // the surface, each vertex at its height over the plane before. False
  // where the corners' normals are not within kFlatCosine of the mean (no
  // one tangent plane: a part narrower than the quads) or no fold-free
  // layout was found.
  bool laid_flat(int q, int rings, std::vector<int>& vertices, std::vector<SurfacePoint>& to) const {
    std::vector<int> region = {q};
    for (int r = 0; r < rings; ++r) region = detail::quads_of(quads_, detail::corners_of(mesh_, region));
    const std::vector<int> corners = detail::corners_of(mesh_, region);
    Eigen::Vector3d n = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
    for (int v : corners) {
      n += normal_[v];
      centre += mesh_.V.row(v).transpose() / static_cast<double>(corners.size());
    }
    n.normalize();
    const auto steep = [&](int v) { return normal_[v].dot(n) < kFlatCosine; };
    if (!n.allFinite() || std::any_of(corners.begin(), corners.end(), steep)) return false;
    const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    const auto local = [&](int v) {
      return static_cast<int>(std::lower_bound(corners.begin(), corners.end(), v) - corners.begin());
    };
    detail::PlanarQuads flat;
    for (int v : corners) {
      const Eigen::Vector3d r = mesh_.V.row(v).transpose() - centre;
      flat.at.emplace_back(r.dot(e1), r.dot(e2));
      const bool rim = std::any_of(quads_[v].begin(), quads_[v].end(),
                                   [&](int other) { return !std::binary_search(region.begin(), region.end(), other); });
      flat.fixed.push_back(held_[v] || rim);
    }
    for (int r : region) {
      std::array<int, 4> c;
      std::array<double, 4> length;
      for (int k = 0; k < 4; ++k) {
        c[k] = local(mesh_.Q(r, k));
        length[k] = (mesh_.V.row(mesh_.Q(r, (k + 1) % 4)) - mesh_.V.row(mesh_.Q(r, k))).norm();
      }
      flat.quads.push_back(c);
      flat.sides.push_back({0.5 * (length[0] + length[2]), 0.5 * (length[1] + length[3])});
    }
    if (!detail::untangle_in_plane(flat)) return false;
    for (size_t i = 0; i < corners.size(); ++i) {
      if (flat.fixed[i]) continue;
      const int v = corners[i];
      const Eigen::Vector3d r = mesh_.V.row(v).transpose() - centre;
      const Eigen::Vector3d target = centre + flat.at[i].x() * e1 + flat.at[i].y() * e2 + r.dot(n) * n;
      vertices.push_back(v);
      to.push_back(surface_.closest_point(target, face_[v]));
    }
    return !vertices.empty();
  }

  // How far a jump's vertices may take their quads from where they were
  // and from the surface, in their mean edge lengths.
  struct Guards {
    double drift, gap;
  };

  // Vertices to mirror across the line through corners a and b.
  struct Mirror {
    std::vector<int> moving;
    std::vector<int> still;  // each moving vertex's partner across the strip (none for a diagonal)
    int a, b;
  };

  // Quad q's edge k (corners k, k + 1) across the line of its opposite edge,
  // with the same edges of the turned-over quads beside it in the strip
  // through its edges k + 1 and k + 3 (kStripQuads at most each way), the
  // line then through the ends of their opposite edges.
  Mirror strip(int q, int k) {
    const auto corner = [&](int quad, int i) { return mesh_.Q(quad, (i % 4 + 4) % 4); };
    std::vector<int> moving = {corner(q, k), corner(q, k + 1)}, still = {corner(q, k + 3), corner(q, k + 2)};
    // Walks from quad q across side (m, s), m moving and s still: appends
    // the next quads' moving and still corners.
    const auto extend = [&](int m, int s, std::vector<int>& more_moving, std::vector<int>& more_still) {
      int from = q;
      for (int n = 0; n < kStripQuads; ++n) {
        const int next = across(from, m, s);
        if (next < 0 || !detail::turned_over(mesh_, next, normal_)) return;
        const int next_m = other_neighbour(next, m, s), next_s = other_neighbour(next, s, m);
        more_moving.push_back(next_m);
        more_still.push_back(next_s);
        from = next, m = next_m, s = next_s;
      }
    };
    std::vector<int> forward_m, forward_s, backward_m, backward_s;
    extend(corner(q, k + 1), corner(q, k + 2), forward_m, forward_s);
    extend(corner(q, k), corner(q, k + 3), backward_m, backward_s);
    moving.insert(moving.end(), forward_m.begin(), forward_m.end());
    moving.insert(moving.end(), backward_m.begin(), backward_m.end());
    const int a = backward_s.empty() ? still[0] : backward_s.back();
    const int b = forward_s.empty() ? still[1] : forward_s.back();
    still.insert(still.end(), forward_s.begin(), forward_s.end());
    still.insert(still.end(), backward_s.begin(), backward_s.end());
    return {moving, still, a, b};
  }

  // The quad other than q with edge (a, b), or -1.
  int across(int q, int a, int b) const {
    for (int other : quads_[a])
      if (other != q && std::find(quads_[b].begin(), quads_[b].end(), other) != quads_[b].end()) return other;
    return -1;
  }

  // The neighbour of corner v in quad q other than w (w a neighbour of v).
  int other_neighbour(int q, int v, int w) const {
    const auto [after, before] = detail::neighbours_in_quad(mesh_, q, v);
    return before == w ? after : before;
  }

  // The mirror images of `vertices` across the line through corners a and
  // b in the tangent plane there, on the surface (none if that plane is
  // undefined).
  std::vector<SurfacePoint> mirrored(const std::vector<int>& vertices, int a, int b) const {
    const Eigen::Vector3d n = (normal_[a] + normal_[b]).normalized();
    const Eigen::Vector3d pa = mesh_.V.row(a).transpose(), along = mesh_.V.row(b).transpose() - pa;
    const Eigen::Vector3d u = (along - along.dot(n) * n).normalized();
    if (!u.allFinite() || !n.allFinite()) return {};
    std::vector<SurfacePoint> to;
    for (int v : vertices) {
      const Eigen::Vector3d r = mesh_.V.row(v).transpose() - pa;
      const Eigen::Vector3d across = r - r.dot(u) * u - r.dot(n) * n;
      to.push_back(surface_.closest_point(pa + r - 2 * across, face_[v]));
    }
    return to;
  }

  // The grid line through vertex `from` beyond it, away from its edge
  // neighbour `back`: up to `steps` vertices, each the neighbour opposite
  // the one before across a vertex of four quads; it stops before a fixed
  // vertex or one of another valence.
  std::vector<int> line_beyond(int from, int back, int steps) const {
    std::vector<int> line;
    for (int i = 0; i < steps; ++i) {
      const int next = opposite(from, back);
      if (next < 0 || held_[next]) break;
      line.push_back(next);
      back = from, from = next;
    }
    return line;
  }

  // The edge neighbour of v opposite its neighbour w (v of four quads), or -1.
  int opposite(int v, int w) const {
    if (quads_[v].size() != 4) return -1;
    std::vector<int> sides;
    for (int q : quads_[v]) {
      const auto [after, before] = detail::neighbours_in_quad(mesh_, q, v);
      if (before == w || after == w) continue;
      sides.push_back(before);
      sides.push_back(after);
    }
    if (sides.size() != 4) return -1;
    for (int i = 0; i < 2; ++i)
      for (int j = 2; j < 4; ++j)
        if (sides[i] == sides[j]) return sides[i];
    return -1;
  }

  // A pleat unfolded: each grid line across the strip `m` (through each
  // moving vertex and its still partner, `reach` vertices further each
  // way) has its inner vertices spaced along the chord between its two
  // ends in the order of the line, by its edge lengths in the tangent
  // plane, each keeping its offset across the chord. A grid folded back on
  // itself across the line comes out in order. False if no line has inner
  // vertices or two lines share one.
  bool unfolded(const Mirror& m, int reach, std::vector<int>& vertices, std::vector<SurfacePoint>& to) const {
    for (size_t i = 0; i < m.still.size(); ++i) {
      if (held_[m.moving[i]] || held_[m.still[i]]) continue;
      std::vector<int> line = line_beyond(m.still[i], m.moving[i], reach + 1);
      std::reverse(line.begin(), line.end());
      line.push_back(m.still[i]);
      line.push_back(m.moving[i]);
      const std::vector<int> further = line_beyond(m.moving[i], m.still[i], reach + 1);
      line.insert(line.end(), further.begin(), further.end());
      if (line.size() < 3) continue;
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      for (int v : line) n += normal_[v];
      const Eigen::Vector3d p0 = mesh_.V.row(line.front()).transpose();
      const Eigen::Vector3d chord = mesh_.V.row(line.back()).transpose() - p0;
      n.normalize();
      const Eigen::Vector3d u = (chord - chord.dot(n) * n).normalized();
      if (!n.allFinite() || !u.allFinite()) continue;
      std::vector<double> along(line.size(), 0.0);
      for (size_t j = 1; j < line.size(); ++j) {
        const Eigen::Vector3d d = mesh_.V.row(line[j]).transpose() - mesh_.V.row(line[j - 1]).transpose();
        along[j] = along[j - 1] + (d - d.dot(n) * n).norm();
      }
      const double length = chord.dot(u);
      for (size_t j = 1; j + 1 < line.size(); ++j) {
        const int v = line[j];
        if (std::find(vertices.begin(), vertices.end(), v) != vertices.end()) return false;
        const Eigen::Vector3d r = mesh_.V.row(v).transpose() - p0;
        const Eigen::Vector3d target = p0 + r + (length * along[j] / along.back() - r.dot(u)) * u;
        vertices.push_back(v);
        to.push_back(surface_.closest_point(target, face_[v]));
      }
    }
    return !vertices.empty();
  }

  // Moves `vertices` to `to`, then reshapes the free corners of their quads
  // whose quads fall short of the shape rule (reshape(), kReshapeRounds
  // times); kept only if fewer of the quads round those are turned over,
  // none is below min(its scaled Jacobian before, floor_), and the moved
  // vertices keep the drift and surface guards; else all is put back.
  bool jump(const std::vector<int>& vertices, const std::vector<SurfacePoint>& to, const Guards& guards) {
    if (to.empty()) return false;
    std::vector<int> moved = detail::corners_of(mesh_, detail::quads_of(quads_, vertices));
    moved.erase(std::remove_if(moved.begin(), moved.end(), [&](int v) { return held_[v] != 0; }), moved.end());
    const std::vector<int> region = detail::quads_of(quads_, moved);
    const int turned = facing(region).turned_over;
    const std::vector<double> shape = shapes(region);
    SurfaceGap gap = surface_gap(region, moved, guards.gap);
    const std::vector<SurfacePoint>& before = gap.start;
    for (size_t i = 0; i < vertices.size(); ++i) put(vertices[i], to[i]);
    // Only the vertices of quads that fall short of the shape rule move.
    for (int round = 0; round < kReshapeRounds; ++round)
      for (int v : moved)
        if (falls_short(v, region, shape)) reshape({v}, guards.drift);
    const bool kept = facing(region).turned_over < turned && shapes_kept(region, shape) &&
                      near_anchors(moved, guards.drift) && within(gap);
    if (!kept)
      for (size_t i = 0; i < moved.size(); ++i) restore(moved[i], before[i]);
    return kept;
  }

  // The surface guard of a move of `vertices`: the quads may pass from the
  // surface no further than `gap` or than they did before the move.
  struct SurfaceGap {
    const std::vector<int>& quads;
    const std::vector<int>& vertices;
    std::vector<SurfacePoint> start;  // where() of `vertices` before the move
    double gap;                       // the given gap times the vertices' mean edge length
    double before = -1;  // how far the quads passed then; measured once needed
  };

  SurfaceGap surface_gap(const std::vector<int>& quads, const std::vector<int>& vertices, double gap) const {
    SurfaceGap g{quads, vertices, {}, gap * detail::mean_edge_length_of(mesh_, vertices, quads_)};
    for (int v : vertices) g.start.push_back(where(v));
    return g;
  }

  // Whether the quads keep guard g. How far they passed before the move is
  // measured only where they pass further than the gap now: most trials and
  // jumps fail before that or keep within the gap.
  bool within(SurfaceGap& g) {
    const double now = deviation(g.quads, g.vertices);
    if (now <= g.gap) return true;
    if (g.before < 0) {
      std::vector<SurfacePoint> at;
      for (int v : g.vertices) at.push_back(where(v));
      for (size_t i = 0; i < g.vertices.size(); ++i) restore(g.vertices[i], g.start[i]);
      g.before = deviation(g.quads, g.vertices);
      for (size_t i = 0; i < g.vertices.size(); ++i) restore(g.vertices[i], at[i]);
    }
    return now <= g.before;
  }

  Facing facing(const std::vector<int>& quads) const {
    Facing f;
    for (int q : quads) {
      const double c = detail::facing_cosine(mesh_, q, normal_);
      f.turned_over += c < 0;
      f.shortfall += std::max(0.0, -c);
    }
    return f;
  }

  // Whether a quad of v is below min(its value in `shape`, floor_), `shape`
  // being that of `region` (which holds v's quads).
  bool falls_short(int v, const std::vector<int>& region, const std::vector<double>& shape) const {
    for (int q : quads_[v]) {
      const size_t i = std::lower_bound(region.begin(), region.end(), q) - region.begin();
      if (quad_min_scaled_jacobian(mesh_, q) < std::min(shape[i], floor_)) return true;
    }
    return false;
  }

  // Whether every quad keeps its scaled Jacobian at least min(before, floor_).
  bool shapes_kept(const std::vector<int>& quads, const std::vector<double>& before) const {
    for (size_t i = 0; i < quads.size(); ++i)
      if (quad_min_scaled_jacobian(mesh_, quads[i]) < std::min(before[i], floor_)) return false;
    return true;
  }

  // Whether each vertex's quads pass within `drift` of its mean edge from
  // where it was before this step.
  // A released poly-pipe corner also keeps within its slide_ of where it was.
  bool near_anchors(const std::vector<int>& vertices, double drift) const {
    for (int v : vertices)
      if (fixed_[v] && (mesh_.V.row(v) - anchors_.row(v)).norm() > slide_[v]) return false;
    for (int v : vertices)
      if (detail::distance_to_quads(mesh_, quads_[v], anchors_.row(v)) >
          drift * detail::mean_edge_length(mesh_, v, quads_[v]))
        return false;
    return true;
  }

  // The largest distance to the surface of the quads' centres and the
  // midpoints of their edges with an end among `vertices`.
  double deviation(const std::vector<int>& quads, const std::vector<int>& vertices) const {
    double worst = 0;
    const auto moves = [&](int v) { return std::find(vertices.begin(), vertices.end(), v) != vertices.end(); };
    std::vector<std::pair<int, int>> edges;  // with an end among `vertices`; a shared one asked once
    for (int q : quads) {
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (int k = 0; k < 4; ++k) {
        const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
        centre += mesh_.V.row(a).transpose() / 4;
        if (moves(a) || moves(b)) edges.push_back(std::minmax(a, b));
      }
      worst = std::max(worst, surface_.closest_point(centre, face_[mesh_.Q(q, 0)]).distance);
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (const auto& [a, b] : edges)
      worst = std::max(worst, surface_.closest_point(0.5 * (mesh_.V.row(a) + mesh_.V.row(b)).transpose(),
                                                     face_[a]).distance);
    return worst;
  }

  // Where vertex v is on the surface (put() keeps face_ current).
  SurfacePoint where(int v) const {
    SurfacePoint p;
    p.position = mesh_.V.row(v).transpose();
    p.face = face_[v];
    return p;
  }

  // Puts vertex v at surface point p. Its normal is that of the triangle
  // closest to the point itself, as surface_facing takes it: a point on a
  // surface edge may have been found from the other triangle.
  void put(int v, const SurfacePoint& p) {
    mesh_.V.row(v) = p.position.transpose();
    face_[v] = surface_.closest_point(p.position, p.face).face;
    normal_[v] = surface_.face_normal(face_[v]);
  }

  // Puts vertex v back at p, a where() of it: p.face is already the
  // triangle closest to the point (the closest point does not depend on
  // where its search starts), so no query.
  void restore(int v, const SurfacePoint& p) {
    mesh_.V.row(v) = p.position.transpose();
    face_[v] = p.face;
    normal_[v] = surface_.face_normal(p.face);
  }

  // Lowers the facing shortfall of the quads round `vertices` (search()),
  // turning no more of them over and keeping the shape, drift and surface
  // guards. Accepted moves.
  long improve(const std::vector<int>& vertices) {
    const std::vector<int> quads = detail::quads_of(quads_, vertices);
    const Facing start = facing(quads);
    if (start.turned_over == 0) return 0;
    const std::vector<double> shape = shapes(quads);
    SurfaceGap gap = surface_gap(quads, vertices, options_.surface_gap);
    return search(
        vertices, [&](double) { return -facing(quads).shortfall; },
        [&] {
          return facing(quads).turned_over <= start.turned_over && shapes_kept(quads, shape) &&
                 near_anchors(vertices, options_.sample_drift) && within(gap);
        });
  }

  // Raises the worst scaled Jacobian of the quads round `vertices`
  // (search()), turning no more of them over, within `drift` and the surface
  // guard: jump() follows a mirror with this. Accepted moves.
  long reshape(const std::vector<int>& vertices, double drift) {
    const std::vector<int> quads = detail::quads_of(quads_, vertices);
    const int turned = facing(quads).turned_over;
    SurfaceGap gap = surface_gap(quads, vertices, options_.surface_gap);
    return search(
        vertices, [&](double floor) { return worst_jacobian_down_to(quads, floor); },
        [&] { return facing(quads).turned_over <= turned && near_anchors(vertices, drift) && within(gap); });
  }

  // The smallest scaled Jacobian of `quads` (1 for none), or the first one
  // at most `floor` met on the way (reshape()'s trials below it lose).
  double worst_jacobian_down_to(const std::vector<int>& quads, double floor) const {
    double worst = 1;
    for (int q : quads) {
      worst = std::min(worst, quad_min_scaled_jacobian(mesh_, q));
      if (worst <= floor) break;
    }
    return worst;
  }

  std::vector<double> shapes(const std::vector<int>& quads) const {
    std::vector<double> shape(quads.size());
    for (size_t i = 0; i < quads.size(); ++i) shape[i] = quad_min_scaled_jacobian(mesh_, quads[i]);
    return shape;
  }

  // Compass search of `vertices` moved together in their mean tangent
  // plane, plus the step towards each one's neighbour mean, each trial put
  // onto the surface; the trial of the highest value() that admissible()
  // allows is kept if it beats the current value by kMinGain, else the step
  // is halved. value(floor) may stop at any value at most floor: such a
  // trial loses anyway. Accepted moves.
  template <class Value, class Admissible>
  long search(const std::vector<int>& vertices, const Value& value, const Admissible& admissible) {
    const double edge = detail::mean_edge_length_of(mesh_, vertices, quads_);
    std::vector<SurfacePoint> x(vertices.size()), trial(vertices.size()), best_positions;
    // Trials are put (each one's triangle found again from the point
    // itself); where() positions are restored without a query.
    const auto restore_all = [&](const std::vector<SurfacePoint>& p) {
      for (size_t i = 0; i < vertices.size(); ++i) restore(vertices[i], p[i]);
    };
    double current = value(-std::numeric_limits<double>::infinity()), best = current;
    const auto try_positions = [&] {
      for (size_t i = 0; i < vertices.size(); ++i) put(vertices[i], trial[i]);
      const double f = value(best + kMinGain);
      if (f > best + kMinGain && admissible()) {
        best = f;
        for (size_t i = 0; i < vertices.size(); ++i) best_positions[i] = where(vertices[i]);
      }
    };
    long moves = 0;
    double step = 0.5 * edge, fraction = 1.0;
    for (int level = 0; level < options_.step_levels; ++level, step *= 0.5, fraction *= 0.5) {
      for (int tries = 0; tries < kMovesPerLevel; ++tries) {
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        for (size_t i = 0; i < vertices.size(); ++i) {
          x[i] = where(vertices[i]);
          n += normal_[vertices[i]];
        }
        if (n.norm() == 0) return moves;
        n.normalize();
        best = current;
        best_positions = x;
        for (const Eigen::Vector3d& d : detail::compass_steps(n, step, options_.directions)) {
          for (size_t i = 0; i < x.size(); ++i) trial[i] = surface_.closest_point(x[i].position + d, x[i].face);
          try_positions();
        }
        restore_all(x);
        for (size_t i = 0; i < x.size(); ++i) {
          const Eigen::Vector3d mean = detail::neighbour_mean(mesh_, quads_[vertices[i]], vertices[i]);
          trial[i] = surface_.closest_point(x[i].position + fraction * (mean - x[i].position), x[i].face);
        }
        try_positions();
        restore_all(best_positions);
        if (best == current) break;
        current = best;
        ++moves;
      }
    }
    return moves;
  }

  const SurfaceQuery& surface_;
  QuadMesh& mesh_;
  const std::vector<char>& fixed_;  // the poly-pipe corners
  std::vector<char> held_;          // the vertices that may not move: fixed_ but those released (loosen())
  std::vector<double> slide_;       // #V  how far a released corner may move from where it was
  const TurnBackOptions& options_;
  const std::vector<std::vector<int>> quads_;
  const RowMatrix3d anchors_;             // #V  positions before this step
  const double worst_at_start_;           // the mesh's smallest scaled Jacobian before this step
  // options_.target (then relaxed_target), or worst_at_start_ if higher:
  // the mesh's minimum never falls
  double floor_;
  bool lowered_ = false;  // lower_floor() called: pleats are unfolded too
  bool loose_ = false;    // loosen() called
  std::vector<int> face_;                 // #V  triangle closest to each vertex
  std::vector<Eigen::Vector3d> normal_;   // #V  its unit normal
  std::unordered_map<int, Settled> settled_;  // by quad: attempts that kept nothing
};

}  // namespace

TurnBackResult turn_back_quads(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                               const TurnBackOptions& options) {
  if (static_cast<Eigen::Index>(fixed.size()) != mesh.V.rows())
    throw Error("turning quads back: " + std::to_string(fixed.size()) + " fixed flags for " +
                std::to_string(mesh.V.rows()) + " vertices");
  if (options.passes < 0 || options.directions < 3 || options.step_levels < 1 || !(options.sample_drift >= 0) ||
      !(options.surface_gap >= 0) || !(options.flat_sample_drift >= 0) || !(options.flat_surface_gap >= 0) ||
      !(options.target <= 1) || !(options.relaxed_target <= 1) ||
      !(options.max_turned_fraction >= 0) || !(options.corner_slide >= 0))
    throw Error("turning quads back: passes >= 0, directions >= 3, step_levels >= 1, sample_drift >= 0, "
                "surface_gap >= 0, flat_sample_drift >= 0, flat_surface_gap >= 0, target <= 1, "
                "relaxed_target <= 1, max_turned_fraction >= 0 and corner_slide >= 0 are needed");
  TurnBack t(surface, mesh, fixed, options);
  TurnBackResult r;
  r.turned_over_before = r.turned_over_after = t.count_turned_over();
  r.too_many = r.turned_over_before > options.max_turned_fraction * mesh.Q.rows();
  const auto passes = [&] {
    for (int p = 0; !r.too_many && p < options.passes && r.turned_over_after > 0; ++p) {
      ++r.passes;
      const long m = t.pass();
      r.moves += m;
      r.turned_over_after = t.count_turned_over();
      if (m == 0) break;
    }
  };
  passes();
  if (options.relaxed_target < options.target && r.turned_over_after > 0) {
    t.lower_floor(options.relaxed_target);
    passes();
    if (r.turned_over_after > 0) {
      t.loosen(options.corner_slide);
      passes();
    }
  }
  return r;
}

}  // namespace polypipe
