// Untangling the inverted quads that sampling and fairing leave, on the input
// surface. The vertices of a quad whose scaled Jacobian is below a target move
// to where the smallest scaled Jacobian of their quads is largest: the local
// max-min of optimization-based untangling (Freitag, Plassmann 2000, "Local
// optimization-based simplicial mesh untangling and improvement"), searched
// without derivatives (the max-min is not smooth, and a quad folded over a
// crease has no useful gradient) by a compass search in the surface's tangent
// plane (Kolda, Lewis, Torczon 2003, "Optimization by direct search"), plus
// two geometric trial points: the mean of the vertex's neighbours and the
// corner that makes its worst quad a parallelogram. Every trial point is put
// back onto the closest surface point. A vertex is moved alone, then, for
// quads still poor, with the other free corners of the quad and with each
// edge's other end: a quad wrapped over a finger narrower than itself has no
// single-vertex move that helps, while its neighbours have room. When the
// sweeps stall, the neighbourhood of each quad still inverted (one, two or
// three rings of quads) is re-embedded in its tangent plane: Tutte's
// barycentric embedding (1963) with the ring's boundary and the poly-pipe
// corners pinned, put back onto the surface, then searched as above; kept
// only if fewer of its quads are inverted and the worst did not fall. When
// that stalls too, the poly-pipe corners of the quads still inverted may
// slide a little (a sliver at a valence-3 corner whose patch boundaries leave
// it in nearly one direction opens no other way), and the search goes on;
// last, a quad still inverted may open turned over. Otherwise no move turns
// a quad over on the surface (metrics.h, surface_facing). Finally the quads
// still near 0 (UntangleOptions::polish) are searched with finer steps and
// their poly-pipe corners released, and a corner of a quad still inverted is
// pulled in towards its other three (UntangleOptions::pull_in).
//
// For a compatible group the same search runs on each model with its half-way
// blends with the others in the objective (each model brought onto the
// reference by its best similarity, as the add-on's morph object does), so the
// linear morph at 0.5 gets no inverted quad either, and no move there inverts
// more of the model's own quads. While a quad stays inverted, the pass goes
// over the models again (a few rounds, on those quads only): a blend one
// model could not open may open once the other has moved.
#pragma once

#include <vector>

#include "polypipe/mesh.h"
#include "polypipe/surface.h"

namespace polypipe {

struct UntangleOptions {
  int iterations = 20;  // Gauss-Seidel sweeps over the vertices of poor quads (0: off)
  // Quads with scaled Jacobian below this are worked on: above 0, so an
  // untangled quad keeps a margin (a blend with another model, or Blender's
  // single-precision copy, does not flip it back).
  double target = 0.2;
  // How far, in units of its mean edge length, a vertex's quads may pass from
  // where the vertex was before untangling (fidelity: it may not slide off a
  // finger or claw tip; with half an edge the humanoid group's armadillo at
  // 2000 quads went from 3.6 % to 4.9 % Hausdorff).
  double sample_drift = 0.1;
  // Nor may its quads pass further from the surface (at their centres and
  // edge midpoints) than before the move or than this many mean edge
  // lengths: a quad opened across a crease must not bridge it.
  double surface_gap = 0.05;
  // Rings of quads round a quad still inverted when the sweeps stall that
  // are re-embedded together (1, then 2, ...; 0: off).
  int unfold_rings = 3;
  // When all else stalls, the fixed vertices of quads still inverted
  // (poly-pipe corners at a sliver) may move after all, this many of their
  // mean edge lengths at most (0: never).
  double corner_slide = 2.0;
  // Last of all, a quad still inverted may open turned over, one more turned
  // over for each fewer inverted (fairing and the sweeps before turn no quad
  // over); meanwhile a vertex's quads may pass this many of its mean edge
  // lengths from where it was, as far as fairing lets them
  // (FairingOptions::sample_drift), where those slivers used to open (man at
  // 10,000 quads: 1 inverted with sample_drift).
  double turn_drift = 0.25;
  // Then the quads still below this scaled Jacobian (slivers stalled just
  // above or below 0) are searched once more, their poly-pipe corners
  // released (within corner_slide), with steps down to 1/2^polish_levels of
  // an edge and smaller gains (man at 9000 quads: 1 inverted without this;
  // 0: off). Not with `blend_with` (a group's pass).
  double polish = 0.05;
  int polish_levels = 12;
  // Last, a quad still inverted has each free corner in turn pulled half way
  // in towards its other three, the vertices round it searched again (a
  // sliver over a part narrower than itself: man at 6000 quads 1 -> 0
  // inverted; false: off). Not with `blend_with`.
  bool pull_in = true;
  int directions = 8;    // compass directions in the tangent plane
  int step_levels = 6;   // trial steps 1/2, 1/4, ... of the vertex's mean edge length
  // Sweep the far-apart places with poor quads side by side, one thread
  // each (the same result as in index order; false: always in index order).
  bool regions_in_parallel = true;
};

struct UntangleResult {
  int sweeps = 0;
  long moves = 0;             // accepted vertex moves
  int poor_before = 0;        // quads below the target (in the mesh or a blend) before
  int poor_after = 0;
  double worst_before = 1.0;  // smallest scaled Jacobian over the mesh and its blends
  double worst_after = 1.0;
  int turned_over_before = 0;  // quads facing against the surface (metrics.h, surface_facing)
  int turned_over_after = 0;
  int sweeps_side_by_side = 0;  // sweeps whose regions ran side by side (UntangleOptions::regions_in_parallel)
};

// Moves the vertices of `mesh` (those with fixed[v] != 0, #V, only as a last
// resort, within options.corner_slide of where they were) along
// `surface` so that the smallest scaled Jacobian of each poor quad rises. A
// move is kept only if it raises the smallest scaled Jacobian of the vertex's
// quads and does not invert more of them: the mesh's minimum never decreases
// and neither does the number of quads that are not inverted. Quads of `blend_with` (meshes
// of the same quads, in this mesh's frame) count through the half-way blend
// 0.5 (mesh + other) as well; a move may then not invert more of the mesh's
// own quads either. Connectivity is unchanged; deterministic.
UntangleResult untangle_quad_mesh(const SurfaceQuery& surface, QuadMesh& mesh, const std::vector<char>& fixed,
                                  const UntangleOptions& options = {},
                                  const std::vector<RowMatrix3d>& blend_with = {});

// The group version: `meshes` share their quads (compatible), `surfaces[i]`
// is model i's input surface. Each model in turn is untangled with its
// half-way blends with all the others, each shape brought onto
// meshes[reference] by its least-squares similarity (Umeyama 1991), and
// again, at most three rounds in all, while one of them ends with a quad
// inverted in it or a blend; those rounds work only on the quads still
// inverted (target 0), their drift bounded from where the vertices were
// before the first. A model left with a quad inverted in itself is then
// untangled on its own once more (target 0, its drift bounded from where its
// vertices are then), and one more such round follows with the blends.
// One result per model (the counts before and poor_after:
// the first round's; worst_after and turned_over_after: the last's; sweeps
// and moves summed).
std::vector<UntangleResult> untangle_compatible(const std::vector<const SurfaceQuery*>& surfaces,
                                                std::vector<QuadMesh*>& meshes, int reference,
                                                const std::vector<char>& fixed,
                                                const UntangleOptions& options = {});

}  // namespace polypipe
