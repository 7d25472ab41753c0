// Triangle and quad meshes as plain Eigen arrays, and reading them from files.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace polypipe {

using RowMatrix2d = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using RowMatrix2i = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;
using RowMatrix3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrix3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrix4i = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;

// A triangle mesh.
//   V  #V by 3  vertex positions
//   F  #F by 3  vertex indices, counter-clockwise seen from outside
struct TriMesh {
  RowMatrix3d V;
  RowMatrix3i F;
};

// A quad mesh.
//   V  #V by 3  vertex positions
//   Q  #Q by 4  vertex indices, counter-clockwise seen from outside
struct QuadMesh {
  RowMatrix3d V;
  RowMatrix4i Q;
};

// Reads OFF, OBJ or PLY (by extension). Polygons are fan-triangulated.
// Throws MeshError if the file cannot be read or holds no triangles.
TriMesh read_mesh(const std::string& path);

// Writes a quad mesh as OBJ. Throws Error if the file cannot be written.
void write_obj(const std::string& path, const QuadMesh& mesh);

// Barycentric weights of p projected onto the plane of triangle (a, b, c);
// nullopt for a degenerate triangle.
std::optional<Eigen::Vector3d> barycentric_coordinates(const Eigen::Vector3d& a,
                                                       const Eigen::Vector3d& b,
                                                       const Eigen::Vector3d& c,
                                                       const Eigen::Vector3d& p);

// Length of the diagonal of the axis-aligned bounding box of V.
double bounding_box_diagonal(const RowMatrix3d& V);

// Throws MeshError naming `model` unless the mesh is usable as input to the
// pipeline: non-empty, finite coordinates, valid indices, no degenerate
// faces, closed, 2-manifold, one connected component. Returns the genus.
int validate_input_mesh(const TriMesh& mesh, const std::string& model);

}  // namespace polypipe
