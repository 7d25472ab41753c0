#include "polypipe/topology.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <utility>

namespace polypipe {

int TopologyReport::genus() const {
  if (!closed() || !manifold() || components != 1 || (2 - euler) % 2 != 0) return -1;
  return (2 - euler) / 2;
}

namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

TopologyReport analyze_topology(const std::vector<std::vector<int>>& faces, int num_vertices) {
  TopologyReport r;
  r.num_faces = static_cast<int>(faces.size());

  // Undirected edge -> (number of uses in each direction, faces using it).
  struct EdgeUse {
    int forward = 0, backward = 0;
    std::vector<int> faces;
  };
  std::map<std::pair<int, int>, EdgeUse> edges;
  std::vector<char> used(num_vertices, 0);
  for (int f = 0; f < r.num_faces; ++f) {
    const auto& face = faces[f];
    std::vector<int> sorted = face;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) ++r.degenerate_faces;
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[(k + 1) % face.size()];
      used[a] = 1;
      if (a == b) continue;
      EdgeUse& e = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? e.forward : e.backward)++;
      e.faces.push_back(f);
    }
  }
  r.num_vertices = static_cast<int>(std::count(used.begin(), used.end(), 1));
  r.num_edges = static_cast<int>(edges.size());
  r.euler = r.num_vertices - r.num_edges + r.num_faces;

  std::vector<int> parent(r.num_faces);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& [key, e] : edges) {
    const int n = e.forward + e.backward;
    if (n == 1) ++r.boundary_edges;
    if (n >= 3) ++r.nonmanifold_edges;
    if (n == 2 && (e.forward == 2 || e.backward == 2)) ++r.inconsistent_edges;
    for (size_t k = 1; k < e.faces.size(); ++k)
      parent[find_root(parent, e.faces[k])] = find_root(parent, e.faces[0]);
  }
  for (int f = 0; f < r.num_faces; ++f)
    if (find_root(parent, f) == f) ++r.components;

  // A manifold vertex's incident faces form one fan: connected through the
  // edges at that vertex. Count fans per vertex with a local union-find.
  std::vector<std::vector<int>> vertex_faces(num_vertices);
  for (int f = 0; f < r.num_faces; ++f)
    for (int v : faces[f]) vertex_faces[v].push_back(f);
  for (int v = 0; v < num_vertices; ++v) {
    auto& vf = vertex_faces[v];
    if (vf.size() < 2) continue;
    std::sort(vf.begin(), vf.end());
    vf.erase(std::unique(vf.begin(), vf.end()), vf.end());
    std::vector<int> local(vf.size());
    std::iota(local.begin(), local.end(), 0);
    // Faces sharing an edge (v, w) are in the same fan.
    std::map<int, int> first_face_with_neighbor;
    for (size_t i = 0; i < vf.size(); ++i) {
      const auto& face = faces[vf[i]];
      const int n = static_cast<int>(face.size());
      for (int k = 0; k < n; ++k) {
        if (face[k] != v) continue;
        for (int w : {face[(k + 1) % n], face[(k + n - 1) % n]}) {
          auto [it, inserted] = first_face_with_neighbor.emplace(w, static_cast<int>(i));
          if (!inserted)
            local[find_root(local, static_cast<int>(i))] = find_root(local, it->second);
        }
      }
    }
    int fans = 0;
    for (size_t i = 0; i < vf.size(); ++i)
      if (find_root(local, static_cast<int>(i)) == static_cast<int>(i)) ++fans;
    if (fans > 1) ++r.nonmanifold_vertices;
  }
  return r;
}

}  // namespace polypipe
