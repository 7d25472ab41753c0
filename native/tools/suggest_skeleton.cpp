// suggest_skeleton: propose a curve skeleton for a closed triangle mesh with CGAL's
// mean-curvature-flow skeletonization, as a starting point for hand-authored fixtures.
//
//   suggest_skeleton mesh.off [out.json] [--prune F] [--eps F] [--model NAME]
//
// The MCF skeleton is a graph of many short edges.  It is reduced to its branch nodes
// (degree != 2) and the polylines between them; leaf branches shorter than F * bbox diagonal
// are pruned (default 0.03), then every polyline is simplified (Douglas-Peucker, tolerance
// eps * bbox diagonal, default 0.015) and written as bones in the polypipe-skeleton JSON format
// with generic names "arc<i>.<k>".  A top-level "nodes" array (not part of the schema, ignored
// by readers of bones) lists branch nodes and leaves with their degree and the mean distance
// of their corresponding surface vertices ("radius").
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Mean_curvature_flow_skeletonization.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

typedef CGAL::Simple_cartesian<double> K;
typedef K::Point_3 Point;
typedef CGAL::Surface_mesh<Point> Mesh;
typedef CGAL::Mean_curvature_flow_skeletonization<Mesh> Skeletonization;
typedef Skeletonization::Skeleton Skeleton;
typedef boost::graph_traits<Skeleton>::vertex_descriptor SV;

struct Arc {
  std::vector<int> pts;  // skeleton vertex ids, first and last are nodes
  bool alive = true;
};

static double dist(const Point& a, const Point& b) { return std::sqrt(CGAL::squared_distance(a, b)); }

static void douglas_peucker(const std::vector<Point>& p, int i, int j, double eps, std::vector<char>& keep) {
  if (j <= i + 1) return;
  K::Segment_3 s(p[i], p[j]);
  double best = -1; int bi = -1;
  for (int k = i + 1; k < j; ++k) {
    double d = (p[i] == p[j]) ? dist(p[k], p[i]) : std::sqrt(CGAL::squared_distance(p[k], s));
    if (d > best) { best = d; bi = k; }
  }
  if (best > eps) {
    keep[bi] = 1;
    douglas_peucker(p, i, bi, eps, keep);
    douglas_peucker(p, bi, j, eps, keep);
  }
}

static std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}
static std::string pt(const Point& p) { return "[" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + "]"; }

int main(int argc, char** argv) {
  std::string in, out, model;
  double prune = 0.03, eps = 0.015;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--prune" && i + 1 < argc) prune = std::atof(argv[++i]);
    else if (a == "--eps" && i + 1 < argc) eps = std::atof(argv[++i]);
    else if (a == "--model" && i + 1 < argc) model = argv[++i];
    else if (a == "-h" || a == "--help") {
      std::cout << "usage: suggest_skeleton mesh.off [out.json] [--prune F] [--eps F] [--model NAME]\n";
      return 0;
    } else if (in.empty()) in = a;
    else out = a;
  }
  if (in.empty()) { std::cerr << "usage: suggest_skeleton mesh.off [out.json] [--prune F] [--eps F]\n"; return 2; }
  if (model.empty()) {
    std::string b = in.substr(in.find_last_of('/') == std::string::npos ? 0 : in.find_last_of('/') + 1);
    model = b.substr(0, b.find_last_of('.'));
  }
  Mesh mesh;
  if (!CGAL::IO::read_polygon_mesh(in, mesh) || mesh.is_empty()) { std::cerr << "cannot read " << in << "\n"; return 1; }
  if (!CGAL::is_triangle_mesh(mesh)) CGAL::Polygon_mesh_processing::triangulate_faces(mesh);
  if (!CGAL::is_closed(mesh)) { std::cerr << "mesh is not closed\n"; return 1; }

  CGAL::Bbox_3 bb = CGAL::bbox_3(mesh.points().begin(), mesh.points().end());
  double diag = std::sqrt(std::pow(bb.xmax() - bb.xmin(), 2) + std::pow(bb.ymax() - bb.ymin(), 2) +
                          std::pow(bb.zmax() - bb.zmin(), 2));

  Skeleton skel;
  {
    Skeletonization mcs(mesh);
    mcs(skel);
  }
  const int n = static_cast<int>(boost::num_vertices(skel));
  std::vector<Point> P(n);
  std::vector<double> R(n, 0.0);
  std::vector<std::vector<int>> adj(n);
  for (SV v : CGAL::make_range(vertices(skel))) {
    P[v] = skel[v].point;
    double s = 0; int c = 0;
    for (auto mv : skel[v].vertices) { s += dist(P[v], mesh.point(mv)); ++c; }
    R[v] = c ? s / c : 0.0;
  }
  for (auto e : CGAL::make_range(edges(skel))) {
    int a = static_cast<int>(source(e, skel)), b = static_cast<int>(target(e, skel));
    adj[a].push_back(b); adj[b].push_back(a);
  }

  // Trace arcs between nodes (degree != 2).
  std::vector<Arc> arcs;
  std::set<std::pair<int, int>> used;  // directed first edge of each traced arc
  auto is_node = [&](int v) { return adj[v].size() != 2; };
  std::vector<char> visited(n, 0);
  auto trace = [&](int start, int next) {
    Arc arc; arc.pts.push_back(start);
    int prev = start, cur = next;
    visited[start] = 1;
    while (true) {
      arc.pts.push_back(cur);
      visited[cur] = 1;
      if (is_node(cur) || cur == start) break;
      int nx = adj[cur][0] == prev ? adj[cur][1] : adj[cur][0];
      prev = cur; cur = nx;
    }
    int last = arc.pts.back(), before = arc.pts[arc.pts.size() - 2];
    used.insert({start, next});
    used.insert({last, before});
    arcs.push_back(arc);
  };
  for (int v = 0; v < n; ++v)
    if (is_node(v))
      for (int w : adj[v]) if (!used.count({v, w})) trace(v, w);
  for (int v = 0; v < n; ++v)  // node-free cycles
    if (!visited[v] && adj[v].size() == 2) trace(v, adj[v][0]);

  // Iteratively prune short leaf arcs and dissolve degree-2 nodes.
  auto arc_len = [&](const Arc& a) {
    double L = 0; for (size_t i = 1; i < a.pts.size(); ++i) L += dist(P[a.pts[i - 1]], P[a.pts[i]]); return L; };
  bool changed = true;
  while (changed) {
    changed = false;
    std::map<int, int> deg;
    for (auto& a : arcs) if (a.alive) { deg[a.pts.front()]++; deg[a.pts.back()]++; }
    int alive = 0; for (auto& a : arcs) alive += a.alive;
    for (auto& a : arcs) {
      if (!a.alive || alive <= 1) continue;
      int f = a.pts.front(), b = a.pts.back();
      bool leaf = (deg[f] == 1) != (deg[b] == 1);
      if (leaf && arc_len(a) < prune * diag) { a.alive = false; changed = true; break; }
    }
    if (changed) continue;
    for (auto& kv : deg) {
      if (kv.second != 2) continue;
      int v = kv.first;
      std::vector<Arc*> inc;
      for (auto& a : arcs) if (a.alive && (a.pts.front() == v || a.pts.back() == v)) inc.push_back(&a);
      if (inc.size() != 2) continue;  // a self-loop through v: keep v as its node
      Arc* a = inc[0]; Arc* b = inc[1];
      if (a->pts.back() != v) std::reverse(a->pts.begin(), a->pts.end());
      if (b->pts.front() != v) std::reverse(b->pts.begin(), b->pts.end());
      a->pts.insert(a->pts.end(), b->pts.begin() + 1, b->pts.end());
      b->alive = false; changed = true; break;
    }
  }

  std::ostringstream js;
  js << "{\n  \"format\": \"polypipe-skeleton\",\n  \"version\": 1,\n  \"model\": \"" << model << "\",\n";
  js << "  \"bones\": [\n";
  bool first = true;
  int ai = 0;
  std::map<int, int> deg;
  for (auto& a : arcs) if (a.alive) { deg[a.pts.front()]++; deg[a.pts.back()]++; }
  for (auto& a : arcs) {
    if (!a.alive) continue;
    std::vector<Point> p; for (int v : a.pts) p.push_back(P[v]);
    std::vector<char> keep(p.size(), 0); keep.front() = keep.back() = 1;
    douglas_peucker(p, 0, static_cast<int>(p.size()) - 1, eps * diag, keep);
    if (a.pts.front() == a.pts.back() && std::count(keep.begin(), keep.end(), 1) < 4) {
      // a closed loop needs at least three bones
      keep[p.size() / 3] = 1; keep[2 * p.size() / 3] = 1;
    }
    std::vector<int> k; for (size_t i = 0; i < p.size(); ++i) if (keep[i]) k.push_back(static_cast<int>(i));
    for (size_t s = 1; s < k.size(); ++s) {
      js << (first ? "" : ",\n") << "    {\"name\": \"arc" << ai << "." << (s - 1) << "\", \"head\": " << pt(p[k[s - 1]])
         << ", \"tail\": " << pt(p[k[s]]) << ", \"radius_head\": " << num(R[a.pts[k[s - 1]]])
         << ", \"radius_tail\": " << num(R[a.pts[k[s]]]) << "}";
      first = false;
    }
    ++ai;
  }
  js << "\n  ],\n  \"nodes\": [\n";
  first = true;
  for (auto& kv : deg) {
    js << (first ? "" : ",\n") << "    {\"position\": " << pt(P[kv.first]) << ", \"degree\": " << kv.second
       << ", \"radius\": " << num(R[kv.first]) << "}";
    first = false;
  }
  js << "\n  ],\n  \"bbox_diagonal\": " << num(diag) << "\n}\n";
  if (out.empty()) std::cout << js.str();
  else { std::ofstream f(out); f << js.str(); }
  std::cerr << model << ": " << n << " skeleton vertices, " << ai << " arcs, " << deg.size() << " nodes\n";
  return 0;
}
