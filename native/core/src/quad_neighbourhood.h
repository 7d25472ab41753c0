// What a vertex move on a quad mesh looks at: the quads around the vertex,
// their worst shape, which way they face, their edge length and how far they
// pass from a point.
// Shared by fairing (fair.h) and untangling (untangle.h).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"

namespace polypipe::detail {

// Per vertex, the quads that use it (#V lists of rows of mesh.Q).
std::vector<std::vector<int>> quads_of_vertices(const QuadMesh& mesh);

// Smallest scaled Jacobian (metrics.h) over `quads`; 1 for none.
double worst_jacobian(const QuadMesh& mesh, const std::vector<int>& quads);

// Whether quad q faces against the surface under it (metrics.h,
// surface_facing), `normal` (#V) being the surface's unit normal under each
// vertex.
bool turned_over(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal);

// How many of `quads` are turned_over.
int count_turned_over(const QuadMesh& mesh, const std::vector<int>& quads, const std::vector<Eigen::Vector3d>& normal);

// Distance from p to the quads, each taken as the four triangles of its two
// diagonal splits (so the answer does not depend on how it is split).
double distance_to_quads(const QuadMesh& mesh, const std::vector<int>& quads, const Eigen::Vector3d& p);

// Mean length of the edges of `quads` that leave v.
double mean_edge_length(const QuadMesh& mesh, int v, const std::vector<int>& quads);

}  // namespace polypipe::detail
