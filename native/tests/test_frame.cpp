#include <cmath>

#include <gtest/gtest.h>

#include "polypipe/frame.h"

namespace polypipe {
namespace {

// A bent, twisting path: a helix whose radius shrinks, so the tangent turns
// about changing axes.
void twisting_path(std::vector<Eigen::Vector3d>& tangents, std::vector<double>& length) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i <= 60; ++i) {
    const double s = i / 60.0 * 3 * M_PI;
    p.emplace_back((1.0 - 0.2 * s / M_PI) * std::cos(s), (1.0 - 0.2 * s / M_PI) * std::sin(s),
                   0.6 * s);
  }
  tangents.clear();
  length.assign(1, 0.0);
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d a = p[i > 0 ? i - 1 : i], b = p[i + 1 < p.size() ? i + 1 : i];
    tangents.push_back((b - a).normalized());
    if (i > 0) length.push_back(length.back() + (p[i] - p[i - 1]).norm());
  }
}

TEST(Frame, PropagationTwistsFarLessThanAFixedUpVector) {
  std::vector<Eigen::Vector3d> t;
  std::vector<double> len;
  twisting_path(t, len);
  PipeEnds ends;
  ends.start_u = Eigen::Vector3d::UnitX();
  const PipeFrames ours = propagate_frames(t, len, ends);
  std::vector<Frame> naive;
  for (const auto& tangent : t) naive.push_back(make_frame(tangent, Eigen::Vector3d::UnitX()));
  const double ours_twist = frame_twist(ours.frames), naive_twist = frame_twist(naive);
  EXPECT_LT(ours_twist, 1e-9);
  EXPECT_GT(naive_twist, 3.0);  // radians: the fixed up vector spins about the helix
  for (const Frame& f : ours.frames) {
    EXPECT_NEAR(f.u.dot(f.t), 0.0, 1e-12);
    EXPECT_NEAR(f.u.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.u.cross(f.v).dot(f.t), 1.0, 1e-12);
  }
}

TEST(Frame, BothEndsFixedBlendsTwistByDistance) {
  std::vector<Eigen::Vector3d> t;
  std::vector<double> len;
  twisting_path(t, len);
  PipeEnds free_ends;
  free_ends.start_u = Eigen::Vector3d::UnitX();
  const PipeFrames carried = propagate_frames(t, len, free_ends);
  // Ask for the end frame turned by 30 degrees + one quarter turn.
  const Frame end = rotate_about_tangent(carried.frames.back(), M_PI / 6 + M_PI / 2);
  PipeEnds ends = free_ends;
  ends.end_u = end.u;
  const PipeFrames fixed = propagate_frames(t, len, ends);
  EXPECT_EQ(fixed.end_shift, 1);
  EXPECT_NEAR(fixed.twist, M_PI / 6, 1e-9);
  // The residual is spread in proportion to distance from the start.
  for (size_t i = 0; i < t.size(); ++i) {
    const double angle = signed_angle(carried.frames[i].u, fixed.frames[i].u, t[i]);
    EXPECT_NEAR(angle, M_PI / 6 * len[i] / len.back(), 1e-9);
  }
  // A forced shift of 0 keeps the whole 120 degrees as twist.
  ends.forced_shift = 0;
  EXPECT_NEAR(propagate_frames(t, len, ends).twist, M_PI / 6 + M_PI / 2, 1e-9);
}

TEST(Frame, ClosedLoopSpreadsHolonomy) {
  // A closed, non-planar loop: frame carried once around comes back turned.
  std::vector<Eigen::Vector3d> p, t;
  std::vector<double> len = {0.0};
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    const double s = 2 * M_PI * i / n;
    p.emplace_back(std::cos(s), std::sin(s), 0.5 * std::sin(2 * s));
  }
  for (int i = 0; i < n; ++i) {
    t.push_back((p[(i + 1) % n] - p[(i + n - 1) % n]).normalized());
    if (i > 0) len.push_back(len.back() + (p[i] - p[i - 1]).norm());
  }
  PipeEnds ends;
  ends.start_u = Eigen::Vector3d::UnitZ();
  ends.closed = true;
  ends.closing_length = (p[0] - p[n - 1]).norm();
  const PipeFrames f = propagate_frames(t, len, ends);
  // Carrying the last frame to the start must meet the first one up to the
  // recorded quarter turns.
  const Frame around = transport(f.frames.back(), t[0]);
  const double step = f.twist * ends.closing_length / (len.back() + ends.closing_length);
  const double mismatch = signed_angle(rotate_about_tangent(around, step).u, f.frames[0].u, t[0]);
  EXPECT_NEAR(std::remainder(mismatch - f.end_shift * M_PI / 2, 2 * M_PI), 0.0, 1e-9);
  EXPECT_LE(std::abs(f.twist), M_PI / 4 + 1e-12);
}

}  // namespace
}  // namespace polypipe
