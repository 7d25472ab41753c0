#include "polypipe/untangle.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "polypipe/errors.h"
#include "polypipe/metrics.h"
#include "find_root.h"
#include "quad_neighbourhood.h"

namespace polypipe {

namespace {

// Smallest rise of the worst scaled Jacobian that counts as progress (keeps
// the search finite and its result independent of rounding noise).
constexpr double kMinGain = 1e-3;
// Accepted moves per step length before the step is halved anyway.
constexpr int kMovesPerLevel = 8;
// Unfolding: searches over a re-embedded region's vertices afterwards.
constexpr int kUnfoldPasses = 4;
// Gauss-Seidel sweeps of the barycentric embedding of a region (a few dozen
// vertices: enough to converge).
constexpr int kEmbeddingSweeps = 200;
// A region is flattened only if its normals' mean is at least this long.
constexpr double kFlatRegion = 0.5;
// A re-embedded region's quads may pass this many times surface_gap from
// the surface (or as far as before): flattening a region on a curved
// surface takes its quads a little off it.
constexpr double kRegionGap = 2.0;
// Polishing (Untangler::polish): the smallest gain that counts there (the
// slivers left rise by less than kMinGain per step), and the passes at most.
constexpr double kPolishGain = 1e-5;
constexpr int kPolishPasses = 5;
// Rings of quads past the reach of the poor quads' searches that a sweep's
// regions take in (Untangler::sweep): room for the quads their moves make
// poor (with 2, a move in bunny00's first sweep at 10,000 quads reached past
// them, and the sweep was undone and run again in index order).
constexpr int kZoneRings = 3;
// Closest-point answers kept (Untangler::closest_near): 2^this.
constexpr int kRememberedBits = 13;
// Rounds of a group's pass over its models at most: a blend's quad that
// neither model opened in its turn may open once the other has moved
// (humanoid five, ref homer, inverted over the ten blends and in the man,
// one round -> three: 8000 quads 2 and 1 -> 0 and 1, 10,000 quads 8 and 1
// -> 4 and 0; docs/fixtures.md, *Humanoid group*).
constexpr int kGroupRounds = 3;

// The worst scaled Jacobian about the moved vertices, how many of their
// quads are inverted (in the mesh or a blend; in the mesh itself), and by
// how much in all they fall short of the target.
struct Score {
  double worst = 1.0;
  int inverted = 0;
  int own_inverted = 0;
  int turned_over = 0;  // facing against the surface (Untangler::turned_over)
  double shortfall = 0.0;
  int worst_quad = -1;  // where the worst is in the list scored (Untangler::score)
};

// A move must not invert more quads nor lower the worst one, and must raise
// the worst one or, failing that, the others below the target: two poor
// quads side by side tie on the worst, and neither would move first. Nor may
// it turn more quads over; with `trade`, it may, for as many fewer inverted
// (Untangler::trade_turning). Nor may it invert more in the mesh itself: a
// quad inverted in a blend would else open there by folding in the mesh
// (quadruped group at 2000 quads: camel 2 -> 14 inverted of its own, the
// six models 34 -> 90; 34 -> 27 with this rule).
// `gain` is the least rise that counts (kMinGain; kPolishGain when polishing).
// better() but for the turned-over quads, which cost the most to count.
bool better_but_facing(const Score& a, const Score& b, double gain) {
  return a.inverted <= b.inverted && a.own_inverted <= b.own_inverted && a.worst >= b.worst &&
         (a.worst > b.worst + gain || a.shortfall < b.shortfall - gain);
}

bool better(const Score& a, const Score& b, bool trade, double gain) {
  const bool facing = trade ? a.inverted + a.turned_over <= b.inverted + b.turned_over : a.turned_over <= b.turned_over;
  return facing && better_but_facing(a, b, gain);
}

// An id per edge of the quads (#Q x 4, the edge from corner k to corner k + 1):
// both quads at an edge give it the same id, the ids being 0, 1, ... in turn.
std::vector<int> edge_ids(const QuadMesh& mesh) {
  const Eigen::Index n = mesh.Q.rows();
  std::vector<std::pair<std::pair<int, int>, int>> ends(static_cast<size_t>(4 * n));
  for (Eigen::Index q = 0; q < n; ++q)
    for (int k = 0; k < 4; ++k) {
      const int a = mesh.Q(q, k), b = mesh.Q(q, (k + 1) % 4);
      ends[4 * q + k] = {{std::min(a, b), std::max(a, b)}, static_cast<int>(4 * q + k)};
    }
  std::sort(ends.begin(), ends.end());
  std::vector<int> id(ends.size());
  int count = 0;
  for (size_t i = 0; i < ends.size(); ++i) {
    if (i > 0 && ends[i].first != ends[i - 1].first) ++count;
    id[ends[i].second] = count;
  }
  return id;
}

class Untangler {
 public:
  // `anchors` (#V): where the drift and corner-slide bounds are measured from.
  Untangler(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed, const UntangleOptions& o,
            const std::vector<RowMatrix3d>& blend_with, const RowMatrix3d& anchors)
      : surface_(surface), mesh_(mesh), corner_(fixed), fixed_(fixed), options_(o), blend_with_(blend_with),
        quads_(detail::quads_of_vertices(mesh)), anchors_(anchors), moved_at_(mesh.V.rows(), 0),
        settled_vertex_(mesh.V.rows(), -1), settled_quad_(mesh.Q.rows(), -1), edge_id_(edge_ids(mesh)),
        face_(mesh.V.rows(), -1), face_at_(mesh.V) {
    if (!edge_id_.empty()) settled_edge_.assign(*std::max_element(edge_id_.begin(), edge_id_.end()) + 1, -1);
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
      normal_.push_back(surface.face_normal(face_of(static_cast<int>(v))));
    const QuadMesh at_anchors{anchors, mesh.Q};
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v)
      anchor_edge_.push_back(
          quads_[v].empty() ? 0.0 : detail::mean_edge_length(at_anchors, static_cast<int>(v), quads_[v]));
  }

  // Scaled Jacobian of quad q (what metrics.h counts): the worst of the
  // mesh's and its blends'; the mesh's own in `own` if given.
  // Past the mesh's own, the blends stop as soon as one falls below `floor`
  // (the answer is then that one's, below `floor` too).
  double quality(int q, double* own = nullptr, double floor = -std::numeric_limits<double>::infinity()) const {
    std::array<Eigen::Vector3d, 4> p, blend;
    for (int k = 0; k < 4; ++k) p[k] = mesh_.V.row(mesh_.Q(q, k)).transpose();
    double worst = quad_min_scaled_jacobian(p);
    if (own) *own = worst;
    for (const RowMatrix3d& other : blend_with_) {
      if (worst < floor) break;
      for (int k = 0; k < 4; ++k) blend[k] = 0.5 * (p[k] + other.row(mesh_.Q(q, k)).transpose());
      worst = std::min(worst, quad_min_scaled_jacobian(blend));
    }
    return worst;
  }

  // Whether quad q faces against the surface under it (metrics.h,
  // surface_facing): well shaped about its own normal, it may still lie
  // turned over, the grid folded back along its edges. No move may turn one
  // over (but as trade_turning allows): the max-min of the scaled Jacobian
  // is blind to it, and "opened" the slivers along a pleat's folds by
  // turning them over (bunny00 at 9000 quads, former skeleton: 10 turned
  // over after fairing, 36 after untangling, 7 with this rule).
  bool turned_over(int q) const { return detail::turned_over(mesh_, q, normal_); }

  // Quads still inverted after the sweeps are slivers folded across a ridge
  // or a finger narrower than a quad (a Z in the surface's tangent plane):
  // their own normal lies nearly in that plane, so the scaled Jacobian about
  // it is flat (about -0.01) whichever way a corner moves, and opening it
  // the right way round means first folding it further. So each such quad's
  // neighbourhood (the quads round it, else one ring more, else two) is laid
  // out anew in its tangent plane (unfold_region), kept only if it leaves
  // fewer quads there inverted (as metrics.h counts them, blends included)
  // and does not lower the worst. Accepted moves.
  long unfold() {
    long moves = 0;
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) {
      const int i = static_cast<int>(q);
      if (quality(i) >= 0) continue;
      std::vector<int> region = {i};
      for (int ring = 0; ring < options_.unfold_rings; ++ring) {
        region = detail::quads_of(quads_, detail::corners_of(mesh_, region));
        const long m = unfold_region(region);
        if (m > 0) {
          moves += m;
          break;
        }
      }
    }
    return moves;
  }

  // A sliver at a valence-3 poly-pipe corner whose two patch boundaries
  // leave it in nearly one direction opens only if the corner itself gives
  // way: once sweeps and unfolding have stalled, the fixed corners of the
  // quads still inverted may move like any other vertex, under the same
  // drift and surface guards, and no further than corner_slide of their
  // edges from where the skeleton put them. How many were released.
  int release_corners() {
    int released = 0;
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) {
      if (quality(static_cast<int>(q)) >= 0) continue;
      for (int k = 0; k < 4; ++k) {
        const int v = mesh_.Q(q, k);
        released += fixed_[v] != 0;
        fixed_[v] = 0;
      }
    }
    // The searches that found nothing may find something now.
    if (released > 0) forget_failures();
    return released;
  }

  // The last resort, once the released corners have stalled too: a quad
  // still inverted that opens only the wrong way round may be turned over
  // (each move as many fewer inverted as more turned over). Fairing and the
  // sweeps before no longer turn quads over, so they leave a few slivers
  // along pleats' folds inverted that used to open that way (camel at
  // 10,000 quads: 4 inverted without this). Whether it was off before.
  bool trade_turning() {
    if (trade_) return false;
    trade_ = true;
    forget_failures();
    return true;
  }
  bool trading() const { return trade_; }

  // After all the above, quads below options_.polish are left at a local
  // max-min with a scaled Jacobian near 0: slivers at valence-3 poly-pipe
  // corners that are not inverted (so release_corners left the corner
  // fixed), and slivers that would rise only by steps finer than 1/64 of an
  // edge or by gains below kMinGain. Their corners are released and their
  // vertices searched as in sweep(), with steps down to 1/2^polish_levels
  // of an edge and gains down to kPolishGain, first without turning a quad
  // over, then, if one is still inverted and the sweeps had come to that,
  // trading as trade_turning allows. Only the vertices of those quads move.
  // Accepted moves.
  long polish() {
    levels_ = options_.polish_levels;
    gain_ = kPolishGain;
    const bool trading = trade_;
    trade_ = false;
    long moves = polish_passes();
    if (trading && any_inverted()) {
      trade_ = true;
      moves += polish_passes();
    }
    return moves;
  }

  // What polishing leaves inverted straddles a part narrower than itself at
  // a local max-min (man at 6000 quads: a sliver at the root of a finger,
  // its corners' surface normals 108 degrees apart, two corners 0.2 of an
  // edge apart): no small step of its vertices raises its worst corner,
  // since opening it means first folding it further. So each free corner of
  // such a quad jumps half way in, to the surface point nearest the midpoint
  // of where it is and the mean of the other three, and the free vertices of
  // the quads round it are searched again; kept as a re-embedded region is
  // (moved_and_searched). Accepted moves.
  long pull_in() {
    long moves = 0;
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) {
      const int i = static_cast<int>(q);
      for (int k = 0; k < 4 && quality(i) < 0; ++k) {
        const int v = mesh_.Q(q, k);
        if (fixed_[v]) continue;
        std::vector<int> searched = detail::corners_of(mesh_, quads_[v]);
        searched.erase(std::remove_if(searched.begin(), searched.end(), [&](int w) { return fixed_[w] != 0; }),
                       searched.end());
        const Eigen::Vector3d half_way = detail::pulled_towards_others(mesh_, i, k, 0.5);
        moves += moved_and_searched(detail::quads_of(quads_, searched), searched, {v}, {closest_near(half_way, {v})},
                                    searched);
      }
    }
    return moves;
  }

  // Accepted moves in one Gauss-Seidel sweep: each vertex of a poor quad on
  // its own, then each quad still poor as a whole (a quad folded over a
  // crease narrower than itself is stuck for every single-vertex move, its
  // neighbours having room: shifting all its corners together frees it).
  // A search reads only the vertices of the quads round the moved ones, so
  // one that found nothing is not run again until one of those has moved
  // (it would find nothing again): the result is that of visiting all.
  // Each of a quad's searches keeps its own mark (improve_quad).
  //
  // The poor quads lie in a few places far apart (refined_elephant at
  // 10,000 quads: 3 to 5 regions in each of the first seven sweeps, one
  // with work in the last three), and a search reads and moves only
  // vertices near its own; so the vertices within reach of the poor quads'
  // searches and kZoneRings rings more are split into regions that read no
  // vertex in common, and the regions are swept side by side, each in index
  // order: no search sees another region's moves, so each does what it does
  // in the sweep in index order.
  // That holds only if no move reached a search outside the zone: if one
  // did, the sweep is undone and run in index order.
  long sweep() {
    if (!options_.regions_in_parallel) return sweep_in_order();
    const std::vector<char> zone = zone_round_poor_quads();
    const std::vector<Region> regions = regions_of(zone);
    // Side by side only where two regions have searches to run (in the last
    // sweeps all but one have settled): each fork and join waits for a
    // second thread.
    if (regions.size() < 2 || regions[1].searches == 0) return sweep_in_order();
    const Saved before = save();
    std::vector<long> moves(regions.size(), 0);
    side_by_side_ = true;
    // Largest first, each thread taking the next region once it is done with
    // one (a range split in halves gave one thread the two largest of
    // refined_elephant's first sweep: 0.050 s against 0.031 s of thread CPU).
    std::atomic<size_t> next{0};
    const int threads = std::min(static_cast<int>(regions.size()), tbb::this_task_arena::max_concurrency());
    tbb::parallel_for(0, threads, [&](int) {
      for (size_t i = next++; i < regions.size(); i = next++) moves[i] = sweep_region(regions[i]);
    });
    side_by_side_ = false;
    if (!moved_inside(zone, before.clock)) {
      restore(before);
      return sweep_in_order();
    }
    for (Kept& own : kept_by_thread_) kept_.take(own);
    ++sweeps_side_by_side_;
    // The searches outside would find nothing (no quad of theirs is poor, and
    // none of their vertices moved): only their marks are set, as in index
    // order (any clock of the sweep gives the same later decisions there).
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v)
      if (!zone[v] && unsettled(static_cast<int>(v))) settled_vertex_[v] = clock_;
    return std::accumulate(moves.begin(), moves.end(), 0L);
  }

  int sweeps_side_by_side() const { return sweeps_side_by_side_; }

 private:
  // The vertices and quads of one region (sweep()), each in index order.
  struct Region {
    std::vector<int> vertices, quads;
    int searches = 0;  // of them, those whose search would run (not settled, at a poor quad)
  };

  // What a sweep changes, to undo it (sweep()).
  struct Saved {
    RowMatrix3d V;
    std::vector<Eigen::Vector3d> normal;
    std::vector<long> moved_at, settled_vertex, settled_quad, settled_edge;
    long clock = 0;
  };

  long sweep_in_order() {
    long moves = 0;
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v) moves += visit_vertex(static_cast<int>(v));
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) moves += visit_quad(static_cast<int>(q));
    return moves;
  }

  long sweep_region(const Region& region) {
    long moves = 0;
    for (int v : region.vertices) moves += visit_vertex(v);
    for (int q : region.quads) moves += visit_quad(q);
    return moves;
  }

  // Vertex v's search in a sweep, unless nothing it reads has moved since
  // it last found nothing. Accepted moves.
  long visit_vertex(int v) {
    if (!unsettled(v)) return 0;
    const long m = improve({v});
    if (m == 0) settled_vertex_[v] = clock_;
    return m;
  }

  // Whether vertex v may move and something its search reads has moved
  // since it last found nothing.
  bool unsettled(int v) const {
    return !fixed_[v] && !quads_[v].empty() && changed_since(quads_[v], settled_vertex_[v]);
  }

  // Quad q's searches in a sweep, if it is poor. Accepted moves.
  long visit_quad(int q) { return quality(q) < options_.target ? improve_quad(q) : 0; }

  // Whether visit_vertex(v) would search now.
  bool searches_vertex(int v) const {
    return unsettled(v) &&
           std::any_of(quads_[v].begin(), quads_[v].end(), [&](int q) { return quality(q) < options_.target; });
  }

  // Whether visit_quad(q) would search its corners together now (its edges'
  // searches, reading less, are not counted: the count only orders the
  // regions and tells whether two have work).
  bool searches_quad(int q) const {
    return quality(q) < options_.target && ring_changed_since(q, settled_quad_[q]);
  }

  // The vertices of the quads round the corners of each poor quad (all that
  // a search of a poor quad's vertex or corners reads), and kZoneRings rings
  // more: a move may make a quad next to it poor, whose searches then read
  // further.
  std::vector<char> zone_round_poor_quads() const {
    std::vector<char> zone(mesh_.V.rows(), 0);
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q)
      if (quality(static_cast<int>(q)) < options_.target)
        for (int k = 0; k < 4; ++k) zone[mesh_.Q(q, k)] = 1;
    for (int ring = 0; ring < 1 + kZoneRings; ++ring) {
      std::vector<char> grown = zone;
      for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v)
        if (zone[v])
          for (int q : quads_[v])
            for (int k = 0; k < 4; ++k) grown[mesh_.Q(q, k)] = 1;
      zone.swap(grown);
    }
    return zone;
  }

  bool touches(const std::vector<char>& zone, int q) const {
    for (int k = 0; k < 4; ++k)
      if (zone[mesh_.Q(q, k)]) return true;
    return false;
  }

  // The zone's searches (its vertices', and those of the quads with a corner
  // in it) grouped so that no two groups read a vertex in common: a
  // vertex's search reads the quads round it, a quad's (its corners', its
  // edges') those round its corners. Those with the most searches to run first.
  std::vector<Region> regions_of(const std::vector<char>& zone) const {
    std::vector<int> root(mesh_.V.rows());
    std::iota(root.begin(), root.end(), 0);
    const auto join_round = [&](int v, int with) {
      for (int q : quads_[v])
        for (int k = 0; k < 4; ++k) root[detail::find_root(root, mesh_.Q(q, k))] = detail::find_root(root, with);
    };
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v)
      if (zone[v]) join_round(static_cast<int>(v), static_cast<int>(v));
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q)
      if (touches(zone, static_cast<int>(q)))
        for (int k = 0; k < 4; ++k) join_round(mesh_.Q(q, k), mesh_.Q(q, 0));
    std::vector<int> region_of(mesh_.V.rows(), -1);
    std::vector<Region> regions;
    const auto region = [&](int v) -> Region& {
      int& r = region_of[detail::find_root(root, v)];
      if (r < 0) r = static_cast<int>(regions.size()), regions.emplace_back();
      return regions[r];
    };
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v)
      if (zone[v]) {
        Region& r = region(static_cast<int>(v));
        r.vertices.push_back(static_cast<int>(v));
        r.searches += searches_vertex(static_cast<int>(v));
      }
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q)
      if (touches(zone, static_cast<int>(q))) {
        Region& r = region(mesh_.Q(q, 0));
        r.quads.push_back(static_cast<int>(q));
        r.searches += searches_quad(static_cast<int>(q));
      }
    std::stable_sort(regions.begin(), regions.end(),
                     [](const Region& a, const Region& b) { return a.searches > b.searches; });
    return regions;
  }

  // Whether every vertex moved after `since` has all its quads' corners in
  // the zone: then no search outside it read a moved vertex.
  bool moved_inside(const std::vector<char>& zone, long since) const {
    for (Eigen::Index v = 0; v < mesh_.V.rows(); ++v) {
      if (moved_at_[v] <= since) continue;
      for (int q : quads_[v])
        if (!touches_only(zone, q)) return false;
    }
    return true;
  }

  bool touches_only(const std::vector<char>& zone, int q) const {
    for (int k = 0; k < 4; ++k)
      if (!zone[mesh_.Q(q, k)]) return false;
    return true;
  }

  Saved save() const {
    return {mesh_.V, normal_, moved_at_, settled_vertex_, settled_quad_, settled_edge_, clock_};
  }

  // Back to `saved`; what the threads kept in the sweep goes too (distances
  // measured at the positions undone, with clocks that will come again).
  void restore(const Saved& saved) {
    mesh_.V = saved.V;
    normal_ = saved.normal;
    moved_at_ = saved.moved_at;
    settled_vertex_ = saved.settled_vertex;
    settled_quad_ = saved.settled_quad;
    settled_edge_ = saved.settled_edge;
    clock_ = saved.clock;
    for (Kept& own : kept_by_thread_) own = Kept();
  }

  // The passes of polish(). As in sweep(), a search that found nothing is
  // not run again until a vertex it reads has moved (nor a quad's until one
  // of its corners is released: its free corners are searched together), so
  // the last pass, which finds nothing, costs little; the stamps of the
  // sweeps before, made with other steps and gains, do not count.
  long polish_passes() {
    forget_failures();
    long moves = 0;
    for (int pass = 0; pass < kPolishPasses; ++pass) {
      long m = 0;
      for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q) {
        const int i = static_cast<int>(q);
        if (quality(i) >= options_.polish) continue;
        for (int k = 0; k < 4; ++k) {
          const int v = mesh_.Q(q, k);
          if (options_.corner_slide > 0 && fixed_[v]) release(v);
          m += visit_vertex(v);
        }
        m += improve_quad(i);
      }
      moves += m;
      if (m == 0) break;
    }
    return moves;
  }

  // Frees corner v, and its quads' searches of their free corners with it.
  void release(int v) {
    fixed_[v] = 0;
    for (int q : quads_[v]) settled_quad_[q] = -1;
  }

  // Every search may find something again (the corners, steps or gains changed).
  void forget_failures() {
    std::fill(settled_vertex_.begin(), settled_vertex_.end(), -1);
    std::fill(settled_quad_.begin(), settled_quad_.end(), -1);
    std::fill(settled_edge_.begin(), settled_edge_.end(), -1);
  }

  bool any_inverted() const {
    for (Eigen::Index q = 0; q < mesh_.Q.rows(); ++q)
      if (quality(static_cast<int>(q)) < 0) return true;
    return false;
  }

  // Searches quad q's free corners together, then each edge's free ends
  // (sweep()). Each search is skipped while nothing it reads has moved since
  // it last found nothing: an edge's search reads only the quads round its
  // two ends, fewer than the quad's corners' search, and is the same search
  // from either quad at the edge (the order of its two ends changes nothing
  // it computes). Accepted moves.
  long improve_quad(int q) {
    long m = 0;
    std::vector<int> free;
    for (int k = 0; k < 4; ++k)
      if (!fixed_[mesh_.Q(q, k)]) free.push_back(mesh_.Q(q, k));
    if (free.size() > 1 && ring_changed_since(q, settled_quad_[q])) {
      const long found = improve(free);
      m += found;
      if (found == 0) settled_quad_[q] = clock_;
    }
    for (int k = 0; k < 4; ++k) {
      const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
      long& settled = settled_edge_[edge_id_[4 * q + k]];
      if (fixed_[a] || fixed_[b] || !(changed_since(quads_[a], settled) || changed_since(quads_[b], settled)))
        continue;
      const long found = improve({a, b});
      m += found;
      if (found == 0) settled = clock_;
    }
    return m;
  }

  // Whether a vertex of `quads` has moved after time `since` (-1: never searched).
  bool changed_since(const std::vector<int>& quads, long since) const {
    if (since < 0) return true;
    for (int q : quads)
      for (int k = 0; k < 4; ++k)
        if (moved_at_[mesh_.Q(q, k)] > since) return true;
    return false;
  }

  // Whether a vertex of the quads round the corners of quad q (what its
  // searches read) has moved after time `since` (a quad at two of the
  // corners is looked at twice, which costs less than listing each once).
  bool ring_changed_since(int q, long since) const {
    if (since < 0) return true;
    for (int k = 0; k < 4; ++k)
      if (changed_since(quads_[mesh_.Q(q, k)], since)) return true;
    return false;
  }

  // Re-embeds the free vertices inside `region` (unfold()): the region's
  // vertices are laid flat on its mean tangent plane, those inside moved to
  // the mean of their neighbours there (Tutte's barycentric embedding, its
  // boundary and the poly-pipe corners pinned), each moved by that much along
  // the plane and put onto the surface; then each is searched as in sweep().
  // Undone unless the quads there have fewer inverted after, a worst no
  // lower, and the fidelity guards hold. Accepted moves.
  long unfold_region(const std::vector<int>& region) {
    const std::vector<int> vertices = detail::corners_of(mesh_, region);
    const std::vector<int> quads = detail::quads_of(quads_, vertices);
    const auto local = [&](int v) {
      return static_cast<int>(std::lower_bound(vertices.begin(), vertices.end(), v) - vertices.begin());
    };
    // Edges of the region, and which are on its boundary (used once).
    std::vector<std::pair<int, int>> edges;
    for (int q : region)
      for (int k = 0; k < 4; ++k) {
        const int a = local(mesh_.Q(q, k)), b = local(mesh_.Q(q, (k + 1) % 4));
        edges.emplace_back(std::min(a, b), std::max(a, b));
      }
    std::sort(edges.begin(), edges.end());
    const size_t n = vertices.size();
    std::vector<char> pinned(n, 0);
    std::vector<std::vector<int>> neighbours(n);
    for (size_t i = 0; i < edges.size();) {
      size_t j = i;
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      const auto [a, b] = edges[i];
      if (j - i == 1) pinned[a] = pinned[b] = 1;
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
      i = j;
    }
    Eigen::Vector3d normal = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
    std::vector<int> inside;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = mesh_.V.row(vertices[i]).transpose();
      normal += surface_.face_normal(face_of(vertices[i]));
      centre += x / n;
      if (fixed_[vertices[i]]) pinned[i] = 1;
      if (!pinned[i]) inside.push_back(vertices[i]);
    }
    // A region wrapped round a finger has no one plane to be flattened on.
    if (inside.empty() || normal.norm() < kFlatRegion * n) return 0;
    normal.normalize();
    const Eigen::Vector3d e1 = normal.unitOrthogonal(), e2 = normal.cross(e1);
    std::vector<Eigen::Vector2d> uv(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d = mesh_.V.row(vertices[i]).transpose() - centre;
      uv[i] = Eigen::Vector2d(d.dot(e1), d.dot(e2));
    }
    const std::vector<Eigen::Vector2d> flat = uv;
    for (int sweep = 0; sweep < kEmbeddingSweeps; ++sweep)
      for (size_t i = 0; i < n; ++i) {
        if (pinned[i]) continue;
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        for (int j : neighbours[i]) sum += uv[j];
        uv[i] = sum / neighbours[i].size();
      }
    std::vector<SurfacePoint> to;
    for (size_t i = 0; i < n; ++i) {
      if (pinned[i]) continue;
      const Eigen::Vector2d d = uv[i] - flat[i];
      const Eigen::Vector3d x = mesh_.V.row(vertices[i]).transpose();
      to.push_back(closest_near(x + d.x() * e1 + d.y() * e2, {vertices[i]}));
    }
    return moved_and_searched(quads, vertices, inside, to, inside);
  }

  // Puts `moving` at `to`, then searches each of `searched` as in sweep()
  // (kUnfoldPasses at most). Kept only if `quads` (which hold every quad of
  // `searched`) have fewer inverted after (or fewer turned over, no more
  // inverted), in the mesh itself no more, a worst no lower, no corner slid
  // too far and the quads within kRegionGap times surface_gap of the surface
  // (or as close as before); else `restored` (holding `searched`) are all
  // put back. Accepted moves.
  long moved_and_searched(const std::vector<int>& quads, const std::vector<int>& restored,
                          const std::vector<int>& moving, const std::vector<SurfacePoint>& to,
                          const std::vector<int>& searched) {
    const Score before = score(quads);
    const std::vector<std::pair<int, int>> quad_edges = edges_of(quads);
    const double gap = settled_deviation(quads, quad_edges);
    const double edge = detail::mean_edge_length_of(mesh_, searched, quads_);
    std::vector<SurfacePoint> saved(restored.size());
    for (size_t i = 0; i < restored.size(); ++i) {
      saved[i].position = mesh_.V.row(restored[i]).transpose();
      saved[i].face = face_of(restored[i]);
    }
    const long moved = ++clock_;
    for (size_t i = 0; i < moving.size(); ++i) {
      put(moving[i], to[i]);
      moved_at_[moving[i]] = moved;
    }
    long moves = 1;
    for (int pass = 0; pass < kUnfoldPasses; ++pass) {
      long m = 0;
      for (int v : searched) m += improve({v});
      moves += m;
      if (m == 0) break;
    }
    const Score after = score(quads);
    const bool corners_near = std::none_of(searched.begin(), searched.end(), [&](int v) { return corner_[v] && slid_too_far(v); });
    const bool fewer = after.own_inverted <= before.own_inverted &&
                       ((after.inverted < before.inverted && after.turned_over <= before.turned_over) ||
                        (after.turned_over < before.turned_over && after.inverted <= before.inverted));
    if (corners_near && fewer && after.worst >= before.worst &&
        settled_deviation(quads, quad_edges) <= std::max(gap, kRegionGap * options_.surface_gap * edge))
      return moves;
    const long undone = ++clock_;
    for (size_t i = 0; i < restored.size(); ++i) {
      put(restored[i], saved[i]);
      moved_at_[restored[i]] = undone;
    }
    return 0;
  }


  // The score of `quads`; with a `rival`, as soon as it is clear that it is
  // not better() than that (a quad below the rival's worst, or more inverted
  // in all or in the mesh), a score that is not, and the turned-over quads,
  // which cost the most to count, only if it is better but for them. A trial
  // point is mostly worse, and the quality of the quads (each with its
  // blends) was half of the group pass's time: the quad worst at the last
  // full score (its `worst_quad`) is asked first. The full score is summed in
  // list order, so it is the same whatever the order asked.
  Score score(const std::vector<int>& quads, const Score* rival = nullptr) const {
    Score s;
    const double floor = rival ? rival->worst : -std::numeric_limits<double>::infinity();
    const size_t n = quads.size();
    const size_t first =
        rival && rival->worst_quad >= 0 && static_cast<size_t>(rival->worst_quad) < n ? rival->worst_quad : 0;
    std::vector<double>& qualities = quality_.local();
    qualities.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const size_t at = i == 0 ? first : (i <= first ? i - 1 : i);
      double own = 0;
      const double j = quality(quads[at], &own, floor);
      qualities[at] = j;
      s.inverted += j < 0;
      s.own_inverted += own < 0;
      if (rival && (j < floor || s.inverted > rival->inverted || s.own_inverted > rival->own_inverted)) {
        s.worst = std::min(j, floor);
        return s;
      }
    }
    for (size_t i = 0; i < n; ++i) {
      const double j = qualities[i];
      if (j < s.worst) s.worst = j, s.worst_quad = static_cast<int>(i);
      s.shortfall += std::max(0.0, options_.target - j);
    }
    if (!rival || better_but_facing(s, *rival, gain_))
      for (int q : quads) s.turned_over += turned_over(q);
    return s;
  }

  // Whether each of `vertices` has its quads within reach of its anchor
  // (a released corner: is itself near it, by its edges before untangling,
  // which its sliding would stretch).
  bool near_anchors(const std::vector<int>& vertices) const {
    for (int v : vertices) {
      if (corner_[v] ? slid_too_far(v)
                     : detail::distance_to_quads(mesh_, quads_[v], anchors_.row(v)) >
                           (trade_ ? options_.turn_drift : options_.sample_drift) *
                               detail::mean_edge_length(mesh_, v, quads_[v]))
        return false;
    }
    return true;
  }

  bool slid_too_far(int v) const {
    return (mesh_.V.row(v) - anchors_.row(v)).norm() > options_.corner_slide * anchor_edge_[v];
  }

  // Puts vertex v at surface point p, its normal (turned_over) with it.
  void put(int v, const SurfacePoint& p) {
    mesh_.V.row(v) = p.position.transpose();
    normal_[v] = surface_.face_normal(p.face);
  }

  // The triangle closest to vertex v: its tangent plane, and where the
  // searches for points about it start. Queried again only once v has moved.
  int face_of(int v) {
    const Eigen::Vector3d x = mesh_.V.row(v).transpose();
    if (face_[v] < 0 || x != face_at_.row(v).transpose()) {
      face_[v] = closest_near(x, {v}).face;
      face_at_.row(v) = x.transpose();
    }
    return face_[v];
  }

  // The closest surface point to p, which lies about the vertices `near`:
  // the search starts from the first of their triangles known (where the
  // vertex was when last asked, which is close enough). The answer depends on
  // p alone (SurfaceQuery::closest_point), and a quarter of the queries repeat
  // one asked shortly before (refined_elephant at 10,000 quads: 108,000 of
  // 440,000), so recent answers are kept by the query's bits.
  SurfacePoint closest_near(const Eigen::Vector3d& p, std::initializer_list<int> near) const {
    const size_t at = remembered_slot(p);
    if (kept_.remembered[at].holds(p)) return kept_.remembered[at].answer;
    Remembered& slot = (side_by_side_ ? kept_by_thread_.local() : kept_).remembered[at];
    if (side_by_side_ && slot.holds(p)) return slot.answer;
    slot.known = true;
    slot.query = p;
    for (int v : near)
      if (face_[v] >= 0) return slot.answer = surface_.closest_point(p, face_[v]);
    return slot.answer = surface_.closest_point(p);
  }

  static size_t remembered_slot(const Eigen::Vector3d& p) {
    uint64_t h = 0;
    for (int k = 0; k < 3; ++k) {
      uint64_t bits;
      std::memcpy(&bits, &p[k], sizeof bits);
      h = (h ^ bits) * 0x9E3779B97F4A7C15ull;
    }
    return static_cast<size_t>(h >> (64 - kRememberedBits));
  }

  // The edges of `quads`, each once (smaller end first); only those with an
  // end among `moving` if that is given.
  std::vector<std::pair<int, int>> edges_of(const std::vector<int>& quads, const std::vector<int>& moving = {}) const {
    std::vector<std::pair<int, int>> edges;
    const auto moves = [&](int v) { return std::find(moving.begin(), moving.end(), v) != moving.end(); };
    for (int q : quads)
      for (int k = 0; k < 4; ++k) {
        const int a = mesh_.Q(q, k), b = mesh_.Q(q, (k + 1) % 4);
        if (moving.empty() || moves(a) || moves(b)) edges.emplace_back(std::min(a, b), std::max(a, b));
      }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    return edges;
  }

  // How far `quads` pass from the surface: the largest distance of a quad's
  // centre or the midpoint of one of `edges` (of those quads) to its closest
  // surface point; as soon as one passes `limit`, that one's. For the
  // vertices at trial points.
  double deviation(const std::vector<int>& quads, const std::vector<std::pair<int, int>>& edges,
                   double limit) const {
    return worst_distance(quads, edges, limit, false);
  }

  // The same, all of them, for the vertices where the last accepted moves put
  // them: each distance is remembered until one of its vertices moves, since
  // every search starts by measuring its whole neighbourhood, which the
  // searches of the quads round it measured already.
  double settled_deviation(const std::vector<int>& quads, const std::vector<std::pair<int, int>>& edges) const {
    return worst_distance(quads, edges, std::numeric_limits<double>::infinity(), true);
  }

  // deviation() and settled_deviation(); `remember` says which.
  double worst_distance(const std::vector<int>& quads, const std::vector<std::pair<int, int>>& edges,
                        double limit, bool remember) const {
    double worst = 0;
    for (const auto& edge : edges) {
      const int a = edge.first, b = edge.second;  // not a structured binding: lambdas capture it only from C++20
      const auto measure = [&] {
        return closest_near(0.5 * (mesh_.V.row(a) + mesh_.V.row(b)).transpose(), {a, b}).distance;
      };
      worst = std::max(worst, remember ? remembered(static_cast<long long>(a) * mesh_.V.rows() + b, {a, b}, measure)
                                       : measure());
      if (worst > limit) return worst;
    }
    for (int q : quads) {
      const Eigen::Vector4i c = mesh_.Q.row(q).transpose();
      const auto measure = [&] {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        for (int k = 0; k < 4; ++k) centre += mesh_.V.row(c[k]).transpose() / 4;
        return closest_near(centre, {c[0], c[1], c[2], c[3]}).distance;
      };
      worst = std::max(worst, remember ? remembered(-1 - q, {c[0], c[1], c[2], c[3]}, measure) : measure());
      if (worst > limit) return worst;
    }
    return worst;
  }

  // The distance under `key` (an edge's or a quad's) if none of `vertices`
  // has moved since it was measured, else measure() again.
  template <class Measure>
  double remembered(long long key, std::initializer_list<int> vertices, const Measure& measure) const {
    const auto fresh = [&](const std::pair<double, long>& entry) {
      return std::none_of(vertices.begin(), vertices.end(), [&](int v) { return moved_at_[v] > entry.second; });
    };
    if (side_by_side_) {
      auto& own = kept_by_thread_.local().distance;
      const auto mine = own.find(key);
      if (mine != own.end() && fresh(mine->second)) return mine->second.first;
      const auto shared = kept_.distance.find(key);
      if (shared != kept_.distance.end() && fresh(shared->second)) return shared->second.first;
      return (own[key] = {measure(), clock_}).first;
    }
    const auto inserted = kept_.distance.try_emplace(key);
    auto& entry = inserted.first->second;
    if (inserted.second || !fresh(entry)) entry = {measure(), clock_};
    return entry.first;
  }

  // For a search of several vertices, per vertex i the quads of vertices[i]
  // with no corner among the vertices after it: those are in their trial
  // shape once vertices[0..i] are at their trial points.
  std::vector<std::vector<int>> complete_after(const std::vector<int>& vertices) const {
    std::vector<std::vector<int>> complete(vertices.size());
    for (size_t i = 0; i + 1 < vertices.size(); ++i)
      for (int q : quads_[vertices[i]]) {
        bool later = false;
        for (int k = 0; k < 4; ++k)
          later = later || std::find(vertices.begin() + i + 1, vertices.end(), mesh_.Q(q, k)) != vertices.end();
        if (!later) complete[i].push_back(q);
      }
    return complete;
  }

  // Whether `quads` (complete in the trial) already make it no better()
  // than `best`: one below its worst, or, counted in `so_far` over the
  // quads complete so far, more inverted (in all or in the mesh itself).
  bool worse_already(const std::vector<int>& quads, const Score& best, Score& so_far) const {
    for (int q : quads) {
      double own = 0;
      const double j = quality(q, &own, best.worst);
      if (j < best.worst) return true;
      so_far.inverted += j < 0;
      so_far.own_inverted += own < 0;
    }
    return so_far.inverted > best.inverted || so_far.own_inverted > best.own_inverted;
  }

  // Where v would make its worst quad a parallelogram with the other three
  // corners: the shape a folded quad is to be opened towards.
  Eigen::Vector3d parallelogram_corner(int v) const {
    int worst = quads_[v][0];
    double lowest = quality(worst);
    for (int q : quads_[v]) {
      const double j = quality(q);
      if (j < lowest) worst = q, lowest = j;
    }
    int k = 0;
    while (mesh_.Q(worst, k) != v) ++k;
    const auto at = [&](int i) { return Eigen::Vector3d(mesh_.V.row(mesh_.Q(worst, (k + i) % 4)).transpose()); };
    return at(1) + at(3) - at(2);
  }

  // Search while the vertices' quads are poor: trial moves are `directions`
  // steps of all of `vertices` together in their mean tangent plane (a
  // compass search) and the step towards each vertex's neighbour mean, each
  // point then put onto the surface; the best is kept if it is better, else
  // the step is halved.
  long improve(const std::vector<int>& vertices) {
    const std::vector<int> quads = detail::quads_of(quads_, vertices);
    Score current = score(quads);
    if (current.worst >= options_.target) return 0;
    const double edge = detail::mean_edge_length_of(mesh_, vertices, quads_);
    std::vector<SurfacePoint> x(vertices.size()), trial(vertices.size()), best_positions;
    std::vector<Eigen::Vector3d> target(vertices.size());
    const auto place = [&](const std::vector<SurfacePoint>& p) {
      for (size_t i = 0; i < vertices.size(); ++i) put(vertices[i], p[i]);
    };
    // Fidelity: the quads may not pass further from the surface than they
    // did, or than a small fraction of an edge. The midpoints of the edges
    // between unmoved vertices stay within that, so they are not asked again.
    const double allowed = std::max(settled_deviation(quads, edges_of(quads)), options_.surface_gap * edge);
    const std::vector<std::pair<int, int>> moved_edges = edges_of(quads, vertices);
    const std::vector<std::vector<int>> complete = complete_after(vertices);
    Score best;
    // The trial puts each vertex at the closest surface point to its `target`
    // in turn; as soon as the quads whose moving corners are all in place
    // show that it is not better than the best so far, the other vertices'
    // closest-point queries are not asked.
    const auto try_positions = [&] {
      Score so_far;
      for (size_t i = 0; i < vertices.size(); ++i) {
        trial[i] = closest_near(target[i], {vertices[i]});
        put(vertices[i], trial[i]);
        if (i + 1 < vertices.size() && worse_already(complete[i], best, so_far)) return;
      }
      const Score s = score(quads, &best);
      if (better(s, best, trade_, gain_) && near_anchors(vertices) && deviation(quads, moved_edges, allowed) <= allowed) {
        best = s;
        best_positions = trial;
      }
    };
    long moves = 0;
    double step = 0.5 * edge, fraction = 1.0;
    for (int level = 0; level < levels_ && current.worst < options_.target;
         ++level, step *= 0.5, fraction *= 0.5) {
      for (int tries = 0; tries < kMovesPerLevel && current.worst < options_.target; ++tries) {
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        for (size_t i = 0; i < vertices.size(); ++i) {
          x[i].position = mesh_.V.row(vertices[i]).transpose();
          x[i].face = face_of(vertices[i]);
          n += surface_.face_normal(x[i].face);
        }
        if (n.norm() == 0) return moves;
        n.normalize();
        best = current;
        best_positions = x;
        for (const Eigen::Vector3d& d : detail::compass_steps(n, step, options_.directions)) {
          for (size_t i = 0; i < x.size(); ++i) target[i] = x[i].position + d;
          try_positions();
        }
        place(x);
        for (size_t i = 0; i < x.size(); ++i) {
          // Over a fold narrower than a quad the neighbours' mean lies inside
          // the surface: a vertex that slipped to a thin part's far side comes back.
          const Eigen::Vector3d mean = detail::neighbour_mean(mesh_, quads_[vertices[i]], vertices[i]);
          target[i] = x[i].position + fraction * (mean - x[i].position);
        }
        try_positions();
        place(x);
        for (size_t i = 0; i < x.size(); ++i)
          target[i] = x[i].position + fraction * (parallelogram_corner(vertices[i]) - x[i].position);
        try_positions();
        place(best_positions);
        if (std::equal(x.begin(), x.end(), best_positions.begin(),
                       [](const SurfacePoint& a, const SurfacePoint& b) { return a.position == b.position; }))
          break;
        const long now = ++clock_;
        for (int v : vertices) moved_at_[v] = now;
        current = best;
        ++moves;
      }
    }
    return moves;
  }

  const SurfaceQuery& surface_;
  QuadMesh& mesh_;
  const std::vector<char>& corner_;  // #V  fixed on entry
  std::vector<char> fixed_;          // #V  fixed now: released corners are cleared (release_corners)
  const UntangleOptions& options_;
  const std::vector<RowMatrix3d>& blend_with_;
  const std::vector<std::vector<int>> quads_;
  const RowMatrix3d& anchors_;  // #V  positions before untangling (before a group's first round)
  std::vector<double> anchor_edge_;  // #V  mean edge length there
  // #V  unit surface normal under each vertex where it is now (put): one
  // taken where it stood before untangling misjudges quads moved across a
  // crease (man at 10,000 quads: 23 turned over after fairing, 38 after)
  std::vector<Eigen::Vector3d> normal_;
  bool trade_ = false;              // trade_turning()
  int levels_ = options_.step_levels;  // step levels of a search (polish() refines them)
  double gain_ = kMinGain;             // least rise that counts (polish() lowers it)
  int sweeps_side_by_side_ = 0;     // sweeps whose regions ran side by side (sweep())
  std::atomic<long> clock_{0};      // accepted moves so far (regions side by side count on it: sweep())
  std::vector<long> moved_at_;      // #V  clock_ at each vertex's last move
  std::vector<long> settled_vertex_;  // #V  clock_ when its own search last found nothing
  std::vector<long> settled_quad_;    // #Q  clock_ when its free corners' search last found nothing
  std::vector<int> edge_id_;          // #Q x 4  edge_ids()
  std::vector<long> settled_edge_;    // #edges  clock_ when its ends' search last found nothing
  struct Remembered {
    bool known = false;
    Eigen::Vector3d query;
    SurfacePoint answer;
    bool holds(const Eigen::Vector3d& p) const {
      return known && std::memcmp(query.data(), p.data(), sizeof(double) * 3) == 0;
    }
  };
  // What the searches keep: recent closest-point answers and distances (each
  // depends only on the points and the moves, so who kept it does not matter).
  struct Kept {
    // 2^kRememberedBits recent answers of closest_near, by a hash of the query
    std::vector<Remembered> remembered = std::vector<Remembered>(size_t{1} << kRememberedBits);
    // settled_deviation()'s distances by edge (a * #V + b) and quad (-1 - q), with the clock_ when measured
    std::unordered_map<long long, std::pair<double, long>> distance;
    // Takes in what `newer` kept since (its answers over the older ones) and empties it.
    void take(Kept& newer) {
      for (size_t i = 0; i < remembered.size(); ++i)
        if (newer.remembered[i].known) remembered[i] = newer.remembered[i], newer.remembered[i].known = false;
      for (const auto& [key, entry] : newer.distance) distance[key] = entry;
      newer.distance.clear();
    }
  };
  mutable Kept kept_;  // what all searches keep, but while regions run side by side (sweep())
  // Meanwhile each thread keeps its own, reading kept_ but not writing it,
  // taken into kept_ after the sweep: kept apart for good, a region swept on
  // another thread than the sweep before asked again (bunny00 at 10,000
  // quads: 103,228 -> 146,257 closest-point queries).
  mutable tbb::enumerable_thread_specific<Kept, tbb::cache_aligned_allocator<Kept>, tbb::ets_key_per_instance>
      kept_by_thread_;
  bool side_by_side_ = false;  // sweep()'s regions are running
  // score()'s per quad, per thread, kept to save allocations
  mutable tbb::enumerable_thread_specific<std::vector<double>> quality_;
  std::vector<int> face_;             // #V  face_of(v) where v stood at face_at_ (-1: not asked yet)
  RowMatrix3d face_at_;               // #V
};

// Quads below the target, the worst quality over all quads and the quads
// turned over.
void tally(const Untangler& u, const QuadMesh& mesh, double target, int& poor, double& worst, int& turned) {
  poor = turned = 0;
  worst = 1.0;
  for (Eigen::Index q = 0; q < mesh.Q.rows(); ++q) {
    const double j = u.quality(static_cast<int>(q));
    poor += j < target;
    worst = std::min(worst, j);
    turned += u.turned_over(static_cast<int>(q));
  }
}

void check_options(const UntangleOptions& o) {
  if (o.iterations < 0 || o.unfold_rings < 0 || o.directions < 3 || o.step_levels < 1 || o.polish_levels < 1 ||
      !(o.sample_drift >= 0) || !(o.surface_gap >= 0) || !(o.corner_slide >= 0) || !(o.turn_drift >= 0) ||
      !(o.polish >= 0) || !(o.target <= 1))
    throw Error("untangling: iterations >= 0, unfold_rings >= 0, directions >= 3, step_levels >= 1, "
                "polish_levels >= 1, sample_drift >= 0, surface_gap >= 0, corner_slide >= 0, turn_drift >= 0, "
                "polish >= 0 and target <= 1 are needed");
}

// untangle_quad_mesh() with the drift bounds measured from `anchors`.
UntangleResult untangle(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                        const UntangleOptions& options, const std::vector<RowMatrix3d>& blend_with,
                        const RowMatrix3d& anchors) {
  if (static_cast<Eigen::Index>(fixed.size()) != mesh.V.rows())
    throw Error("untangling: " + std::to_string(fixed.size()) + " fixed flags for " +
                std::to_string(mesh.V.rows()) + " vertices");
  for (const RowMatrix3d& other : blend_with)
    if (other.rows() != mesh.V.rows())
      throw Error("untangling: a blended mesh has " + std::to_string(other.rows()) + " vertices, not " +
                  std::to_string(mesh.V.rows()));
  check_options(options);
  Untangler untangler(surface, mesh, fixed, options, blend_with, anchors);
  UntangleResult r;
  tally(untangler, mesh, options.target, r.poor_before, r.worst_before, r.turned_over_before);
  r.poor_after = r.poor_before;
  r.worst_after = r.worst_before;
  r.turned_over_after = r.turned_over_before;
  // Until a sweep neither lifts a quad above the target nor raises the worst:
  // where the target cannot be reached (darts at a corner on a crease) the
  // moves only shave the shortfall.
  // Then the quads still inverted are unfolded in their tangent planes, and
  // the sweeps go on while that helps.
  while (r.sweeps < options.iterations) {
    ++r.sweeps;
    r.moves += untangler.sweep();
    const int poor_before = r.poor_after;
    const double worst_before = r.worst_after;
    tally(untangler, mesh, options.target, r.poor_after, r.worst_after, r.turned_over_after);
    // Once the last resort has opened the last inverted quad, more sweeps
    // would only shave the shortfall (man at 10,000 quads: 7 more sweeps).
    if (untangler.trading() && r.worst_after >= 0) break;
    if (r.poor_after >= poor_before && r.worst_after <= worst_before + kMinGain) {
      if (r.worst_after >= 0) break;
      const long unfolded = untangler.unfold();
      if (unfolded == 0) {
        if (options.corner_slide > 0 && untangler.release_corners() > 0) continue;
        if (untangler.trade_turning()) continue;
        break;
      }
      r.moves += unfolded;
      tally(untangler, mesh, options.target, r.poor_after, r.worst_after, r.turned_over_after);
      // The last inverted quad opened: more sweeps would only shave the
      // shortfall of quads that are not inverted (bunny00: 9 sweeps, not 4).
      if (r.worst_after >= 0) break;
    }
  }
  // Not in a group's pass with the blends: the quads poor in some blend are
  // many there (quadruped group at 2000 quads, polishing in each model's own
  // untangling: 21 -> 10 inverted quads over the six, CLI user CPU 118 ->
  // 111 s; in the pass too: 9 inverted, 154 s).
  if (options.polish > 0 && options.iterations > 0 && blend_with.empty() && r.worst_after < options.polish) {
    r.moves += untangler.polish();
    tally(untangler, mesh, options.target, r.poor_after, r.worst_after, r.turned_over_after);
  }
  // Not in a group's pass either (its quads inverted in a blend are many).
  if (options.pull_in && options.iterations > 0 && blend_with.empty() && r.worst_after < 0) {
    r.moves += untangler.pull_in();
    tally(untangler, mesh, options.target, r.poor_after, r.worst_after, r.turned_over_after);
  }
  r.sweeps_side_by_side = untangler.sweeps_side_by_side();
  return r;
}

// A group's pass (untangle_compatible): its models, each untangled with its
// half-way blends, and their results summed over the rounds.
class GroupPass {
 public:
  struct Round {
    bool inverted = false;  // a quad still inverted in a model or a blend
    long moves = 0;
  };

  GroupPass(const std::vector<const SurfaceQuery*>& surfaces, std::vector<QuadMesh*>& meshes, int reference,
            const std::vector<char>& fixed)
      : surfaces_(surfaces), meshes_(meshes), reference_(reference), fixed_(fixed), results_(meshes.size()) {
    for (const QuadMesh* m : meshes) anchors_.push_back(m->V);
  }

  // Each model untangled with its half-way blends, the drift bounded from
  // where the vertices were before the first round.
  Round round(const UntangleOptions& options) {
    Round out;
    for (size_t i = 0; i < meshes_.size(); ++i) {
      const UntangleResult r = untangle(*surfaces_[i], *meshes_[i], fixed_, options,
                                        detail::blend_partners(meshes_, reference_, i), anchors_[i]);
      if (rounds_ == 0) {
        results_[i] = r;
      } else {
        add(r, results_[i]);
        results_[i].worst_after = r.worst_after;
        results_[i].turned_over_after = r.turned_over_after;
      }
      out.moves += r.moves;
      out.inverted = out.inverted || r.worst_after < 0;
    }
    ++rounds_;
    return out;
  }

  // A quad the rounds leave inverted in a model itself is opened by that
  // model's own untangling (no blends, `options`' target 0), its drift
  // bounded from where the vertices are now: from where they were before
  // the pass it could not open (man's fingers.L sliver at 8000 quads in the
  // humanoid five: scaled Jacobian -0.029 -> -0.009, a quad wrapped round
  // the finger; from here 0.001). Whether a model had one.
  bool open_own_inverted(const UntangleOptions& options) {
    bool any = false;
    for (size_t i = 0; i < meshes_.size(); ++i) {
      if (quad_quality(*meshes_[i]).inverted_quads == 0) continue;
      const RowMatrix3d here = meshes_[i]->V;  // the anchors: meshes_[i]->V moves
      add(untangle(*surfaces_[i], *meshes_[i], fixed_, options, {}, here), results_[i]);
      any = true;
    }
    return any;
  }

  const std::vector<UntangleResult>& results() const { return results_; }

 private:
  static void add(const UntangleResult& r, UntangleResult& total) {
    total.sweeps += r.sweeps;
    total.moves += r.moves;
    total.sweeps_side_by_side += r.sweeps_side_by_side;
  }

  const std::vector<const SurfaceQuery*>& surfaces_;
  std::vector<QuadMesh*>& meshes_;
  int reference_;
  const std::vector<char>& fixed_;
  std::vector<RowMatrix3d> anchors_;  // #models, the vertices before the first round
  std::vector<UntangleResult> results_;
  int rounds_ = 0;
};

}  // namespace

UntangleResult untangle_quad_mesh(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                                  const UntangleOptions& options, const std::vector<RowMatrix3d>& blend_with) {
  const RowMatrix3d start = mesh.V;  // the anchors: mesh.V moves
  return untangle(surface, mesh, fixed, options, blend_with, start);
}

std::vector<UntangleResult> untangle_compatible(const std::vector<const SurfaceQuery*>& surfaces,
                                                std::vector<QuadMesh*>& meshes, int reference,
                                                const std::vector<char>& fixed, const UntangleOptions& options) {
  const size_t n = meshes.size();
  if (surfaces.size() != n || reference < 0 || static_cast<size_t>(reference) >= n)
    throw Error("untangling: " + std::to_string(surfaces.size()) + " surfaces for " + std::to_string(n) +
                " meshes, reference " + std::to_string(reference));
  for (const QuadMesh* m : meshes)
    if (m->Q != meshes[reference]->Q) throw Error("untangling: the group's meshes do not share their quads");
  // Later rounds work only on the quads still inverted: raising the rest
  // towards the target again moved the cow's quads off its tail tip
  // (quadruped group at 2000 quads: Hausdorff 6.10 -> 9.18 % in three rounds).
  UntangleOptions later = options;
  later.target = 0;
  GroupPass pass(surfaces, meshes, reference, fixed);
  for (int round = 0; round < kGroupRounds; ++round) {
    const GroupPass::Round r = pass.round(round == 0 ? options : later);
    if (!r.inverted || r.moves == 0) break;
  }
  // Once opened in the model, its blends may need the others to move again.
  if (pass.open_own_inverted(later)) pass.round(later);
  return pass.results();
}

}  // namespace polypipe
