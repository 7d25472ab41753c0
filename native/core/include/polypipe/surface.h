// Geometric queries on a triangle mesh: ray casting, closest points and
// inside tests, backed by CGAL's AABB tree. Building the tree is the costly
// part, so a pipeline builds one per model and hands it to every stage.
#pragma once

#include <memory>
#include <optional>

#include <Eigen/Core>

#include "polypipe/mesh.h"

namespace polypipe {

struct SurfacePoint {
  Eigen::Vector3d position;
  int face = -1;               // triangle index in the mesh
  Eigen::Vector3d barycentric; // weights of the triangle's three vertices
  double distance = 0.0;       // from the query point (ray parameter for rays)
};

class SurfaceQuery {
 public:
  // Copies the triangles it needs: `mesh` may change or go away afterwards.
  // Const queries only read the tree, so threads may share one object.
  explicit SurfaceQuery(const TriMesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(const SurfaceQuery&) = delete;
  SurfaceQuery& operator=(const SurfaceQuery&) = delete;

  // First intersection of the ray origin + s * direction, s > 0.
  std::optional<SurfacePoint> first_hit(const Eigen::Vector3d& origin,
                                        const Eigen::Vector3d& direction) const;
  SurfacePoint closest_point(const Eigen::Vector3d& p) const;
  // The same point and triangle as closest_point(p), found faster when p is
  // near triangle `near` (a valid index; the nearer, the faster).
  SurfacePoint closest_point(const Eigen::Vector3d& p, int near) const;
  // Whether p lies inside the closed surface (majority of three ray parities).
  bool inside(const Eigen::Vector3d& p) const;
  // Unit normal of triangle `face` (right-handed in its vertex order; zero if degenerate).
  Eigen::Vector3d face_normal(int face) const;

 private:
  struct Tree;
  // Weights of p on triangle `face`.
  Eigen::Vector3d barycentric(int face, const Eigen::Vector3d& p) const;
  // The answer to the closest-point query p: `position` on triangle `face`.
  SurfacePoint closest_on(int face, const Eigen::Vector3d& position, const Eigen::Vector3d& p) const;
  std::unique_ptr<Tree> tree_;
};

}  // namespace polypipe
