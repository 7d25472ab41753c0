// Combinatorial checks of polygon meshes: closedness, manifoldness, genus.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

namespace polypipe {

struct TopologyReport {
  int num_vertices = 0;           // vertices used by at least one face
  int num_edges = 0;
  int num_faces = 0;
  int boundary_edges = 0;         // edges with one incident face
  int boundary_loops = 0;         // connected chains of boundary edges (holes)
  int nonmanifold_edges = 0;      // edges with three or more incident faces
  int nonmanifold_vertices = 0;   // vertices whose faces form more than one fan
  int inconsistent_edges = 0;     // interior edges used twice in the same direction
  int degenerate_faces = 0;       // faces that repeat a vertex
  int components = 0;             // connected components of the face graph
  int euler = 0;                  // V - E + F

  // One example of each defect, for messages (-1 when there is none).
  std::array<int, 2> first_boundary_edge = {-1, -1};
  std::array<int, 2> first_nonmanifold_edge = {-1, -1};
  int first_nonmanifold_edge_faces = 0;  // how many faces meet there
  int first_nonmanifold_vertex = -1;
  int first_degenerate_face = -1;
  std::array<int, 2> first_inconsistent_edge = {-1, -1};
  std::vector<int> component_faces;      // faces per component, largest first

  bool closed() const { return boundary_edges == 0; }
  bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
  bool oriented() const { return inconsistent_edges == 0; }
  // Genus of a closed, manifold, connected surface; -1 otherwise.
  int genus() const;
};

// Faces given as rows of vertex indices (triangles, quads) or as index lists
// (mixed polygons). Vertex indices must be in [0, num_vertices).
TopologyReport analyze_topology(const std::vector<std::vector<int>>& faces, int num_vertices);

// Vertices on edges that only one face uses (open edges), ascending.
std::vector<int> open_edge_vertices(const std::vector<std::vector<int>>& faces, int num_vertices);

// Vertices whose faces form more than one fan, ascending.
std::vector<int> nonmanifold_vertex_list(const std::vector<std::vector<int>>& faces,
                                         int num_vertices);

// Which faces to reverse so that every edge shared by two faces is used once
// in each direction (the fewer of each component's two choices).
// Empty when no such choice exists (non-manifold edges, or a one-sided
// surface such as a Moebius strip).
std::vector<char> faces_to_flip_for_orientation(const std::vector<std::vector<int>>& faces);

// analyze_topology without the vertex fans (nonmanifold_vertices stays 0):
// edges, orientation and components, for what needs only those.
TopologyReport analyze_edges(const std::vector<std::vector<int>>& faces, int num_vertices);

// Rows of a face matrix as index lists.
template <typename Derived>
std::vector<std::vector<int>> face_lists(const Eigen::MatrixBase<Derived>& faces) {
  std::vector<std::vector<int>> list(faces.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (Eigen::Index k = 0; k < faces.cols(); ++k) list[f].push_back(faces(f, k));
  return list;
}

template <typename Derived>
TopologyReport analyze_topology(const Eigen::MatrixBase<Derived>& faces, int num_vertices) {
  return analyze_topology(face_lists(faces), num_vertices);
}

}  // namespace polypipe
