// Quality metrics of parameterizations and quad meshes: L2 stretch, surface
// distance (Hausdorff, RMS), quad shape quality and validity. Definitions and
// the tests that pin them: docs/metrics.md.
//
// L2 stretch follows
//   P. V. Sander, J. Snyder, S. J. Gortler, H. Hoppe. "Texture mapping
//   progressive meshes". SIGGRAPH 2001.
// For a triangle T mapped affinely from its 2D domain (s, t) to 3D, with
// Ss = dq/ds, St = dq/dt, a = Ss.Ss, b = Ss.St, c = St.St:
//   L2(T)  = sqrt((a + c) / 2)                        (rms of the singular values)
//   Linf(T) = G, the larger singular value
//   L2(M)  = sqrt(sum L2(T)^2 A3(T) / sum A3(T))      (A3: 3D area)
//   L2n(M) = L2(M) * sqrt(sum A2(T) / sum A3(T))      (A2: 2D area; >= 1, = 1 iff
//                                                      an isometry up to one scale)
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/surface.h"
#include "polypipe/topology.h"

namespace polypipe {

// ---------------------------------------------------------------- stretch --

struct StretchOptions {
  // A domain triangle with |A2| <= degenerate_tolerance * (UV bounding-box
  // diagonal)^2 is degenerate: its stretch is infinite, so it is counted and
  // left out of the sums rather than making every figure infinite.
  double degenerate_tolerance = 1e-14;
};

struct StretchResult {
  double l2 = 0.0;              // L2(M): in 3D length per domain length
  double l2_normalized = 0.0;   // L2n(M): scale-free, >= 1
  double linf = 0.0;            // max over faces of the larger singular value
  double linf_normalized = 0.0; // linf scaled like l2_normalized
  // Per face: L2(T) of each triangle (parameterization_stretch) or of each
  // quad (quad_mesh_stretch, over its four split triangles); +inf for a
  // degenerate domain triangle.
  std::vector<double> per_face;
  int flipped = 0;        // domain triangles with negative signed 2D area (still summed, by |A2|)
  int degenerate = 0;     // domain triangles of (near) zero 2D area (not summed)
  double area_3d = 0.0;   // sum of A3 over the summed triangles
  double area_2d = 0.0;   // sum of |A2| over the summed triangles
  // With patch ids (parameterization_stretch's `patch`; in quad_mesh_stretch
  // each quad is a patch): L2n(M) split
  // exactly as within_patches * patch_areas. patch_areas is the L2n the
  // patches would have if each were mapped isometrically up to its own scale
  //   sqrt(sum_p w_p * sum A2 / (sum A3)^2),  w_p = A3(p)^2 / A2(p),
  // which is above 1 whenever the patches' 3D areas per unit domain differ;
  // within_patches is the w-weighted rms of each patch's own L2n(p),
  //   sqrt(sum L2(T)^2 A3(T) / sum_p w_p),
  // which is above 1 when a patch is not mapped isometrically up to a scale.
  // 0 when no patch ids were given.
  double within_patches = 0.0;
  double patch_areas = 0.0;

  // No flipped and no degenerate domain triangle.
  bool locally_injective() const { return flipped == 0 && degenerate == 0; }
};

// L2 stretch of the map UV -> V3 over all triangles together (one global
// normalization). A flipped triangle's stretch does not depend on the sign of
// its area, so it enters the sums with |A2| and is also counted in `flipped`.
//   V3  #V by 3  surface positions
//   UV  #V by 2  domain positions (s, t)
//   F   #F by 3  triangles, indices into both V3 and UV
// Throws MeshError on mismatched sizes or out-of-range indices.
StretchResult parameterization_stretch(const RowMatrix3d& V3, const RowMatrix2d& UV,
                                       const RowMatrix3i& F, const StretchOptions& options = {});
// Same, also splitting L2n into within_patches and patch_areas.
//   patch  #F  patch id (>= 0) of each triangle
StretchResult parameterization_stretch(const RowMatrix3d& V3, const RowMatrix2d& UV,
                                       const RowMatrix3i& F, const Eigen::VectorXi& patch,
                                       const StretchOptions& options = {});

// L2 stretch of a quad mesh as if every quad were parameterized over the unit
// square, corners (0,0) (1,0) (1,1) (0,1) in the order of Q's row. Each quad is
// split both ways, (0,1,2)+(0,2,3) and (0,1,3)+(1,2,3); the four triangles
// enter the sums with weight 1/2, i.e. the two splits are averaged. Makes any
// remesher's output comparable; a flat grid of squares gives l2_normalized = 1,
// of r:1 rectangles sqrt((r^2 + 1) / (2 r)). `flipped` and `degenerate` stay 0
// (the domain is always the unit square).
StretchResult quad_mesh_stretch(const QuadMesh& mesh);

// --------------------------------------------------------------- distance --

struct SurfaceDistanceOptions {
  // Uniform random samples by area on each surface (plus all its vertices).
  int samples = 200000;
  // If > 0, overrides `samples`: each surface gets ceil(density * its area).
  double samples_per_unit_area = 0.0;
  // Seeds the sampling, so results are reproducible run to run.
  std::uint64_t seed = 1;
};

struct SurfaceDistanceResult {
  // One-sided: from the samples of one surface to the other surface.
  double hausdorff_a_to_b = 0.0;  // max distance
  double hausdorff_b_to_a = 0.0;
  double rms_a_to_b = 0.0;        // area-weighted root mean square distance
  double rms_b_to_a = 0.0;
  // Two-sided: max of the one-sided Hausdorff distances, and
  // sqrt((rms_a_to_b^2 + rms_b_to_a^2) / 2) (both sides weigh the same).
  double hausdorff = 0.0;
  double rms = 0.0;
  // The two-sided values divided by `diagonal`, a's bounding-box diagonal.
  double hausdorff_relative = 0.0;
  double rms_relative = 0.0;
  double diagonal = 0.0;
  int samples_a = 0;  // points sampled on a (random + vertices)
  int samples_b = 0;
};

// Distance between two surfaces, sampled on both. `a` is the reference (the
// input surface): relative values are fractions of its bounding-box diagonal.
// Vertices enter the Hausdorff distances only; the RMS values come from the
// area-uniform samples, so they estimate the area integral without bias.
// Closest points are found in parallel (oneTBB). Throws MeshError if a mesh
// has no faces.
SurfaceDistanceResult surface_distance(const TriMesh& a, const TriMesh& b,
                                       const SurfaceDistanceOptions& options = {});
// Each quad q split along its shorter diagonal into triangles 2q and 2q + 1
// (the surface the distances below measure).
TriMesh triangulate_shorter_diagonal(const QuadMesh& mesh);

// Same, with b's quads split along their shorter diagonal.
SurfaceDistanceResult surface_distance(const TriMesh& a, const QuadMesh& b,
                                       const SurfaceDistanceOptions& options = {});
// Same, with `a_surface` an index of a built earlier (PolyPipeResult::surface).
SurfaceDistanceResult surface_distance(const TriMesh& a, const SurfaceQuery& a_surface,
                                       const QuadMesh& b,
                                       const SurfaceDistanceOptions& options = {});

// ---------------------------------------------------------- quad quality --

struct QuadQualityResult {
  // Interior corner angles in degrees, in [0, 360): the angle between the two
  // edges at the corner, replaced by 360 minus it at a reflex corner (negative
  // scaled Jacobian). Zero at a zero-length edge.
  double mean_angle_deviation = 0.0;  // mean over all corners of |angle - 90|
  double min_angle = 0.0;
  double max_angle = 0.0;
  // Scaled Jacobian of corner i (edges e1 = v[i+1] - v[i], e2 = v[i-1] - v[i]):
  //   (e1 x e2) . n / (|e1| |e2|),  n = unit((v2 - v0) x (v3 - v1)),
  // the quad's unit vector area (Verdict's center normal). 1 at a right
  // angle, sin(angle) when convex, negative at a reflex corner or where the
  // quad folds over itself. A quad's value is the min over its corners.
  double min_scaled_jacobian = 0.0;
  std::vector<double> per_quad_scaled_jacobian;  // #Q, min over each quad's corners
  int inverted_quads = 0;    // quads with a corner of negative scaled Jacobian
  int degenerate_quads = 0;  // zero-length edge or zero vector area; scaled Jacobian 0
  // Interior vertices are those on no boundary edge; valence counts edges.
  int irregular_vertices = 0;           // interior vertices with valence != 4
  int boundary_vertices = 0;
  std::vector<int> valence_histogram;   // [k]: interior vertices of valence k
};

// Shape quality of every quad corner and the valence of every vertex used by
// a quad. Throws MeshError on out-of-range indices.
QuadQualityResult quad_quality(const QuadMesh& mesh);

// Smallest scaled Jacobian over the four corners of quad q (negative:
// inverted; 0 for a degenerate quad), as quad_quality counts it.
double quad_min_scaled_jacobian(const QuadMesh& mesh, Eigen::Index q);
// Same for a quad given by its four corner positions, in order.
double quad_min_scaled_jacobian(const std::array<Eigen::Vector3d, 4>& corners);

// --------------------------------------------------------- surface facing --

struct SurfaceFacingResult {
  // Per quad, the cosine between its unit vector area (as quad_quality) and
  // the mean of the surface's unit face normals at the closest points of its
  // four corners; 0 where either is zero (degenerate quad, normals cancelling).
  std::vector<double> per_quad_cosine;  // #Q
  int turned_over_quads = 0;            // cosine < 0
};

// Cosine between the quad's unit vector area and `under` (the sum of the
// surface normals below its corners); 0 where either is zero. Below 0: the
// quad lies turned over.
double quad_facing_cosine(const std::array<Eigen::Vector3d, 4>& corners, const Eigen::Vector3d& under);

// Which way each quad faces against the surface it stands for. A quad can be
// well shaped about its own normal (positive scaled Jacobian) and still lie
// turned over on the surface, the grid folded back along its edges: seen
// from outside it shows its back. quad_quality cannot see that; this can, for
// any remesher's output measured against its input. Throws MeshError on
// out-of-range indices.
SurfaceFacingResult surface_facing(const SurfaceQuery& surface, const QuadMesh& mesh);

// -------------------------------------------------------------- validity --

struct ValidityReport {
  TopologyReport topology;
  bool closed = false;
  bool manifold = false;
  bool oriented = false;
  int components = 0;
  int genus = -1;          // -1 unless closed, manifold and connected
  int expected_genus = -1;
  int inverted_quads = 0;
  int degenerate_quads = 0;
  // Facing against the input surface (surface_facing); validity() leaves it
  // 0, the pipeline's measure fills it in.
  int turned_over_quads = 0;

  // What docs/metrics.md asks of an output: closed, 2-manifold, consistently
  // oriented, one component of the input's genus, no inverted, turned-over
  // or degenerate quad.
  bool valid() const {
    return closed && manifold && oriented && components == 1 && genus == expected_genus &&
           inverted_quads == 0 && turned_over_quads == 0 && degenerate_quads == 0 &&
           topology.degenerate_faces == 0;
  }
};

ValidityReport validity(const QuadMesh& mesh, int expected_genus);

}  // namespace polypipe
