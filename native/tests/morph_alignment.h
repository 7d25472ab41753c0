// Bringing one model's quads onto another's as the add-on's morph object
// does, for tests of a group's half-way blends.
#pragma once

#include <Eigen/Geometry>

#include "polypipe/mesh.h"

namespace polypipe::testing {

// V (#V by 3) under its least-squares similarity onto `target` (#V by 3, the
// same vertices; Umeyama 1991).
inline RowMatrix3d aligned_onto(const RowMatrix3d& V, const RowMatrix3d& target) {
  const Eigen::Matrix4d M = Eigen::umeyama(V.transpose(), target.transpose(), true);
  return RowMatrix3d((V * M.topLeftCorner<3, 3>().transpose()).rowwise() + M.topRightCorner<3, 1>().transpose());
}

}  // namespace polypipe::testing
