// Reading and writing skeletons as JSON (schema: docs/skeleton-json.md).
#pragma once

#include <string>
#include <vector>

#include "polypipe/skeleton.h"

namespace polypipe {

struct SkeletonFile {
  std::string model;
  std::vector<Bone> bones;
};

// Throws SkeletonError with the offending field named.
SkeletonFile parse_skeleton_json(const std::string& text);
SkeletonFile read_skeleton_json(const std::string& path);
std::string skeleton_to_json(const SkeletonFile& skeleton);

}  // namespace polypipe
