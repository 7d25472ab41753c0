// What a vertex move on a quad mesh looks at: the quads around the vertex,
// their worst shape, which way they face, their edge length and how far they
// pass from a point.
// Shared by fairing (fair.h), untangling (untangle.h), reaching tips
// (tips.h) and turning quads back (unturn.h).
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"

namespace polypipe::detail {

// Per vertex, the quads that use it (#V lists of rows of mesh.Q).
std::vector<std::vector<int>> quads_of_vertices(const QuadMesh& mesh);

// The corners of `quads`, each once, in increasing order.
std::vector<int> corners_of(const QuadMesh& mesh, const std::vector<int>& quads);

// The quads that use any of `vertices` (`quads_of_vertex` from
// quads_of_vertices), each once, in increasing order.
std::vector<int> quads_of(const std::vector<std::vector<int>>& quads_of_vertex, const std::vector<int>& vertices);

// The edge neighbours of corner v in quad q: the one after v and the one
// before it (v must be a corner of q).
std::pair<int, int> neighbours_in_quad(const QuadMesh& mesh, int q, int v);

// Smallest scaled Jacobian (metrics.h) over `quads`; 1 for none.
double worst_jacobian(const QuadMesh& mesh, const std::vector<int>& quads);

// Cosine between quad q's normal and the surface under it (metrics.h,
// surface_facing), `normal` (#V) being the surface's unit normal under each
// vertex.
double facing_cosine(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal);

// Whether quad q faces against the surface under it (metrics.h,
// surface_facing), `normal` (#V) being the surface's unit normal under each
// vertex.
bool turned_over(const QuadMesh& mesh, int q, const std::vector<Eigen::Vector3d>& normal);

// How many of `quads` are turned_over.
int count_turned_over(const QuadMesh& mesh, const std::vector<int>& quads, const std::vector<Eigen::Vector3d>& normal);

// Distance from p to the quads, each taken as the four triangles of its two
// diagonal splits (so the answer does not depend on how it is split).
double distance_to_quads(const QuadMesh& mesh, const std::vector<int>& quads, const Eigen::Vector3d& p);

// The same for quad q alone.
double distance_to_quad(const QuadMesh& mesh, int q, const Eigen::Vector3d& p);

// Mean of v's edge neighbours in `quads` (those round v): where smoothing
// would put it. Over a fold narrower than a quad it lies inside the surface,
// and its closest surface point brings a vertex that slipped to the far side
// of a thin part back.
Eigen::Vector3d neighbour_mean(const QuadMesh& mesh, const std::vector<int>& quads, int v);

// Corner k of quad q pulled in to the mean of the other three corners, then
// the fraction t of the way back towards where it is (0: the mean): a corner
// on the far side of a part narrower than the quad comes to the near side.
Eigen::Vector3d pulled_towards_others(const QuadMesh& mesh, int q, int k, double t);

// Mean length of the edges of `quads` that leave v.
double mean_edge_length(const QuadMesh& mesh, int v, const std::vector<int>& quads);

// mean_edge_length averaged over `vertices` (`quads_of_vertex` from
// quads_of_vertices): the scale of a move of those vertices together.
double mean_edge_length_of(const QuadMesh& mesh, const std::vector<int>& vertices,
                           const std::vector<std::vector<int>>& quads_of_vertex);

// `directions` steps of length `step` evenly round the plane normal to the
// unit vector n: the trial moves of a compass search in a tangent plane.
std::vector<Eigen::Vector3d> compass_steps(const Eigen::Vector3d& n, double step, int directions);

// The other meshes of a compatible group in the frame of meshes[i], each
// brought onto meshes[reference] by its least-squares similarity (Umeyama
// 1991), as the add-on's morph object does: the half-way blend with mesh j
// is 0.5 (meshes[i]->V + partners[j']).
std::vector<RowMatrix3d> blend_partners(const std::vector<QuadMesh*>& meshes, int reference, size_t i);

}  // namespace polypipe::detail
