#include "polypipe/projection.h"

#include "polypipe/errors.h"

namespace polypipe {

SurfacePoint project_radially(const SurfaceQuery& surface, const ProjectionRay& ray,
                              const std::string& bone) {
  const auto hit = surface.first_hit(ray.center, ray.direction);
  if (!hit)
    throw SkeletonError("no surface around bone '" + bone +
                            "' in one direction: is it inside the mesh?",
                        bone);
  return *hit;
}

void check_skeleton_inside(const Skeleton& skeleton, const SurfaceQuery& surface,
                           const std::string& model) {
  // Joints and points along each bone; a bone poking through a thin limb is
  // caught unless it re-enters within one sample spacing.
  constexpr int kSamples = 16;
  for (const Bone& bone : skeleton.bones)
    for (int k = 0; k <= kSamples; ++k) {
      const double t = static_cast<double>(k) / kSamples;
      if (!surface.inside((1 - t) * bone.head + t * bone.tail)) {
        const std::string where = k == 0 ? "its head" : k == kSamples ? "its tail" : "part of it";
        throw SkeletonError("bone '" + bone.name + "' is outside mesh '" + model + "' (" +
                                where + " lies outside the surface)",
                            bone.name);
      }
    }
}

}  // namespace polypipe
