#include "polypipe/topology.h"

#include <algorithm>
#include <functional>
#include <numeric>
#include <tuple>
#include <utility>

#include "grouped_by_key.h"

namespace polypipe {

int TopologyReport::genus() const {
  if (!closed() || !manifold() || components != 1 || (2 - euler) % 2 != 0) return -1;
  return (2 - euler) / 2;
}

namespace {

// Union-find over 0..n-1.
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void join(int a, int b) { parent_[find(a)] = find(b); }

 private:
  std::vector<int> parent_;
};

// One side of an edge: face `face` runs from lo to hi when `forward`.
struct HalfEdge {
  int lo, hi, face;
  bool forward;
};

// Half-edges of all faces, sorted by (lo, hi, face) so that the uses of one
// edge are adjacent. Sorting (rather than a map of edges) keeps a
// million-triangle mesh at a few tens of megabytes; a counting pass on `lo`
// first leaves only each vertex's few edges to sort (a full sort of a
// 40k-vertex mesh's half-edges took a sixth of reading and validating it).
std::vector<HalfEdge> sorted_half_edges(const std::vector<std::vector<int>>& faces) {
  // Calls f(lo, hi, face, forward) for each half-edge.
  const auto each = [&](auto&& f) {
    for (int face = 0; face < static_cast<int>(faces.size()); ++face) {
      const auto& corners = faces[face];
      for (size_t k = 0; k < corners.size(); ++k) {
        const int a = corners[k], b = corners[(k + 1) % corners.size()];
        if (a != b) f(std::min(a, b), std::max(a, b), face, a < b);
      }
    }
  };
  int largest = -1;
  each([&](int lo, int, int, bool) { largest = std::max(largest, lo); });
  detail::Grouped<HalfEdge> by_lo = detail::grouped_by_key<HalfEdge>(largest + 1, [&](auto&& emit) {
    each([&](int lo, int hi, int face, bool forward) { emit(lo, HalfEdge{lo, hi, face, forward}); });
  });
  std::vector<HalfEdge>& out = by_lo.values;
  for (int lo = 0; lo <= largest; ++lo)
    std::sort(out.begin() + by_lo.start[lo], out.begin() + by_lo.start[lo + 1],
              [](const HalfEdge& x, const HalfEdge& y) { return std::tie(x.hi, x.face) < std::tie(y.hi, y.face); });
  return std::move(out);
}

// Walks the runs of half-edges that share an edge: edge counts, boundary
// loops, orientation and face components.
void count_edges(const std::vector<HalfEdge>& he, int num_faces, int num_vertices,
                 TopologyReport& r) {
  DisjointSets face_sets(num_faces), boundary_sets(num_vertices);
  std::vector<char> on_boundary(num_vertices, 0);
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    int forward = 0;
    while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) forward += he[j++].forward;
    const int n = static_cast<int>(j - i), backward = n - forward;
    const std::array<int, 2> edge = {he[i].lo, he[i].hi};
    ++r.num_edges;
    if (n == 1) {
      if (r.boundary_edges++ == 0) r.first_boundary_edge = edge;
      on_boundary[edge[0]] = on_boundary[edge[1]] = 1;
      boundary_sets.join(edge[0], edge[1]);
    }
    if (n >= 3 && r.nonmanifold_edges++ == 0) {
      r.first_nonmanifold_edge = edge;
      r.first_nonmanifold_edge_faces = n;
    }
    if (n == 2 && (forward == 2 || backward == 2) && r.inconsistent_edges++ == 0)
      r.first_inconsistent_edge = edge;
    for (size_t k = i + 1; k < j; ++k) face_sets.join(he[k].face, he[i].face);
    i = j;
  }
  for (int v = 0; v < num_vertices; ++v)
    if (on_boundary[v] && boundary_sets.find(v) == v) ++r.boundary_loops;
  std::vector<int> size(num_faces, 0);
  for (int f = 0; f < num_faces; ++f) ++size[face_sets.find(f)];
  for (int f = 0; f < num_faces; ++f)
    if (size[f] > 0 && face_sets.find(f) == f) r.component_faces.push_back(size[f]);
  std::sort(r.component_faces.begin(), r.component_faces.end(), std::greater<int>());
  r.components = static_cast<int>(r.component_faces.size());
}

// A manifold vertex's incident faces form one fan: connected through the
// edges at that vertex. Lists vertices with more than one fan.
std::vector<int> multi_fan_vertices(const std::vector<std::vector<int>>& faces, int num_vertices) {
  std::vector<int> out;
  detail::Grouped<int> incident = detail::grouped_by_key<int>(num_vertices, [&](auto&& emit) {  // faces at each vertex
    for (int f = 0; f < static_cast<int>(faces.size()); ++f)
      for (int v : faces[f]) emit(v, f);
  });
  std::vector<std::pair<int, int>> neighbor_face;  // (neighbour vertex, local face)
  for (int v = 0; v < num_vertices; ++v) {
    auto first = incident.values.begin() + incident.start[v];
    auto last = incident.values.begin() + incident.start[v + 1];
    std::sort(first, last);
    last = std::unique(first, last);
    const int count = static_cast<int>(last - first);
    if (count < 2) continue;
    neighbor_face.clear();
    for (int i = 0; i < count; ++i) {
      const auto& face = faces[first[i]];
      const int n = static_cast<int>(face.size());
      for (int k = 0; k < n; ++k)
        if (face[k] == v)
          for (int w : {face[(k + 1) % n], face[(k + n - 1) % n]})
            if (w != v) neighbor_face.emplace_back(w, i);
    }
    std::sort(neighbor_face.begin(), neighbor_face.end());
    DisjointSets fans(count);
    for (size_t k = 1; k < neighbor_face.size(); ++k)
      if (neighbor_face[k].first == neighbor_face[k - 1].first)
        fans.join(neighbor_face[k].second, neighbor_face[k - 1].second);
    int roots = 0;
    for (int i = 0; i < count; ++i) roots += fans.find(i) == i;
    if (roots > 1) out.push_back(v);
  }
  return out;
}

}  // namespace

TopologyReport analyze_edges(const std::vector<std::vector<int>>& faces, int num_vertices) {
  TopologyReport r;
  r.num_faces = static_cast<int>(faces.size());
  std::vector<char> used(num_vertices, 0);
  std::vector<int> sorted;
  for (int f = 0; f < r.num_faces; ++f) {
    sorted = faces[f];
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() &&
        r.degenerate_faces++ == 0)
      r.first_degenerate_face = f;
    for (int v : faces[f]) used[v] = 1;
  }
  r.num_vertices = static_cast<int>(std::count(used.begin(), used.end(), 1));
  count_edges(sorted_half_edges(faces), r.num_faces, num_vertices, r);
  r.euler = r.num_vertices - r.num_edges + r.num_faces;
  return r;
}

TopologyReport analyze_topology(const std::vector<std::vector<int>>& faces, int num_vertices) {
  TopologyReport r = analyze_edges(faces, num_vertices);
  const std::vector<int> fans = multi_fan_vertices(faces, num_vertices);
  r.nonmanifold_vertices = static_cast<int>(fans.size());
  if (!fans.empty()) r.first_nonmanifold_vertex = fans[0];
  return r;
}

std::vector<int> open_edge_vertices(const std::vector<std::vector<int>>& faces, int num_vertices) {
  const std::vector<HalfEdge> he = sorted_half_edges(faces);
  std::vector<char> open(num_vertices, 0);
  for (size_t i = 0; i < he.size(); ++i) {
    const bool alone = (i == 0 || he[i - 1].lo != he[i].lo || he[i - 1].hi != he[i].hi) &&
                       (i + 1 == he.size() || he[i + 1].lo != he[i].lo || he[i + 1].hi != he[i].hi);
    if (alone) open[he[i].lo] = open[he[i].hi] = 1;
  }
  std::vector<int> out;
  for (int v = 0; v < num_vertices; ++v)
    if (open[v]) out.push_back(v);
  return out;
}

std::vector<int> nonmanifold_vertex_list(const std::vector<std::vector<int>>& faces,
                                         int num_vertices) {
  return multi_fan_vertices(faces, num_vertices);
}

std::vector<char> faces_to_flip_for_orientation(const std::vector<std::vector<int>>& faces) {
  const std::vector<HalfEdge> he = sorted_half_edges(faces);
  // Calls f(face, neighbour, same) for both sides of each two-face edge, same
  // telling whether both use it the same way (then exactly one of them must
  // flip); false if an edge has more than two faces.
  bool two_sided = true;
  const auto each_pair = [&](auto&& f) {
    for (size_t i = 0; i < he.size();) {
      size_t j = i;
      while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
      if (j - i > 2) {
        two_sided = false;
        return;
      }
      if (j - i == 2) {
        const bool same = he[i].forward == he[i + 1].forward;
        f(he[i].face, he[i + 1].face, same);
        f(he[i + 1].face, he[i].face, same);
      }
      i = j;
    }
  };
  // Face f's neighbours, in the order of the sorted half-edges.
  const detail::Grouped<std::pair<int, bool>> across =
      detail::grouped_by_key<std::pair<int, bool>>(faces.size(), [&](auto&& emit) {
        each_pair([&](int f, int g, bool same) { emit(f, std::make_pair(g, same)); });
      });
  if (!two_sided) return {};
  std::vector<char> flip(faces.size(), 0), seen(faces.size(), 0);
  for (size_t start = 0; start < faces.size(); ++start) {
    if (seen[start]) continue;
    seen[start] = 1;
    std::vector<int> stack = {static_cast<int>(start)}, component;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      component.push_back(f);
      for (size_t k = across.start[f]; k < across.start[f + 1]; ++k) {
        const auto [g, same] = across.values[k];
        const char want = static_cast<char>(flip[f] ^ same);
        if (!seen[g]) {
          seen[g] = 1;
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want) {
          return {};  // one-sided
        }
      }
    }
    // Reverse the fewer faces of the component.
    size_t flipped = 0;
    for (int f : component) flipped += flip[f];
    if (2 * flipped > component.size())
      for (int f : component) flip[f] ^= 1;
  }
  return flip;
}

}  // namespace polypipe
