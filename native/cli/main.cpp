// polypipe: the command-line front end of the core, for pipelines outside
// Blender. Reads meshes and skeleton JSON files, writes OBJ files and a JSON
// report. Run `polypipe --help`.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polypipe/errors.h"
#include "polypipe/polypipe.h"
#include "polypipe/skeleton_json.h"
#include "polypipe/topology.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kUsage = R"(usage:
  polypipe polypipe --mesh MESH --skeleton SKELETON.json [options]
  polypipe group --model MESH SKELETON.json --model MESH SKELETON.json ... [--reference NAME] [options]

Builds the poly-pipe (the quad base complex of Yao et al. 2009) of one model,
or of a group of models with identical connectivity, and writes
OUT/<model>.polypipe.obj and OUT/report.json.

options:
  --out DIR                 output folder (default: .)
  --merge-tolerance F       joints closer than F x bounding-box diagonal merge (default 0.005)
  --reference NAME          group: model whose hinge structure all use (default: the first)
)";

struct Arguments {
  std::string command;
  std::vector<std::pair<std::string, std::string>> models;  // mesh, skeleton
  std::string reference;
  fs::path out = ".";
  polypipe::PolyPipeOptions options;
};

Arguments parse(int argc, char** argv) {
  Arguments a;
  if (argc < 2) throw std::invalid_argument("missing command");
  a.command = argv[1];
  if (a.command != "polypipe" && a.command != "group")
    throw std::invalid_argument("unknown command '" + a.command + "'");
  std::string mesh, skeleton;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--mesh") mesh = value();
    else if (arg == "--skeleton") skeleton = value();
    else if (arg == "--model") {
      const std::string m = value();
      a.models.emplace_back(m, value());
    } else if (arg == "--reference") a.reference = value();
    else if (arg == "--out") a.out = value();
    else if (arg == "--merge-tolerance") a.options.merge_tolerance = std::stod(value());
    else throw std::invalid_argument("unknown option '" + arg + "'");
  }
  if (a.command == "polypipe") {
    if (mesh.empty() || skeleton.empty())
      throw std::invalid_argument("polypipe needs --mesh and --skeleton");
    a.models = {{mesh, skeleton}};
  }
  if (a.models.empty()) throw std::invalid_argument("group needs at least one --model");
  return a;
}

polypipe::ModelInput load_model(const std::string& mesh_path, const std::string& skeleton_path) {
  polypipe::ModelInput m;
  const polypipe::SkeletonFile skeleton = polypipe::read_skeleton_json(skeleton_path);
  m.name = skeleton.model.empty() ? fs::path(mesh_path).stem().string() : skeleton.model;
  m.mesh = polypipe::read_mesh(mesh_path);
  m.bones = skeleton.bones;
  return m;
}

json report_of(const polypipe::PolyPipeResult& r, const fs::path& obj) {
  const auto& p = r.polypipe;
  const auto t = polypipe::analyze_topology(p.Q, static_cast<int>(p.V.rows()));
  int hinges = 0;
  for (const auto& part : p.parts) hinges += part.kind == polypipe::PolyPipePart::Kind::Hinge;
  return {{"model", r.model},
          {"polypipe_obj", obj.string()},
          {"mesh_genus", r.genus},
          {"skeleton", {{"bones", r.skeleton.bones.size()},
                        {"nodes", r.skeleton.nodes.size()},
                        {"arcs", r.skeleton.arcs.size()},
                        {"rings", r.skeleton.rings}}},
          {"polypipe", {{"vertices", p.V.rows()},
                        {"quads", p.Q.rows()},
                        {"edges", t.num_edges},
                        {"euler", t.euler},
                        {"genus", t.genus()},
                        {"closed", t.closed()},
                        {"manifold", t.manifold()},
                        {"hinges", hinges},
                        {"pipes", static_cast<int>(p.parts.size()) - hinges}}},
          {"timings_seconds", r.timings}};
}

int run(const Arguments& a) {
  std::vector<polypipe::ModelInput> models;
  for (const auto& [mesh, skeleton] : a.models) models.push_back(load_model(mesh, skeleton));
  int reference = 0;
  if (!a.reference.empty()) {
    reference = -1;
    for (size_t i = 0; i < models.size(); ++i)
      if (models[i].name == a.reference) reference = static_cast<int>(i);
    if (reference < 0) throw std::invalid_argument("no model named '" + a.reference + "'");
  }
  const polypipe::Progress progress([](const std::string& stage, double f) {
    std::cerr << "\r" << stage << " " << static_cast<int>(100 * f) << "%   " << std::flush;
    return true;
  });
  const std::vector<polypipe::PolyPipeResult> results =
      a.command == "polypipe"
          ? std::vector<polypipe::PolyPipeResult>{polypipe::build_polypipe(models[0], a.options,
                                                                           progress)}
          : polypipe::build_compatible_polypipes(models, reference, a.options, progress);
  std::cerr << "\n";
  fs::create_directories(a.out);
  json report = {{"models", json::array()}};
  if (a.command == "group") report["reference"] = models[reference].name;
  for (const auto& r : results) {
    const fs::path obj = a.out / (r.model + ".polypipe.obj");
    polypipe::write_obj(obj.string(), {r.polypipe.V, r.polypipe.Q});
    report["models"].push_back(report_of(r, obj));
    std::cout << "wrote " << obj.string() << " (" << r.polypipe.Q.rows() << " quads)\n";
  }
  const fs::path report_path = a.out / "report.json";
  std::ofstream(report_path) << report.dump(2) << "\n";
  std::cout << "wrote " << report_path.string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << kUsage;
    return 0;
  }
  try {
    return run(parse(argc, argv));
  } catch (const std::invalid_argument& e) {
    std::cerr << "polypipe: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const polypipe::Error& e) {
    std::cerr << "\npolypipe: error: " << e.what() << "\n";
    return 1;
  }
}
