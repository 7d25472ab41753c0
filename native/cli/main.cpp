// polypipe: the command-line front end of the core, for pipelines outside
// Blender. Reads meshes and skeleton JSON files, writes OBJ files and a JSON
// report. Run `polypipe --help`.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command_line.h"
#include "polypipe/errors.h"
#include "polypipe/pipeline.h"
#include "polypipe/report.h"
#include "polypipe/skeleton_json.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kUsage = R"(usage:
  polypipe polypipe --mesh MESH --skeleton SKELETON.json [options]
  polypipe quad     --mesh MESH --skeleton SKELETON.json [options]
  polypipe group    --model MESH SKELETON.json --model MESH SKELETON.json ... [options]

polypipe  builds the poly-pipe (the quad base complex of Yao et al. 2009) of one
          model: OUT/<model>.polypipe.obj and OUT/report.json.
quad      also partitions, parameterizes and resamples the surface:
          OUT/<model>.quads.obj, OUT/<model>.polypipe.obj and OUT/report.json
          with the metrics of docs/metrics.md.
group     quadrangulates models with equal skeleton connectivity compatibly
          (identical faces): OUT/<model>.quads.obj per model and OUT/report.json.

MESH is OFF, OBJ or PLY; SKELETON.json follows docs/skeleton-json.md.

options:
  --out DIR                 output folder (default: .)
  --quads N                 wanted number of output quads (default 8000)
  --edge-length L           wanted quad edge length in mesh units (overrides --quads)
  --smoothing N             sweeps of cross-patch smoothing (default 20)
  --fairing N               sweeps of fairing the quads on the surface (default 10)
  --untangle N              sweeps of untangling inverted quads on the surface (default 20)
  --turn-back N             passes of turning back quads turned over on the surface (default 4, 0: off)
  --no-tips                 keep the quads off the tips their samples miss (tips.h)
  --no-adapt                group: sample once, from surface widths only (no second sampling where the quads miss, adapt.h)
  --adapt                   quad: sample a second time where the quads miss, as a group does (slower)
  --merge-tolerance F       joints closer than F x bounding-box diagonal merge (default 0.005)
  --hinge-corner-turn F     turn hinge box corners towards their side faces' arcs by F x the faces' mean turn (default 0)
  --reference NAME          group: model whose poly-pipe structure all use (default: the first)
  --polypipe-only           group: stop after the poly-pipes
  --no-metrics              skip the metrics (faster)
)";

struct Arguments {
  std::string command;
  std::vector<std::pair<std::string, std::string>> models;  // mesh, skeleton
  std::string reference;
  fs::path out = ".";
  bool polypipe_only = false;
  polypipe::QuadrangulateOptions options;
};

Arguments parse(int argc, char** argv) {
  Arguments a;
  if (argc < 2) throw std::invalid_argument("missing command");
  a.command = argv[1];
  if (a.command != "polypipe" && a.command != "quad" && a.command != "group")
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
    else if (arg == "--quads") a.options.resample.target_quads = polypipe::cli::number_of<int>(arg, value());
    else if (arg == "--edge-length") a.options.resample.target_edge_length = polypipe::cli::number_of<double>(arg, value());
    else if (arg == "--smoothing") a.options.parameterize.smoothing_iterations = polypipe::cli::number_of<int>(arg, value());
    else if (arg == "--fairing") a.options.fairing.iterations = polypipe::cli::number_of<int>(arg, value());
    else if (arg == "--untangle") a.options.untangle.iterations = polypipe::cli::number_of<int>(arg, value());
    else if (arg == "--turn-back") a.options.turn_back.passes = polypipe::cli::number_of<int>(arg, value());
    else if (arg == "--merge-tolerance") a.options.polypipe.merge_tolerance = polypipe::cli::number_of<double>(arg, value());
    else if (arg == "--hinge-corner-turn") a.options.polypipe.hinge.corner_turn_share = polypipe::cli::number_of<double>(arg, value());
    else if (arg == "--polypipe-only") a.polypipe_only = true;
    else if (arg == "--no-tips") a.options.tips.enabled = false;
    else if (arg == "--no-adapt") a.options.adapt.enabled = false;
    else if (arg == "--adapt") a.options.adapt.single_models = true;
    else if (arg == "--no-metrics") a.options.compute_metrics = false;
    else throw std::invalid_argument("unknown option '" + arg + "'");
  }
  if (a.command != "group") {
    if (mesh.empty() || skeleton.empty())
      throw std::invalid_argument(a.command + " needs --mesh and --skeleton");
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

int reference_index(const Arguments& a, const std::vector<polypipe::ModelInput>& models) {
  if (a.reference.empty()) return 0;
  for (size_t i = 0; i < models.size(); ++i)
    if (models[i].name == a.reference) return static_cast<int>(i);
  throw std::invalid_argument("no model named '" + a.reference + "'");
}

// Writes one OBJ, says where, and returns its path for the report.
fs::path write_mesh(const fs::path& dir, const std::string& name, const polypipe::QuadMesh& mesh) {
  const fs::path path = dir / name;
  polypipe::write_obj(path.string(), mesh);
  std::cout << "wrote " << fs::absolute(path).string() << " (" << mesh.Q.rows() << " quads)\n";
  return path;
}

json polypipe_entry(const polypipe::PolyPipeResult& r, const fs::path& out) {
  json j = json::parse(polypipe::polypipe_report_json(r));
  j["polypipe_obj"] = write_mesh(out, r.model + ".polypipe.obj", {r.polypipe.V, r.polypipe.Q});
  return j;
}

json quad_entry(const polypipe::QuadrangulationResult& r, const fs::path& out) {
  json j = json::parse(polypipe::quadrangulation_report_json(r));
  const std::string& model = r.polypipe.model;
  j["polypipe_obj"] =
      write_mesh(out, model + ".polypipe.obj", {r.polypipe.polypipe.V, r.polypipe.polypipe.Q});
  j["quads_obj"] = write_mesh(out, model + ".quads.obj", r.quads.mesh);
  return j;
}

int run(const Arguments& a) {
  std::vector<polypipe::ModelInput> models;
  for (const auto& [mesh, skeleton] : a.models) models.push_back(load_model(mesh, skeleton));
  const int reference = reference_index(a, models);
  int shown = -1;
  const polypipe::Progress progress([&shown](const std::string& stage, double f) {
    const int percent = static_cast<int>(100 * f);
    if (percent != shown) std::cerr << "\r" << stage << " " << percent << "%        " << std::flush;
    shown = percent;
    return true;
  });
  fs::create_directories(a.out);
  json report = {{"models", json::array()}};
  if (a.command == "group") report["reference"] = models[reference].name;
  if (a.command == "polypipe" || a.polypipe_only) {
    const auto results =
        a.command == "polypipe"
            ? std::vector<polypipe::PolyPipeResult>{polypipe::build_polypipe(
                  models[0], a.options.polypipe, progress)}
            : polypipe::build_compatible_polypipes(models, reference, a.options.polypipe, progress);
    std::cerr << "\n";
    for (const auto& r : results) report["models"].push_back(polypipe_entry(r, a.out));
  } else {
    const auto results =
        a.command == "quad"
            ? std::vector<polypipe::QuadrangulationResult>{polypipe::quadrangulate(
                  models[0], a.options, progress)}
            : polypipe::quadrangulate_compatible(models, reference, a.options, progress);
    std::cerr << "\n";
    for (const auto& r : results) report["models"].push_back(quad_entry(r, a.out));
  }
  const fs::path report_path = a.out / "report.json";
  std::ofstream(report_path) << report.dump(2) << "\n";
  std::cout << "wrote " << fs::absolute(report_path).string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return polypipe::cli::main_of(argc, argv, "polypipe", kUsage, parse, run);
}
