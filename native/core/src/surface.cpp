#include "polypipe/surface.h"

#include <vector>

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

Point to_cgal(const Eigen::Vector3d& p) { return Point(p.x(), p.y(), p.z()); }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }
}  // namespace

struct SurfaceQuery::Tree {
  std::vector<Triangle> triangles;
  polypipe::Tree tree;
};

SurfaceQuery::SurfaceQuery(const TriMesh& mesh) : tree_(std::make_unique<Tree>()) {
  tree_->triangles.reserve(mesh.F.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    tree_->triangles.emplace_back(to_cgal(mesh.V.row(mesh.F(f, 0))),
                                  to_cgal(mesh.V.row(mesh.F(f, 1))),
                                  to_cgal(mesh.V.row(mesh.F(f, 2))));
  tree_->tree.insert(tree_->triangles.begin(), tree_->triangles.end());
  tree_->tree.build();
  tree_->tree.accelerate_distance_queries();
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

SurfacePoint SurfaceQuery::closest_point(const Eigen::Vector3d& p) const {
  const auto [point, primitive] = tree_->tree.closest_point_and_primitive(to_cgal(p));
  SurfacePoint s;
  s.position = to_eigen(point);
  s.face = static_cast<int>(primitive - tree_->triangles.begin());
  s.barycentric = barycentric(s.face, s.position);
  s.distance = (s.position - p).norm();
  return s;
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
