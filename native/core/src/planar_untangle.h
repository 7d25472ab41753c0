// Untangling a small patch of quads laid flat in a plane: the free
// vertices move so that every corner triangle of every quad (a corner and
// its two edge neighbours) is counter-clockwise, the fixed ones (the patch's
// rim) stay. The energy is the regularized shape-and-area barrier of
// Garanzha, Kaporin, Kudryavtseva, Protais, Ray, Sokolov, "Foldover-free maps
// in 50 lines of code" (SIGGRAPH 2021): each corner's Jacobian against its
// quad's reference rectangle, det J replaced by the positive chi(det J, eps)
// and eps lowered round by round, so a folded start is allowed and the
// minimum is fold-free where the rim allows one. turn_back_quads (unturn.h)
// lays the quads round a pleat flat in their tangent plane with it.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

namespace polypipe::detail {

struct PlanarQuads {
  std::vector<Eigen::Vector2d> at;              // vertex positions
  std::vector<std::array<int, 4>> quads;        // corners, counter-clockwise when unfolded
  std::vector<std::array<double, 2>> sides;     // #quads  reference lengths of edges 0-1 / 2-3 and 1-2 / 3-0
  std::vector<char> fixed;                      // #at  kept where they are
};

struct PlanarUntangleOptions {
  int rounds = 40;            // eps-lowering rounds at most
  int iterations = 60;        // L-BFGS iterations per round at most
  double area_weight = 1.0;   // lambda: weight of the area term against the shape term
  // A layout still folded is given up from round 2 stall_window on once
  // its smallest corner determinant, rising stall_margin times as fast as
  // over the last stall_window rounds, would still be below 0 after the
  // last round (0: every round runs). Layouts that stay folded rise slowly
  // and steadily (camel at 10,000 quads: -0.33 -> -0.16 over 40 rounds);
  // the slowest one found fold-free at 8000 to 10,000 quads rose 0.005 a
  // round at round 10 (-0.10), then faster.
  int stall_window = 5;
  double stall_margin = 2.0;
};

// Whether the rim's turning number allows a fold-free layout. Where the
// quads form a disc (leaving out those with no free corner: nothing moves
// them, and none of their corners counts), a layout with every movable
// corner counter-clockwise makes each quad a simple polygon, its angles
// summing to 2 pi; adding them up over the disc (Euler's formula) gives the
// rim's turning, the sum of pi - angle at its vertices, as 2 pi times one
// plus the extra turns of the inner vertices and of the rim's angles: at
// least one turn. A rim folded back over itself that turns 0 or -1 times
// (camel at 10,000 quads: 26 of the 68 layouts tried) has no fold-free
// layout inside. True where nothing is known: the quads not a disc, a rim
// edge of no length.
bool rim_admits_fold_free(const PlanarQuads& p);

// Smallest corner-triangle determinant of the quads, in units of their
// reference rectangles (1 for the reference itself; <= 0 folded), over the
// corners a free vertex moves (a corner of three rim vertices is the rim's).
double smallest_corner_determinant(const PlanarQuads& p);

// Moves the free vertices of `p` towards the fold-free minimum of the
// barrier energy; true if every corner determinant they move is then
// positive. False at once where the rim admits no fold-free layout, and
// false early once the rounds stall (stall_window, stall_margin).
bool untangle_in_plane(PlanarQuads& p, const PlanarUntangleOptions& options = {});

}  // namespace polypipe::detail
