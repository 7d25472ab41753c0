#include "polypipe/surface.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>
#include <vector>

#include <tbb/parallel_invoke.h>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

namespace polypipe {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Ray = Kernel::Ray_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;

// Steps of the walk to a triangle near a query point; a walk that has not
// arrived by then still gives a bound, only a looser one.
constexpr int kMaxWalk = 16;
// How much farther than the walk's triangle the search's first bound is, in
// units of the mesh's size: far above rounding, far below any distance that
// matters.
constexpr double kBoundSlack = 1e-9;

Point to_cgal(const Eigen::Vector3d& p) { return Point(p.x(), p.y(), p.z()); }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

// Squared distance from p to triangle t (Ericson, "Real-Time Collision
// Detection" 2005, 5.1.5): a few dozen flops, where CGAL's exact-minded
// projection takes several times that. NaN for some degenerate triangles.
// `over` tells whether the closest point is inside the triangle.
double squared_distance(const Eigen::Vector3d& p, const Triangle& t, bool& over) {
  over = false;
  const Eigen::Vector3d a = to_eigen(t[0]), b = to_eigen(t[1]), c = to_eigen(t[2]);
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a, bp = p - b, cp = p - c;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - d1 / (d1 - d3) * ab).squaredNorm();
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - d2 / (d2 - d6) * ac).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (bp - (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)).squaredNorm();
  const double w = 1 / (va + vb + vc);
  over = true;
  return (ap - vb * w * ab - vc * w * ac).squaredNorm();
}

double squared_distance(const Eigen::Vector3d& p, const Triangle& t) {
  bool over;
  return squared_distance(p, t, over);
}

// CGAL's closest-point search (its Projection_traits, the same steps in the
// same tree order, so the same answer), with cheap tests first: a box or a
// triangle is passed over if it is farther than the bound (with slack for
// rounding), and only the others are projected CGAL's way.
class BoundedSearch {
 public:
  BoundedSearch(const Eigen::Vector3d& p, const Point& bound, TriangleIterator near, double slack)
      : p_(p), closest_(bound), triangle_(near), slack_(slack) {
    shrink();
  }

  bool go_further() const { return true; }

  void intersection(const Point& query, const Primitive& primitive) {
    const Triangle& t = *primitive.id();
    if (!(squared_distance(p_, t) <= reach_)) return;
    const Point c = Kernel::Construct_projected_point_3()(t, query);
    if (Kernel::Compare_distance_3()(query, c, closest_) != CGAL::LARGER && c != closest_) {
      closest_ = c;
      triangle_ = primitive.id();
      shrink();
    }
  }

  template <typename Node>
  bool do_intersect(const Point&, const Node& node) const {
    const CGAL::Bbox_3& b = node.bbox();
    double d = 0;
    for (int i = 0; i < 3; ++i) {
      const double out = std::max({b.min(i) - p_[i], p_[i] - b.max(i), 0.0});
      d += out * out;
    }
    return d <= reach_;
  }

  Point closest() const { return closest_; }
  TriangleIterator triangle() const { return triangle_; }

 private:
  void shrink() {
    const double r = (to_eigen(closest_) - p_).norm() + slack_;
    reach_ = r * r;
  }

  Eigen::Vector3d p_;
  Point closest_;
  TriangleIterator triangle_;
  double slack_;
  double reach_ = 0;  // squared distance beyond which nothing is projected
};

// Per triangle, the triangles across its edges (-1 on a border; round an
// edge of more than two, each the next).
std::vector<std::array<int, 3>> triangles_across(const RowMatrix3i& F) {
  std::vector<std::tuple<int, int, int>> edges;  // (smaller end, larger end, 3 * face + side)
  edges.reserve(3 * F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      edges.emplace_back(std::min(a, b), std::max(a, b), static_cast<int>(3 * f + k));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::array<int, 3>> across(F.rows(), {-1, -1, -1});
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && std::get<0>(edges[j]) == std::get<0>(edges[i]) &&
           std::get<1>(edges[j]) == std::get<1>(edges[i]))
      ++j;
    for (size_t k = i; j - i > 1 && k < j; ++k) {
      const int side = std::get<2>(edges[k]), next = std::get<2>(edges[k + 1 < j ? k + 1 : i]);
      across[side / 3][side % 3] = next / 3;
    }
    i = j;
  }
  return across;
}

}  // namespace

struct SurfaceQuery::Tree {
  std::vector<Triangle> triangles;
  // Per triangle, the triangles across its edges (-1 on a border; round an
  // edge of more than two, each the next).
  std::vector<std::array<int, 3>> across;
  double slack = 0;  // kBoundSlack in mesh units
  polypipe::Tree tree;
};

SurfaceQuery::SurfaceQuery(const TriMesh& mesh) : tree_(std::make_unique<Tree>()) {
  tree_->triangles.reserve(mesh.F.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    tree_->triangles.emplace_back(to_cgal(mesh.V.row(mesh.F(f, 0))),
                                  to_cgal(mesh.V.row(mesh.F(f, 1))),
                                  to_cgal(mesh.V.row(mesh.F(f, 2))));
  tree_->slack = kBoundSlack * bounding_box_diagonal(mesh.V);
  // The neighbour table and the tree are independent: built side by side.
  tbb::parallel_invoke([&] { tree_->across = triangles_across(mesh.F); },
                       [&] {
                         tree_->tree.insert(tree_->triangles.begin(), tree_->triangles.end());
                         tree_->tree.build();
                         tree_->tree.accelerate_distance_queries();
                       });
}

SurfaceQuery::~SurfaceQuery() = default;

Eigen::Vector3d SurfaceQuery::barycentric(int face, const Eigen::Vector3d& p) const {
  const Triangle& t = tree_->triangles[face];
  return barycentric_coordinates(to_eigen(t[0]), to_eigen(t[1]), to_eigen(t[2]), p)
      .value_or(Eigen::Vector3d::Constant(1.0 / 3));
}

Eigen::Vector3d SurfaceQuery::face_normal(int face) const {
  const Triangle& t = tree_->triangles.at(face);
  const Eigen::Vector3d n = (to_eigen(t[1]) - to_eigen(t[0])).cross(to_eigen(t[2]) - to_eigen(t[0]));
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

std::optional<SurfacePoint> SurfaceQuery::first_hit(const Eigen::Vector3d& origin,
                                                    const Eigen::Vector3d& direction) const {
  const Ray ray(to_cgal(origin), Kernel::Vector_3(direction.x(), direction.y(), direction.z()));
  const auto hit = tree_->tree.first_intersection(ray);
  if (!hit) return std::nullopt;
  const Point* p = boost::get<Point>(&hit->first);
  if (!p) return std::nullopt;  // the ray runs inside a triangle's plane
  SurfacePoint s;
  s.position = to_eigen(*p);
  s.face = static_cast<int>(hit->second - tree_->triangles.begin());
  s.barycentric = barycentric(s.face, s.position);
  s.distance = (s.position - origin).norm() / direction.norm();
  return s;
}

SurfacePoint SurfaceQuery::closest_on(int face, const Eigen::Vector3d& position, const Eigen::Vector3d& p) const {
  SurfacePoint s;
  s.position = position;
  s.face = face;
  s.barycentric = barycentric(face, position);
  s.distance = (position - p).norm();
  return s;
}

SurfacePoint SurfaceQuery::closest_point(const Eigen::Vector3d& p) const {
  const auto [point, primitive] = tree_->tree.closest_point_and_primitive(to_cgal(p));
  return closest_on(static_cast<int>(primitive - tree_->triangles.begin()), to_eigen(point), p);
}

// CGAL's search takes every triangle at most as close as its bound (keeping
// its triangle if the point is the same), starting from the kd-tree's
// nearest triangle corner. From a bound just farther than the closest
// triangle it meets the closest ones in the same order, so it ends on the
// same point and triangle, having opened only the boxes that near p. Only
// where a corner of the triangle found is as close can the kd-tree's start
// have been that corner, kept: then the search is CGAL's own.
SurfacePoint SurfaceQuery::closest_point(const Eigen::Vector3d& p, int near) const {
  const std::vector<Triangle>& triangles = tree_->triangles;
  bool over;  // p is over the inside of triangle `near`: the walk ends there
  double nearest = squared_distance(p, triangles.at(near), over);
  if (!std::isfinite(nearest)) return closest_point(p);
  for (int step = 0; step < kMaxWalk && !over; ++step) {
    const int from = near;
    for (int other : tree_->across[from]) {
      if (other < 0) continue;
      bool inside;
      const double d = squared_distance(p, triangles[other], inside);
      if (d < nearest) nearest = d, near = other, over = inside;
    }
    if (near == from) break;
  }
  const Point query = to_cgal(p);
  BoundedSearch search(p, Point(p.x() + std::sqrt(nearest) + tree_->slack, p.y(), p.z()), triangles.begin() + near,
                       tree_->slack);
  tree_->tree.traversal(query, search);
  const Point point = search.closest();
  const Triangle& t = *search.triangle();
  for (int k = 0; k < 3; ++k)
    if (Kernel::Compare_distance_3()(query, t[k], point) != CGAL::LARGER) return closest_point(p);
  return closest_on(static_cast<int>(search.triangle() - triangles.begin()), to_eigen(point), p);
}

bool SurfaceQuery::inside(const Eigen::Vector3d& p) const {
  // Irrational-ish directions make rays through edges and vertices unlikely;
  // the vote settles the rare one that does.
  static const Eigen::Vector3d dirs[3] = {{0.5773, 0.5925, 0.5617},
                                          {-0.7071, 0.3123, -0.6346},
                                          {0.2113, -0.8877, 0.4089}};
  int votes = 0;
  for (const auto& d : dirs) {
    const Ray ray(to_cgal(p), Kernel::Vector_3(d.x(), d.y(), d.z()));
    if (tree_->tree.number_of_intersected_primitives(ray) % 2 == 1) ++votes;
  }
  return votes >= 2;
}

}  // namespace polypipe
