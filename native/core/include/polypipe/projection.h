// Placing poly-pipe vertices on the model surface: radial projection from a
// skeleton point, and the checks that make it well defined.
#pragma once

#include <string>

#include "polypipe/hinge.h"
#include "polypipe/skeleton.h"
#include "polypipe/surface.h"

namespace polypipe {

// The first surface point on the ray from `ray.center` along `ray.direction`.
// Throws SkeletonError (naming `bone`) if the ray meets no surface, which
// happens only when the centre is outside the mesh.
SurfacePoint project_radially(const SurfaceQuery& surface, const ProjectionRay& ray,
                              const std::string& bone);

// Throws SkeletonError naming the first bone with a joint or a point along it
// outside the mesh.
void check_skeleton_inside(const Skeleton& skeleton, const SurfaceQuery& surface,
                           const std::string& model);

}  // namespace polypipe
