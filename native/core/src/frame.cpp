#include "polypipe/frame.h"

#include <cmath>

#include <Eigen/Geometry>

namespace polypipe {

Frame make_frame(const Eigen::Vector3d& t, const Eigen::Vector3d& u_hint) {
  Eigen::Vector3d u = u_hint - u_hint.dot(t) * t;
  if (u.norm() < 1e-6 * std::max(1.0, u_hint.norm())) {
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    Eigen::Index k;
    t.cwiseAbs().minCoeff(&k);
    axis[k] = 1.0;
    u = axis - axis.dot(t) * t;
  }
  u.normalize();
  return {t, u, t.cross(u)};
}

Frame transport(const Frame& f, const Eigen::Vector3d& t1) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(f.t, t1);
  // FromTwoVectors picks an arbitrary axis for opposite vectors; the frame is
  // then still valid, only the twist there is arbitrary.
  return make_frame(t1, q * f.u);
}

Frame rotate_about_tangent(const Frame& f, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {f.t, c * f.u + s * f.v, -s * f.u + c * f.v};
}

double signed_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& axis) {
  const Eigen::Vector3d n = axis.normalized();
  const Eigen::Vector3d pa = a - a.dot(n) * n, pb = b - b.dot(n) * n;
  return std::atan2(n.dot(pa.cross(pb)), pa.dot(pb));
}

namespace {
// The residual of `angle` after removing whole quarter turns, and their count.
std::pair<double, int> split_quarter_turns(double angle) {
  const int quarters = static_cast<int>(std::lround(angle / (M_PI / 2)));
  return {angle - quarters * (M_PI / 2), ((quarters % 4) + 4) % 4};
}
}  // namespace

PipeFrames propagate_frames(const std::vector<Eigen::Vector3d>& tangents,
                            const std::vector<double>& arc_length, const PipeEnds& ends) {
  PipeFrames result;
  const size_t n = tangents.size();
  result.frames.reserve(n);
  result.frames.push_back(make_frame(tangents[0], ends.start_u));
  for (size_t i = 1; i < n; ++i) result.frames.push_back(transport(result.frames.back(), tangents[i]));

  double mismatch = 0.0, total = arc_length.back();
  if (ends.end_u) {
    mismatch = signed_angle(result.frames.back().u, *ends.end_u, tangents.back());
  } else if (ends.closed) {
    const Frame around = transport(result.frames.back(), tangents[0]);
    mismatch = signed_angle(around.u, result.frames[0].u, tangents[0]);
    total += ends.closing_length;
  } else {
    return result;
  }
  auto [residual, quarters] = split_quarter_turns(mismatch);
  if (ends.forced_shift) {
    quarters = ((*ends.forced_shift % 4) + 4) % 4;
    // The residual is what remains after the forced quarter turns, wrapped
    // into (-pi, pi].
    residual = std::remainder(mismatch - quarters * (M_PI / 2), 2 * M_PI);
  }
  result.end_shift = quarters;
  result.twist = residual;
  if (total <= 0) return result;
  for (size_t i = 0; i < n; ++i)
    result.frames[i] = rotate_about_tangent(result.frames[i], residual * arc_length[i] / total);
  return result;
}

double frame_twist(const std::vector<Frame>& frames) {
  double twist = 0.0;
  for (size_t i = 1; i < frames.size(); ++i) {
    const Frame carried = transport(frames[i - 1], frames[i].t);
    twist += std::abs(signed_angle(carried.u, frames[i].u, frames[i].t));
  }
  return twist;
}

}  // namespace polypipe
