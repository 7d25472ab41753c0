// One fuzz input through the native entry points: read a mesh (OFF text),
// validate it, read a skeleton (JSON), build it and, when both are usable and
// small, run the whole pipeline at a tiny output size. Shared by the
// libFuzzer harness (fuzz_pipeline.cpp) and the GoogleTest that replays the
// regression corpus (native/tests/test_fuzz_regressions.cpp).
//
// Input layout: OFF text, then a line "=====", then skeleton JSON. Without
// that line the whole input is the mesh and the skeleton is one bone along
// the longest side of the mesh's bounding box, through its centre.
//
// Bad input must end in a polypipe::Error (MeshError, SkeletonError, ...);
// anything else - another exception, a sanitizer report, a hang - is a bug.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "polypipe/errors.h"
#include "polypipe/mesh.h"
#include "polypipe/pipeline.h"
#include "polypipe/skeleton_json.h"

namespace polypipe::fuzz {

inline constexpr const char* kSeparator = "\n=====\n";

// Inputs larger than these only go as far as validation, to keep a run fast.
inline constexpr Eigen::Index kMaxPipelineFaces = 2000;
inline constexpr size_t kMaxPipelineBones = 24;

inline std::vector<Bone> axis_bone(const TriMesh& mesh) {
  const Eigen::Vector3d lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
  Eigen::Index axis;
  (hi - lo).maxCoeff(&axis);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  half[axis] = 0.25 * (hi - lo)[axis];
  Bone b;
  b.name = "axis";
  b.head = centre - half;
  b.tail = centre + half;
  return {b};
}

inline void run_input(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t split = input.find(kSeparator);
  try {
    ModelInput model;
    model.name = "fuzz";
    model.mesh = parse_off(input.substr(0, split), "fuzz.off");
    const bool mesh_ok = [&] {
      try {
        validate_input_mesh(model.mesh, model.name);
        return true;
      } catch (const MeshError&) {
        return false;
      }
    }();
    model.bones = split == std::string::npos
                      ? axis_bone(model.mesh)
                      : parse_skeleton_json(input.substr(split + std::string(kSeparator).size())).bones;
    if (!mesh_ok || model.mesh.F.rows() > kMaxPipelineFaces ||
        model.bones.size() > kMaxPipelineBones)
      return;
    QuadrangulateOptions options;
    options.resample.target_quads = 48;
    options.parameterize.stretch_iterations = 1;
    options.parameterize.smoothing_iterations = 2;
    options.compute_metrics = false;
    quadrangulate(model, options);
  } catch (const Error&) {
    // a refusal with a message: the expected outcome for bad input
  }
}

}  // namespace polypipe::fuzz
