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

// What reading a mesh file repaired (docs/robustness.md): only what cannot
// change the surface's shape.
struct MeshRepairs {
  int welded_vertices = 0;        // duplicates (equal coordinates) on open edges joined
  int triangulated_polygons = 0;  // faces of four or more corners, fan-triangulated
  int dropped_faces = 0;          // faces left with fewer than three distinct corners
  int dropped_vertices = 0;       // vertices no face uses
  int flipped_faces = 0;          // reversed to agree with most of their neighbours
  bool turned_outwards = false;   // every face reversed: the closed surface faced inwards
  bool any() const {
    return welded_vertices || triangulated_polygons || dropped_faces || dropped_vertices ||
           flipped_faces || turned_outwards;
  }
};

// Reads OFF or OBJ (own readers: every face is kept, so validation sees the
// file's real defects) or PLY/STL (OpenMesh), by extension, then repairs as
// MeshRepairs says. Throws MeshError naming the file (and line) if it cannot
// be read or holds no faces.
TriMesh read_mesh(const std::string& path, MeshRepairs* repairs = nullptr);

// The same for OFF text in memory (`name` is used in messages).
TriMesh parse_off(const std::string& text, const std::string& name = "OFF text",
                  MeshRepairs* repairs = nullptr);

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

// Throws MeshError naming `model` and the first offending vertex, face or
// edge unless the mesh is usable as input to the pipeline: non-empty, finite
// coordinates, valid indices, no degenerate (zero-area) faces, closed,
// 2-manifold, oriented, one connected component, no loose vertices. Returns
// the genus.
int validate_input_mesh(const TriMesh& mesh, const std::string& model);
// Its first checks alone (non-empty, finite coordinates within 1e100, valid
// indices): what a SurfaceQuery needs, so the index can be built while the
// rest of the checks run.
void validate_mesh_values(const TriMesh& mesh, const std::string& model);
// The rest of the checks, on a mesh that passed validate_mesh_values.
// Returns the genus.
int validate_mesh_topology(const TriMesh& mesh, const std::string& model);

}  // namespace polypipe
