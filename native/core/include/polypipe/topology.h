// Combinatorial checks of polygon meshes: closedness, manifoldness, genus.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace polypipe {

struct TopologyReport {
  int num_vertices = 0;           // vertices used by at least one face
  int num_edges = 0;
  int num_faces = 0;
  int boundary_edges = 0;         // edges with one incident face
  int nonmanifold_edges = 0;      // edges with three or more incident faces
  int nonmanifold_vertices = 0;   // vertices whose faces form more than one fan
  int inconsistent_edges = 0;     // interior edges used twice in the same direction
  int degenerate_faces = 0;       // faces that repeat a vertex
  int components = 0;             // connected components of the face graph
  int euler = 0;                  // V - E + F

  bool closed() const { return boundary_edges == 0; }
  bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
  bool oriented() const { return inconsistent_edges == 0; }
  // Genus of a closed, manifold, connected surface; -1 otherwise.
  int genus() const;
};

// Faces given as rows of vertex indices (triangles, quads) or as index lists
// (mixed polygons). Vertex indices must be in [0, num_vertices).
TopologyReport analyze_topology(const std::vector<std::vector<int>>& faces, int num_vertices);

template <typename Derived>
TopologyReport analyze_topology(const Eigen::MatrixBase<Derived>& faces, int num_vertices) {
  std::vector<std::vector<int>> list(faces.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (Eigen::Index k = 0; k < faces.cols(); ++k) list[f].push_back(faces(f, k));
  return analyze_topology(list, num_vertices);
}

}  // namespace polypipe
