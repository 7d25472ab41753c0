#include "polypipe/skeleton_json.h"

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "polypipe/errors.h"

namespace polypipe {

namespace {
using nlohmann::json;

Eigen::Vector3d parse_point(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3)
    throw SkeletonError(what + " must be an array of three numbers");
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    if (!j[k].is_number()) throw SkeletonError(what + " must be an array of three numbers");
    p[k] = j[k].get<double>();
  }
  return p;
}

Bone parse_bone(const json& j, size_t index) {
  const std::string where = "bone #" + std::to_string(index);
  if (!j.is_object()) throw SkeletonError(where + " is not an object");
  if (!j.contains("name") || !j["name"].is_string())
    throw SkeletonError(where + " has no string 'name'");
  Bone b;
  b.name = j["name"].get<std::string>();
  const std::string who = "bone '" + b.name + "'";
  for (const char* key : {"head", "tail"})
    if (!j.contains(key)) throw SkeletonError(who + " has no '" + key + "'", b.name);
  b.head = parse_point(j["head"], who + " 'head'");
  b.tail = parse_point(j["tail"], who + " 'tail'");
  if (j.contains("parent") && !j["parent"].is_null()) {
    if (!j["parent"].is_string()) throw SkeletonError(who + " 'parent' must be a string", b.name);
    b.parent = j["parent"].get<std::string>();
  }
  for (auto [key, flag] : {std::pair{"axis_head", &b.axis_head}, {"axis_tail", &b.axis_tail}}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_boolean())
      throw SkeletonError(who + " '" + key + "' must be true or false", b.name);
    *flag = j[key].get<bool>();
  }
  return b;
}
}  // namespace

SkeletonFile parse_skeleton_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // syntax errors and numbers beyond double (out_of_range)
    throw SkeletonError(std::string("skeleton JSON is not valid JSON: ") + e.what());
  }
  // Compared as JSON values, so a field of another type is a mismatch, not a type_error.
  if (!j.is_object() || !j.contains("format") || j["format"] != "polypipe-skeleton")
    throw SkeletonError("skeleton JSON must be an object with \"format\": \"polypipe-skeleton\"");
  if (!j.contains("version") || j["version"] != 1)
    throw SkeletonError("skeleton JSON version must be 1");
  if (!j.contains("bones") || !j["bones"].is_array())
    throw SkeletonError("skeleton JSON has no 'bones' array");
  SkeletonFile file;
  if (j.contains("model") && j["model"].is_string()) file.model = j["model"].get<std::string>();
  for (size_t i = 0; i < j["bones"].size(); ++i) file.bones.push_back(parse_bone(j["bones"][i], i));
  return file;
}

SkeletonFile read_skeleton_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SkeletonError("cannot read skeleton file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return parse_skeleton_json(buffer.str());
  } catch (const SkeletonError& e) {
    throw SkeletonError("'" + path + "': " + e.what(), e.bone());
  }
}

std::string skeleton_to_json(const SkeletonFile& skeleton) {
  json bones = json::array();
  for (const Bone& b : skeleton.bones) {
    json jb = {{"name", b.name},
               {"head", {b.head.x(), b.head.y(), b.head.z()}},
               {"tail", {b.tail.x(), b.tail.y(), b.tail.z()}}};
    if (!b.parent.empty()) jb["parent"] = b.parent;
    if (b.axis_head) jb["axis_head"] = true;
    if (b.axis_tail) jb["axis_tail"] = true;
    bones.push_back(jb);
  }
  json j = {{"format", "polypipe-skeleton"}, {"version", 1}, {"model", skeleton.model},
            {"bones", bones}};
  return j.dump(2);
}

}  // namespace polypipe
