#include "polypipe/partition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <unordered_set>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include "polypipe/errors.h"
#include "polypipe/surface.h"

namespace polypipe {

namespace {

using OMesh = OpenMesh::TriMesh_ArrayKernelT<>;
using VH = OpenMesh::VertexHandle;
using HH = OpenMesh::HalfedgeHandle;
using FH = OpenMesh::FaceHandle;

Eigen::Vector3d to_eigen(const OMesh::Point& p) { return {p[0], p[1], p[2]}; }
OMesh::Point to_om(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// The poly-pipe's combinatorics: undirected edges and, per directed edge, the
// next edge counter-clockwise around its start vertex.
class QuadLayout {
 public:
  explicit QuadLayout(const RowMatrix4i& Q) : Q_(Q) {
    for (Eigen::Index q = 0; q < Q.rows(); ++q)
      for (int k = 0; k < 4; ++k) {
        const int a = Q(q, k), b = Q(q, (k + 1) % 4);
        const auto key = std::minmax(a, b);
        auto [it, inserted] = edge_index_.emplace(std::pair{key.first, key.second},
                                                  static_cast<int>(edges_.size()));
        if (inserted) edges_.push_back({key.first, key.second});
        directed_[{a, b}] = {static_cast<int>(q), k};
      }
  }
  int num_edges() const { return static_cast<int>(edges_.size()); }
  const std::array<int, 2>& edge(int e) const { return edges_[e]; }
  int edge_of(int a, int b) const { return edge_index_.at(std::minmax(a, b)); }
  // In quad (a, b, c, d), the edge after a->b counter-clockwise about a is a->d.
  int ccw_next(int a, int b) const {
    const auto [q, k] = directed_.at({a, b});
    return Q_(q, (k + 3) % 4);
  }
  // Neighbours of a in counter-clockwise order, starting from b.
  std::vector<int> ring(int a, int b) const {
    std::vector<int> r = {b};
    for (int w = ccw_next(a, b); w != b; w = ccw_next(a, w)) r.push_back(w);
    return r;
  }
  RowMatrix4i quad_edges() const {
    RowMatrix4i qe(Q_.rows(), 4);
    for (Eigen::Index q = 0; q < Q_.rows(); ++q)
      for (int k = 0; k < 4; ++k) qe(q, k) = edge_of(Q_(q, k), Q_(q, (k + 1) % 4));
    return qe;
  }

 private:
  const RowMatrix4i& Q_;
  std::vector<std::array<int, 2>> edges_;
  std::map<std::pair<int, int>, int> edge_index_;
  std::map<std::pair<int, int>, std::pair<int, int>> directed_;
};

// Per-vertex state of one path search, kept from search to search: an entry
// counts only when stamped with the current search, so a search costs what
// it visits rather than the size of the mesh.
class SearchState {
 public:
  // Flags: in the end sector; in the 1-ring of the search's own corners;
  // next_to_corner known, and its value.
  static constexpr unsigned kEnd = 1, kNearCorner = 2, kCornerKnown = 4, kNextToCorner = 8;

  // Starts a search on a mesh of n vertices.
  void begin(size_t n) {
    if (stamp_.size() < n) {
      stamp_.resize(n, 0);
      entries_.resize(n);
    }
    ++search_;
    heap.clear();
  }
  double& dist(int v) { return entry(v).dist; }
  int& parent(int v) { return entry(v).parent; }
  double& guide_cost(int v) { return entry(v).guide_cost; }
  unsigned& flags(int v) { return entry(v).flags; }

  std::vector<std::pair<double, int>> heap;  // (cost + heuristic, vertex), a min-heap

 private:
  struct Entry {
    double dist, guide_cost;
    int parent;
    unsigned flags;
  };
  Entry& entry(int v) {
    if (stamp_[v] != search_) {
      stamp_[v] = search_;
      entries_[v] = {std::numeric_limits<double>::infinity(), -1.0, -1, 0};
    }
    return entries_[v];
  }
  std::vector<unsigned> stamp_;
  std::vector<Entry> entries_;
  unsigned search_ = 0;
};

// Traces all poly-pipe edges on a refinable copy of the surface.
class Tracer {
 public:
  Tracer(const TriMesh& input, const SurfaceQuery& surface, const PolyPipe& pp,
         const PartitionOptions& options)
      : input_(input), pp_(pp), layout_(pp.Q), options_(options), surface_(surface) {
    paths_.resize(layout_.num_edges());
    traced_.assign(layout_.num_edges(), 0);
    diagonal_ = bounding_box_diagonal(input.V);
  }

  SurfacePartition run(const Progress& progress) {
    // The guides do not read the mesh: the mesh (its faces one by one, one
    // core's work) is built beside them.
    tbb::parallel_invoke([&] { build_mesh(); }, [&] { compute_guides(); });
    insert_corners();
    for (int round = 0; round < 2; ++round) widen_corners();
    const std::vector<int> order = tracing_order();
    for (size_t i = 0; i < order.size(); ++i) {
      if (i % 16 == 0) progress.report("partition", static_cast<double>(i) / order.size());
      trace(order[i]);
    }
    split_bridging_edges();
    return extract();
  }

 private:
  // The input as the mesh the paths are traced and cut into.
  void build_mesh() {
    // Room for the splits too: refinement adds up to about half the faces.
    const size_t nv = input_.V.rows(), nf = input_.F.rows();
    mesh_.reserve(3 * nv / 2, 9 * nf / 4, 3 * nf / 2);
    for (Eigen::Index v = 0; v < input_.V.rows(); ++v) mesh_.add_vertex(to_om(input_.V.row(v)));
    mesh_.add_property(source_);
    for (Eigen::Index f = 0; f < input_.F.rows(); ++f) {
      const FH fh = mesh_.add_face(VH(input_.F(f, 0)), VH(input_.F(f, 1)), VH(input_.F(f, 2)));
      mesh_.property(source_, fh) = static_cast<int>(f);
    }
    path_of_vertex_.assign(mesh_.n_vertices(), -1);
  }

  // ---------------------------------------------------------------- corners
  static constexpr int kCorner = -2;  // path_of_vertex_ value of a corner

  bool blocked(VH v) const { return path_of_vertex_[v.idx()] != -1; }

  void grow_vertex_arrays() { path_of_vertex_.resize(mesh_.n_vertices(), -1); }

  // Inserts each poly-pipe vertex as a mesh vertex where it was projected.
  void insert_corners() {
    std::map<int, std::vector<int>> corners_by_source;
    corner_.assign(pp_.V.rows(), VH());
    for (Eigen::Index i = 0; i < pp_.V.rows(); ++i) {
      const Eigen::Vector3d p = pp_.V.row(i);
      const int source = pp_.surface_face[i];
      // Find the current face (inside the source triangle) holding p.
      FH best;
      double best_score = -std::numeric_limits<double>::infinity();
      for (FH f : faces_of_source(source)) {
        const Eigen::Vector3d w = barycentric(f, p);
        if (w.minCoeff() > best_score) best_score = w.minCoeff(), best = f;
      }
      const Eigen::Vector3d w = barycentric(best, p);
      VH fv[3];
      int k = 0;
      for (VH v : mesh_.fv_range(best)) fv[k++] = v;
      // Snap to a corner of the face when very close, split an edge when on it.
      const double snap = 1e-3;
      Eigen::Index imax;
      w.maxCoeff(&imax);
      VH v;
      if (w[imax] > 1 - snap) {
        v = fv[imax];
      } else {
        Eigen::Index imin;
        w.minCoeff(&imin);
        if (w[imin] < snap) {
          const HH h = halfedge_between(fv[(imin + 1) % 3], fv[(imin + 2) % 3]);
          v = mesh_.split_copy(mesh_.edge_handle(h), to_om(p));
        } else {
          v = mesh_.split_copy(best, to_om(p));
        }
        grow_vertex_arrays();
      }
      if (path_of_vertex_[v.idx()] == kCorner)
        throw Error("two poly-pipe vertices project onto the same surface point (vertex " +
                    std::to_string(i) + "); move the skeleton joints apart");
      path_of_vertex_[v.idx()] = kCorner;
      corner_[i] = v;
    }
  }

  std::vector<FH> faces_of_source(int source) {
    // A split keeps the original face as one of its pieces; the others are
    // appended, so only faces made since the input need a scan.
    std::vector<FH> out = {FH(source)};
    for (size_t f = input_.F.rows(); f < mesh_.n_faces(); ++f)
      if (mesh_.property(source_, FH(static_cast<int>(f))) == source)
        out.push_back(FH(static_cast<int>(f)));
    return out;
  }

  Eigen::Vector3d barycentric(FH f, const Eigen::Vector3d& p) const {
    Eigen::Vector3d x[3];
    int k = 0;
    for (VH v : mesh_.fv_range(f)) x[k++] = to_eigen(mesh_.point(v));
    // A degenerate sliver never wins the search for the containing face.
    return barycentric_coordinates(x[0], x[1], x[2], p).value_or(Eigen::Vector3d::Constant(-1));
  }

  HH halfedge_between(VH a, VH b) const { return mesh_.find_halfedge(a, b); }

  // Splits the edge opposite each corner in its incident triangles, doubling
  // the directions paths can leave the corner in.
  void widen_corners() {
    std::vector<OpenMesh::EdgeHandle> opposite;
    for (VH c : corner_)
      for (HH h : mesh_.voh_range(c)) opposite.push_back(mesh_.edge_handle(mesh_.next_halfedge_handle(h)));
    std::sort(opposite.begin(), opposite.end());
    opposite.erase(std::unique(opposite.begin(), opposite.end()), opposite.end());
    for (auto e : opposite) split_edge_at_midpoint(e);
  }

  // Splits the edges leaving the free vertices around a corner (not those to
  // the corner): the midpoints are free and outside the corner's ring, so a
  // path squeezed next to the corner gets somewhere to go.
  void refine_around(VH corner) {
    std::vector<OpenMesh::EdgeHandle> edges;
    for (VH w : mesh_.vv_range(corner)) {
      if (blocked(w)) continue;
      for (HH h : mesh_.voh_range(w)) {
        const VH x = mesh_.to_vertex_handle(h);
        if (x != corner && !path_edges_.count(edge_key(w, x))) edges.push_back(mesh_.edge_handle(h));
      }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (auto e : edges) split_edge_at_midpoint(e);
  }

  VH split_edge_at_midpoint(OpenMesh::EdgeHandle e) {
    const HH h = mesh_.halfedge_handle(e, 0);
    const OMesh::Point mid =
        (mesh_.point(mesh_.from_vertex_handle(h)) + mesh_.point(mesh_.to_vertex_handle(h))) * 0.5;
    const VH v = mesh_.split_copy(e, mid);
    grow_vertex_arrays();
    return v;
  }

  // ------------------------------------------------------------- ordering
  double corner_distance(int e) const {
    const auto& [a, b] = layout_.edge(e);
    return (pp_.V.row(a) - pp_.V.row(b)).norm();
  }

  // A spanning tree first (shortest edges first, Prim), then the rest by
  // length: a tree's embedding is fixed by the cyclic orders at its
  // vertices, and each later path splits one region in two.
  std::vector<int> tracing_order() const {
    const int nv = static_cast<int>(pp_.V.rows());
    std::vector<std::vector<int>> incident(nv);
    for (int e = 0; e < layout_.num_edges(); ++e)
      for (int v : layout_.edge(e)) incident[v].push_back(e);
    std::vector<char> in_tree(nv, 0), used(layout_.num_edges(), 0);
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    std::vector<int> order;
    const auto add_vertex = [&](int v) {
      in_tree[v] = 1;
      for (int e : incident[v]) heap.push({corner_distance(e), e});
    };
    add_vertex(0);
    while (!heap.empty()) {
      const int e = heap.top().second;
      heap.pop();
      const auto& [a, b] = layout_.edge(e);
      if (used[e] || (in_tree[a] && in_tree[b])) continue;
      used[e] = 1;
      order.push_back(e);
      add_vertex(in_tree[a] ? b : a);
    }
    std::vector<int> rest;
    for (int e = 0; e < layout_.num_edges(); ++e)
      if (!used[e]) rest.push_back(e);
    std::sort(rest.begin(), rest.end(),
              [&](int x, int y) { return corner_distance(x) < corner_distance(y); });
    order.insert(order.end(), rest.begin(), rest.end());
    return order;
  }

  // ---------------------------------------------------------------- guide
  // The radial image of the poly-pipe edge: rays from the interpolated
  // projection centres; where the centres leave the mesh, the surface point
  // closest to the straight chord instead.
  std::vector<Eigen::Vector3d> guide_curve(int a, int b) const {
    constexpr int kSamples = 24;
    std::vector<Eigen::Vector3d> g;
    const Eigen::Vector3d ca = pp_.centers.row(a), cb = pp_.centers.row(b);
    const Eigen::Vector3d da = pp_.directions.row(a), db = pp_.directions.row(b);
    const Eigen::Vector3d pa = pp_.V.row(a), pb = pp_.V.row(b);
    g.push_back(pa);
    for (int k = 1; k < kSamples; ++k) {
      const double s = static_cast<double>(k) / kSamples;
      const Eigen::Vector3d c = (1 - s) * ca + s * cb;
      const Eigen::Vector3d chord = (1 - s) * pa + s * pb;
      Eigen::Vector3d d = (1 - s) * da + s * db;
      std::optional<SurfacePoint> hit;
      if (d.norm() > 1e-6 && surface_.inside(c)) hit = surface_.first_hit(c, d);
      g.push_back(hit ? hit->position : surface_.closest_point(chord).position);
    }
    g.push_back(pb);
    return g;
  }

  // Guides depend only on the poly-pipe and the input surface, not on the
  // refined mesh, so they are all found at once, in parallel.
  void compute_guides() {
    guides_.resize(layout_.num_edges());
    tbb::parallel_for(0, layout_.num_edges(), [&](int e) {
      guides_[e] = guide_curve(layout_.edge(e)[0], layout_.edge(e)[1]);
    });
  }

  static double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& g) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i + 1 < g.size(); ++i) {
      const Eigen::Vector3d d = g[i + 1] - g[i];
      const double t = d.squaredNorm() > 0 ? std::clamp((p - g[i]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      best = std::min(best, (p - (g[i] + t * d)).squaredNorm());
    }
    return std::sqrt(best);
  }

  // ---------------------------------------------------------------- sectors
  // Mesh neighbours of `v` through which a path for poly-pipe edge a->b may
  // leave corner a: strictly between the paths of the traced edges around a
  // that come before and after a->b in the poly-pipe's cyclic order.
  std::vector<VH> sector(int a, int b) const {
    const VH v = corner_[a];
    // Traced neighbours of a in poly-pipe ccw order starting after b, and
    // how many untraced edges lie between them and a->b on either side.
    const std::vector<int> ring = layout_.ring(a, b);
    int before = -1, after = -1, untraced_after = 0, untraced_before = 0;
    for (size_t k = 1; k < ring.size(); ++k) {
      if (traced_[layout_.edge_of(a, ring[k])]) {
        if (after < 0) after = ring[k];
        before = ring[k];
        untraced_before = 0;
      } else {
        (after < 0 ? untraced_after : untraced_before)++;
      }
    }
    std::vector<VH> around;  // mesh neighbours, ccw
    for (VH w : mesh_.vv_ccw_range(v)) around.push_back(w);
    if (after < 0) return around;
    const VH stop_after = first_step(a, after), stop_before = first_step(a, before);
    // ccw from `before`'s step to `after`'s step, exclusive.
    const auto start = std::find(around.begin(), around.end(), stop_before) - around.begin();
    std::vector<VH> free;
    for (size_t k = 1; k <= around.size(); ++k) {
      const VH w = around[(start + k) % around.size()];
      if (w == stop_after) break;
      free.push_back(w);
    }
    // Leave one neighbour on each side for every edge still to come there,
    // so a path cannot shut a sector that a later path needs.
    const int lo = untraced_before, hi = static_cast<int>(free.size()) - 1 - untraced_after;
    if (lo > hi) return free;  // no room yet: refinement will add some
    return std::vector<VH>(free.begin() + lo, free.begin() + hi + 1);
  }

  // Second vertex of the traced path of edge a-b, seen from a.
  VH first_step(int a, int b) const {
    const int e = layout_.edge_of(a, b);
    const std::vector<VH>& p = paths_[e];
    return layout_.edge(e)[0] == a ? p[1] : p[p.size() - 2];
  }

  // ---------------------------------------------------------------- tracing
  void trace(int e) {
    const auto [a, b] = layout_.edge(e);
    const std::vector<Eigen::Vector3d>& guide = guides_[e];
    double guide_length = 0;
    for (size_t i = 0; i + 1 < guide.size(); ++i) guide_length += (guide[i + 1] - guide[i]).norm();
    const double sigma = std::max(0.25 * guide_length, 1e-9 * diagonal_);
    // No room: open gaps between adjacent paths and around both corners,
    // and in the last rounds let the path use its corners' rings.
    for (int round = 0; round <= options_.max_refinements; ++round) {
      const bool keep_out_of_rings = round < (options_.max_refinements + 1) / 2;
      std::vector<VH> path = shortest_path(a, b, guide, sigma, keep_out_of_rings);
      if (!path.empty()) {
        commit(e, std::move(path));
        return;
      }
      const double budget = options_.max_growth * std::max<double>(input_.V.rows(), 10000);
      if (static_cast<double>(mesh_.n_vertices()) > budget)
        throw Error("cannot trace poly-pipe edge " + std::to_string(a) + "-" + std::to_string(b) +
                    " on the surface: making room for it refined the surface from " +
                    std::to_string(input_.V.rows()) + " to " + std::to_string(mesh_.n_vertices()) +
                    " vertices; the poly-pipe does not fit this surface there (in a group, try "
                    "another reference model, or move the bones near these poly-pipe vertices)");
      split_bridging_edges();
      refine_around(corner_[a]);
      refine_around(corner_[b]);
    }
    throw Error("cannot trace poly-pipe edge " + std::to_string(a) + "-" + std::to_string(b) +
                " on the surface without crossing other patch boundaries; the skeleton may "
                "place these poly-pipe vertices on the wrong side of a thin part");
  }

  std::vector<VH> shortest_path(int a, int b, const std::vector<Eigen::Vector3d>& guide,
                                double sigma, bool keep_out_of_rings) {
    const VH source = corner_[a], target = corner_[b];
    const std::vector<VH> start = sector(a, b), end = sector(b, a);
    SearchState& st = search_;
    st.begin(mesh_.n_vertices());
    for (VH v : end) st.flags(v.idx()) |= SearchState::kEnd;
    for (VH corner : {source, target})  // their 1-rings
      for (VH w : mesh_.vv_range(corner)) st.flags(w.idx()) |= SearchState::kNearCorner;
    const auto at_end = [&](int v) { return (st.flags(v) & SearchState::kEnd) != 0; };
    // A direct edge when each end lies in the other's sector.
    if (at_end(source.idx()) && std::find(start.begin(), start.end(), target) != start.end())
      return {source, target};

    const Eigen::Vector3d goal = to_eigen(mesh_.point(target));
    const auto penalty = [&](VH v) {
      double& c = st.guide_cost(v.idx());
      if (c < 0) {
        const double d = distance_to_polyline(to_eigen(mesh_.point(v)), guide) / sigma;
        c = options_.guide_weight * std::min(d * d, 4.0);
      }
      return c;
    };
    const auto step_cost = [&](VH x, VH y) {
      const double len = (to_eigen(mesh_.point(x)) - to_eigen(mesh_.point(y))).norm();
      return len * (1.0 + 0.5 * (penalty(x) + penalty(y)));
    };
    using Item = std::pair<double, int>;
    const auto push = [&](double key, int v) {
      st.heap.emplace_back(key, v);
      std::push_heap(st.heap.begin(), st.heap.end(), std::greater<Item>());
    };
    const auto heuristic = [&](VH v) { return (to_eigen(mesh_.point(v)) - goal).norm(); };
    for (VH w : start) {
      if (blocked(w)) continue;
      const double c = step_cost(source, w);
      if (c < st.dist(w.idx())) {
        st.dist(w.idx()) = c;
        st.parent(w.idx()) = source.idx();
        push(c + heuristic(w), w.idx());
      }
    }
    int reached = -1;
    double best_total = std::numeric_limits<double>::infinity();
    while (!st.heap.empty()) {
      std::pop_heap(st.heap.begin(), st.heap.end(), std::greater<Item>());
      const auto [key, vi] = st.heap.back();
      st.heap.pop_back();
      if (key >= best_total) break;
      const VH v(vi);
      const double dist_v = st.dist(vi);
      if (key - heuristic(v) > dist_v + 1e-12) continue;  // stale
      if (at_end(vi)) {
        const double total = dist_v + step_cost(v, target);
        if (total < best_total) best_total = total, reached = vi;
      }
      for (VH w : mesh_.vv_range(v)) {
        if (blocked(w)) continue;
        const unsigned flags = st.flags(w.idx());
        const bool end_w = (flags & SearchState::kEnd) != 0;
        if (keep_out_of_rings && !end_w && (flags & SearchState::kNearCorner)) continue;
        const double c = dist_v + step_cost(v, w) * (!end_w && next_to_corner(w) ? 3.0 : 1.0);
        if (c < st.dist(w.idx())) {
          st.dist(w.idx()) = c;
          st.parent(w.idx()) = vi;
          push(c + heuristic(w), w.idx());
        }
      }
    }
    if (reached < 0) return {};
    std::vector<VH> path = {target};
    for (int v = reached; v != -1; v = st.parent(v)) path.push_back(VH(v));
    std::reverse(path.begin(), path.end());
    return path;
  }

  // Paths keep out of the 1-rings of their own corners except where they
  // leave or reach them, and pay extra to cross other corners' rings: a path
  // hugging a corner fills the sectors that later paths need. Remembered for
  // the rest of the search, which asks once per edge into v.
  bool next_to_corner(VH v) {
    unsigned& flags = search_.flags(v.idx());
    if (!(flags & SearchState::kCornerKnown)) {
      flags |= SearchState::kCornerKnown;
      for (VH w : mesh_.vv_range(v))
        if (path_of_vertex_[w.idx()] == kCorner) flags |= SearchState::kNextToCorner;
    }
    return (flags & SearchState::kNextToCorner) != 0;
  }

  void commit(int e, std::vector<VH> path) {
    for (size_t i = 1; i + 1 < path.size(); ++i) path_of_vertex_[path[i].idx()] = e;
    for (size_t i = 0; i + 1 < path.size(); ++i)
      path_edges_.insert(edge_key(path[i], path[i + 1]));
    traced_[e] = 1;
    paths_[e] = std::move(path);
  }

  static std::uint64_t edge_key(VH a, VH b) {
    const int lo = std::min(a.idx(), b.idx()), hi = std::max(a.idx(), b.idx());
    return (static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint32_t>(hi);
  }

  // Splits every edge that joins two path (or corner) vertices without being
  // a path edge: this opens room between adjacent paths, and afterwards no
  // interior edge of a patch joins two of its boundary vertices, which
  // Tutte-type parameterizations need to be bijective.
  void split_bridging_edges() {
    std::vector<OpenMesh::EdgeHandle> bridging;
    for (auto e : mesh_.edges()) {
      const HH h = mesh_.halfedge_handle(e, 0);
      const VH x = mesh_.from_vertex_handle(h), y = mesh_.to_vertex_handle(h);
      if (blocked(x) && blocked(y) && !path_edges_.count(edge_key(x, y))) bridging.push_back(e);
    }
    for (auto e : bridging) split_edge_at_midpoint(e);
  }

  // ---------------------------------------------------------------- patches
  SurfacePartition extract() const {
    SurfacePartition out;
    const Eigen::Index nv = static_cast<Eigen::Index>(mesh_.n_vertices());
    out.mesh.V.resize(nv, 3);
    for (VH v : mesh_.vertices()) out.mesh.V.row(v.idx()) = to_eigen(mesh_.point(v));
    out.mesh.F.resize(static_cast<Eigen::Index>(mesh_.n_faces()), 3);
    out.source_face.resize(static_cast<Eigen::Index>(mesh_.n_faces()));
    for (FH f : mesh_.faces()) {
      int k = 0;
      for (VH v : mesh_.fv_range(f)) out.mesh.F(f.idx(), k++) = v.idx();
      out.source_face[f.idx()] = mesh_.property(source_, f);
    }
    out.corner_vertex.resize(static_cast<Eigen::Index>(corner_.size()));
    for (size_t i = 0; i < corner_.size(); ++i) out.corner_vertex[i] = corner_[i].idx();
    out.edges.resize(layout_.num_edges(), 2);
    out.edge_paths.resize(layout_.num_edges());
    for (int e = 0; e < layout_.num_edges(); ++e) {
      out.edges.row(e) << layout_.edge(e)[0], layout_.edge(e)[1];
      for (VH v : paths_[e]) out.edge_paths[e].push_back(v.idx());
    }
    out.quad_edges = layout_.quad_edges();
    out.face_patch = Eigen::VectorXi::Constant(out.mesh.F.rows(), -1);
    for (Eigen::Index q = 0; q < pp_.Q.rows(); ++q) fill_patch(static_cast<int>(q), out);
    for (Eigen::Index f = 0; f < out.face_patch.size(); ++f)
      if (out.face_patch[f] < 0)
        throw Error("internal error: surface triangle " + std::to_string(f) +
                    " belongs to no patch (poly-pipe faces do not cover the surface)");
    return out;
  }

  // Floods the triangles left of the quad's first side, stopping at paths,
  // then checks that the region is a disk bounded by the four paths.
  void fill_patch(int q, SurfacePartition& out) const {
    const int a = pp_.Q(q, 0), b = pp_.Q(q, 1);
    const HH h = halfedge_between(corner_[a], first_step(a, b));
    std::vector<FH> stack = {mesh_.face_handle(h)};
    std::vector<FH> region;
    if (out.face_patch[stack[0].idx()] >= 0) throw overlap(q);
    out.face_patch[stack[0].idx()] = q;
    while (!stack.empty()) {
      const FH f = stack.back();
      stack.pop_back();
      region.push_back(f);
      for (HH fh : mesh_.fh_range(f)) {
        if (path_edges_.count(edge_key(mesh_.from_vertex_handle(fh), mesh_.to_vertex_handle(fh))))
          continue;
        const FH g = mesh_.opposite_face_handle(fh);
        if (out.face_patch[g.idx()] == q) continue;
        if (out.face_patch[g.idx()] >= 0) throw overlap(q);
        out.face_patch[g.idx()] = q;
        stack.push_back(g);
      }
    }
    // Disk: V - E + F = 1, and its boundary is exactly its four paths.
    std::vector<int> verts;
    std::vector<std::uint64_t> edges;
    int boundary = 0;
    for (FH f : region)
      for (HH fh : mesh_.fh_range(f)) {
        const VH x = mesh_.from_vertex_handle(fh), y = mesh_.to_vertex_handle(fh);
        verts.push_back(x.idx());
        edges.push_back(edge_key(x, y));
        if (path_edges_.count(edge_key(x, y))) ++boundary;
      }
    const auto count_distinct = [](auto& items) {
      std::sort(items.begin(), items.end());
      return static_cast<int>(std::unique(items.begin(), items.end()) - items.begin());
    };
    int expected_boundary = 0;
    for (int k = 0; k < 4; ++k)
      expected_boundary +=
          static_cast<int>(paths_[layout_.edge_of(pp_.Q(q, k), pp_.Q(q, (k + 1) % 4))].size()) - 1;
    const int euler = count_distinct(verts) - count_distinct(edges) + static_cast<int>(region.size());
    if (euler != 1 || boundary != expected_boundary)
      throw Error("the surface patch of poly-pipe face " + std::to_string(q) +
                  " is not a disk bounded by its four edges (Euler characteristic " +
                  std::to_string(euler) + "); the skeleton may not fit the model here");
  }

  Error overlap(int q) const {
    return Error("the surface patch of poly-pipe face " + std::to_string(q) +
                 " overlaps another patch: patch boundaries are tangled");
  }

  const TriMesh& input_;
  const PolyPipe& pp_;
  QuadLayout layout_;
  const PartitionOptions& options_;
  const SurfaceQuery& surface_;
  double diagonal_ = 1.0;
  OMesh mesh_;
  OpenMesh::FPropHandleT<int> source_;
  std::vector<VH> corner_;
  std::vector<int> path_of_vertex_;  // per mesh vertex: path id, kCorner, or -1
  std::vector<std::vector<VH>> paths_;
  std::vector<std::vector<Eigen::Vector3d>> guides_;  // per edge: its radial image
  SearchState search_;
  std::vector<char> traced_;
  std::unordered_set<std::uint64_t> path_edges_;
};

}  // namespace

SurfacePartition partition_surface(const TriMesh& mesh, const SurfaceQuery& surface,
                                   const PolyPipe& polypipe, const PartitionOptions& options,
                                   const Progress& progress) {
  Tracer tracer(mesh, surface, polypipe, options);
  SurfacePartition p = tracer.run(progress);
  progress.report("partition", 1.0);
  return p;
}

SurfacePartition partition_surface(const TriMesh& mesh, const PolyPipe& polypipe,
                                   const PartitionOptions& options, const Progress& progress) {
  return partition_surface(mesh, SurfaceQuery(mesh), polypipe, options, progress);
}

Eigen::VectorXd path_lengths(const SurfacePartition& partition) {
  Eigen::VectorXd len = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(partition.edge_paths.size()));
  for (size_t e = 0; e < partition.edge_paths.size(); ++e) {
    const auto& p = partition.edge_paths[e];
    for (size_t i = 0; i + 1 < p.size(); ++i)
      len[e] += (partition.mesh.V.row(p[i + 1]) - partition.mesh.V.row(p[i])).norm();
  }
  return len;
}

}  // namespace polypipe
