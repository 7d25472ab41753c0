// Orthonormal frames along skeleton paths, propagated with minimal twist
// (the rotation-minimizing sweep used for pipes in Yao et al. 2009).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace polypipe {

// t is the tangent; (u, v, t) is right-handed.
struct Frame {
  Eigen::Vector3d t, u, v;
};

// A frame with tangent t whose u is the projection of `u_hint` (or of a world
// axis when the hint is parallel to t).
Frame make_frame(const Eigen::Vector3d& t, const Eigen::Vector3d& u_hint);

// Rotates `f` about f.t x t1 by the angle between f.t and t1.
Frame transport(const Frame& f, const Eigen::Vector3d& t1);

// Rotates a frame about its tangent by `angle` (radians, right-handed).
Frame rotate_about_tangent(const Frame& f, double angle);

// Signed angle about `axis` from a to b, both taken perpendicular to axis.
double signed_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& axis);

struct PipeFrames {
  std::vector<Frame> frames;  // one per node of the path
  // For a fixed end, or the closing of a loop: the end square's corner k is
  // the given end square's corner (k - end_shift) mod 4.
  int end_shift = 0;
  double twist = 0.0;  // total rotation (radians) distributed along the path
};

// Frames at the nodes of a path with unit `tangents` and cumulative
// `arc_length` (from 0), starting with `start_u`. With `end_u`, the residual
// rotation about the tangent needed to meet it (modulo quarter turns, the
// square's symmetry) is spread along the path in proportion to arc length,
// which blends the frames propagated from both ends. A `closed` path also
// spreads the mismatch of the frame carried once around the loop, whose
// closing segment has length `closing_length`. A `forced_shift` fixes the
// quarter turns instead of choosing the nearest (models of a compatible group
// must share the reference's, whatever their own twist).
struct PipeEnds {
  Eigen::Vector3d start_u;
  std::optional<Eigen::Vector3d> end_u;
  bool closed = false;
  double closing_length = 0.0;
  std::optional<int> forced_shift;
};
PipeFrames propagate_frames(const std::vector<Eigen::Vector3d>& tangents,
                            const std::vector<double>& arc_length, const PipeEnds& ends);

// Sum over consecutive frames of the rotation about the tangent beyond the
// minimal transport: zero for a rotation-minimizing sweep.
double frame_twist(const std::vector<Frame>& frames);

}  // namespace polypipe
