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
};

// Smallest corner-triangle determinant of the quads, in units of their
// reference rectangles (1 for the reference itself; <= 0 folded), over the
// corners a free vertex moves (a corner of three rim vertices is the rim's).
double smallest_corner_determinant(const PlanarQuads& p);

// Moves the free vertices of `p` towards the fold-free minimum of the
// barrier energy; true if every corner determinant they move is then
// positive.
bool untangle_in_plane(PlanarQuads& p, const PlanarUntangleOptions& options = {});

}  // namespace polypipe::detail
