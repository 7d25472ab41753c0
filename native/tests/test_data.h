// Locating third-party test data (extracted by scripts/extract_test_data.sh).
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "polypipe/mesh.h"
#include "polypipe/polypipe.h"
#include "polypipe/skeleton_json.h"

namespace polypipe::testing {

inline std::string data_path(const std::string& relative) {
  return std::string(POLYPIPE_DATA_DIR) + "/" + relative;
}

// A CGAL data-set mesh; the test fails (not skips) when it is missing, since
// the test command extracts the data first.
inline TriMesh cgal_mesh(const std::string& name) {
  const std::string path = data_path("meshes/" + name + ".off");
  if (!std::filesystem::exists(path))
    ADD_FAILURE() << path << " is missing: run scripts/extract_test_data.sh";
  return read_mesh(path);
}

inline ModelInput fixture_model(const std::string& mesh, const std::string& skeleton_json) {
  ModelInput m;
  m.mesh = cgal_mesh(mesh);
  const SkeletonFile f = read_skeleton_json(data_path("skeletons/" + skeleton_json));
  m.name = f.model.empty() ? mesh : f.model;
  m.bones = f.bones;
  return m;
}

// A CGAL mesh, its skeleton fixture (relative to data/skeletons) and its genus,
// for parameterized tests.
struct ModelCase {
  std::string mesh;
  std::string skeleton;
  int genus;
};

inline void PrintTo(const ModelCase& c, std::ostream* os) { *os << c.mesh; }

inline std::string case_name(const ::testing::TestParamInfo<ModelCase>& info) {
  return info.param.mesh;
}

inline Bone bone(const std::string& name, const Eigen::Vector3d& head, const Eigen::Vector3d& tail) {
  Bone b;
  b.name = name;
  b.head = head;
  b.tail = tail;
  return b;
}

}  // namespace polypipe::testing
