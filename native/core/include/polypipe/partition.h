// Cutting the model surface into one patch per poly-pipe face by tracing
// every poly-pipe edge as a path on the surface (after Praun, Sweldens,
// Schroeder 2001, "Consistent mesh parameterizations", and Kraevoy, Sheffer
// 2004, "Cross-parameterization and compatible remeshing of 3D models").
//
// Paths run along edges of a refined copy of the surface: poly-pipe vertices
// are inserted as mesh vertices and edges are split where paths need room, so
// paths effectively cut through the original triangles. Paths never share a
// vertex except at their ends, leave and enter every poly-pipe vertex in the
// poly-pipe's cyclic order, and follow the radial image of their poly-pipe
// edge (which fixes their homotopy class around handles). Each patch is then
// checked to be a disk bounded by its face's four paths.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "polypipe/mesh.h"
#include "polypipe/polypipe.h"
#include "polypipe/progress.h"
#include "polypipe/surface.h"

namespace polypipe {

struct PartitionOptions {
  // Weight of the pull towards the radial image of a poly-pipe edge, relative
  // to path length (0: plain shortest paths).
  double guide_weight = 4.0;
  // Rounds of splitting edges between adjacent paths when a path finds no room.
  int max_refinements = 6;
  // The refined surface may grow to this many times max(input vertices,
  // 10,000); beyond, tracing stops with an error rather than exhausting
  // memory (each round can double the vertices round a corner: a bear in a
  // camel's poly-pipe structure grew from 10,096 to 5.4 million vertices).
  // The fixtures grow 1.0-4.5 times.
  double max_growth = 40.0;
};

struct SurfacePartition {
  // The input surface, refined: original vertices keep their index and
  // position; new vertices lie on the original triangles.
  TriMesh mesh;
  Eigen::VectorXi face_patch;     // #F  poly-pipe quad that each triangle belongs to
  Eigen::VectorXi corner_vertex;  // #P.V  mesh vertex at each poly-pipe vertex
  RowMatrix2i edges;              // #E by 2  poly-pipe edges (a, b), a < b
  RowMatrix4i quad_edges;         // #Q by 4  edge of side k of quad q (from Q(q,k) to Q(q,k+1))
  // #E chains of mesh vertices from corner_vertex[a] to corner_vertex[b].
  std::vector<std::vector<int>> edge_paths;
  // Original triangle each refined triangle lies in (for carrying data across).
  Eigen::VectorXi source_face;    // #F
};

// Throws Error (naming the poly-pipe edge) if a path cannot be traced within
// options.max_growth or a patch is not a disk. `surface` indexes `mesh` (PolyPipeResult::surface).
SurfacePartition partition_surface(const TriMesh& mesh, const SurfaceQuery& surface,
                                   const PolyPipe& polypipe, const PartitionOptions& options = {},
                                   const Progress& progress = {});
// Same, indexing `mesh` itself.
SurfacePartition partition_surface(const TriMesh& mesh, const PolyPipe& polypipe,
                                   const PartitionOptions& options = {},
                                   const Progress& progress = {});

// The surface length of each poly-pipe edge's path.  Result: #E
Eigen::VectorXd path_lengths(const SurfacePartition& partition);

}  // namespace polypipe
