// polypipe_bench: wall time of the whole pipeline per stage on the CGAL
// models with skeleton fixtures (issue #3: a 40,000-vertex model to 10,000
// quads in under a second). Not a test: it asserts nothing, it measures.
// Run `polypipe_bench --help`, or `cmake --build BUILD --target bench`.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command_line.h"
#include "polypipe/errors.h"
#include "polypipe/pipeline.h"
#include "polypipe/skeleton_json.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage = R"(usage: polypipe_bench [options] [MODEL ...]

Runs read -> pipeline -> OBJ write on each MODEL (default: armadillo man bunny00
camel eight refined_elephant; a model without data/meshes/MODEL.off or
data/skeletons/MODEL.json is listed as skipped) at each quad count, REPEATS
times, and prints the median wall time of every stage as a Markdown table.

options:
  --quads N[,N...]   wanted output quads (default 2000,10000)
  --repeats N        runs per model and quad count (default 3)
  --data DIR         folder with meshes/ and skeletons/ (default: the source tree's data/)
  --out FILE         also write the table to FILE (e.g. docs/benchmarks.md)
  --metrics          also compute the metrics (timed as stage "metrics", not in the total)
)";

struct Arguments {
  std::vector<std::string> models = {"armadillo", "man", "bunny00", "camel", "eight",
                                     "refined_elephant"};
  std::vector<int> quads = {2000, 10000};
  int repeats = 3;
  fs::path data = POLYPIPE_DATA_DIR;
  fs::path out;
  bool metrics = false;
  std::string command_line;
};

std::vector<int> parse_counts(const std::string& list) {
  std::vector<int> counts;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');)
    counts.push_back(polypipe::cli::number_of<int>("--quads", item));
  if (counts.empty()) throw std::invalid_argument("--quads needs at least one count");
  return counts;
}

Arguments parse(int argc, char** argv) {
  Arguments a;
  a.command_line = "polypipe_bench";
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    a.command_line += " " + arg;
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      a.command_line += " " + std::string(argv[i + 1]);
      return argv[++i];
    };
    if (arg == "--quads") a.quads = parse_counts(value());
    else if (arg == "--repeats") a.repeats = std::max(1, polypipe::cli::number_of<int>(arg, value()));
    else if (arg == "--data") a.data = value();
    else if (arg == "--out") a.out = value();
    else if (arg == "--metrics") a.metrics = true;
    else if (arg.rfind("--", 0) == 0) throw std::invalid_argument("unknown option '" + arg + "'");
    else models.push_back(arg);
  }
  if (!models.empty()) a.models = models;
  return a;
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// One run: seconds per stage, the pipeline's own stages plus reading the
// input ("read") and writing the quads ("write").
struct Run {
  std::map<std::string, double> stages;
  double total = 0;  // wall time of everything but the metrics
  // CPU seconds of the process over the run, all threads (with the metrics
  // when they are on): on a loaded machine this moves less than wall time.
  double cpu = 0;
  long vertices_in = 0, quads_out = 0;
};

Run run_once(const fs::path& mesh, const fs::path& skeleton, int quads, bool metrics,
             const fs::path& work) {
  Run run;
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  polypipe::ModelInput model;
  model.mesh = polypipe::read_mesh(mesh.string());
  model.bones = polypipe::read_skeleton_json(skeleton.string()).bones;
  model.name = mesh.stem().string();
  run.stages["read"] = seconds_since(start);
  polypipe::QuadrangulateOptions options;
  options.resample.target_quads = quads;
  options.compute_metrics = metrics;
  const polypipe::QuadrangulationResult r = polypipe::quadrangulate(model, options);
  for (const auto& [stage, seconds] : r.timings) run.stages[stage] = seconds;
  const auto write_start = Clock::now();
  polypipe::write_obj((work / (model.name + ".quads.obj")).string(), r.quads.mesh);
  run.stages["write"] = seconds_since(write_start);
  run.total = seconds_since(start) - (metrics ? run.stages["metrics"] : 0.0);
  run.cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  run.vertices_in = static_cast<long>(model.mesh.V.rows());
  run.quads_out = static_cast<long>(r.quads.mesh.Q.rows());
  return run;
}

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : (x[n / 2 - 1] + x[n / 2]) / 2;
}

// Pipeline order; stages the core reports that are not listed here follow
// alphabetically, so a new timer shows up without touching this program.
const std::vector<std::string> kStageOrder = {
    "read",      "validate",     "skeleton", "surface_index", "polypipe", "projection",
    "partition", "parameterize", "relax",    "resample",      "fair",     "write",
    "metrics"};

struct Row {
  std::string model;
  int target = 0;
  std::vector<Run> runs;
};

std::vector<std::string> stage_columns(const std::vector<Row>& rows) {
  std::vector<std::string> seen;
  for (const Row& row : rows)
    for (const Run& run : row.runs)
      for (const auto& [stage, seconds] : run.stages)
        if (std::find(seen.begin(), seen.end(), stage) == seen.end()) seen.push_back(stage);
  std::vector<std::string> columns;
  for (const std::string& s : kStageOrder)
    if (std::find(seen.begin(), seen.end(), s) != seen.end()) columns.push_back(s);
  std::sort(seen.begin(), seen.end());
  for (const std::string& s : seen)
    if (std::find(kStageOrder.begin(), kStageOrder.end(), s) == kStageOrder.end())
      columns.push_back(s);
  return columns;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  if (!(in >> one >> five >> fifteen)) return "unknown";
  return one + " " + five + " " + fifteen;
}

std::string today() {
  const std::time_t now = std::time(nullptr);
  std::ostringstream s;
  s << std::put_time(std::localtime(&now), "%Y-%m-%d %H:%M");
  return s.str();
}

std::string table(const Arguments& a, const std::vector<Row>& rows,
                  const std::vector<std::string>& skipped, const std::string& load_before) {
  const std::vector<std::string> columns = stage_columns(rows);
  std::ostringstream md;
  md << std::fixed;
  md << "# Pipeline benchmarks\n\n"
     << "Produced by `" << a.command_line << "` (" << today() << ", build type "
     << POLYPIPE_BUILD_TYPE << ", " << std::thread::hardware_concurrency()
     << " hardware threads, load average " << load_before << " before and " << load_average()
     << " after). Median wall seconds over " << a.repeats
     << " runs per row, all in one process (so the thread pool and the allocator are warm after the first: "
        "a fresh `polypipe quad` process, which restarts itself with huge pages, takes about 0.05-0.1 s more); `total` is reading the mesh and skeleton "
        "through writing the quad OBJ";
  if (a.metrics) md << ", without the metrics";
  md << "; `cpu` is the CPU seconds of all threads over the same run";
  if (a.metrics) md << " (with the metrics)";
  md << ". The machine is shared: compare rows of one table, not tables of different days. "
        "What each stage covers: [quadrangulation.md](quadrangulation.md#speed). Inside Blender, side by "
        "side with QuadriFlow, with peak memory and scaling to a million triangles: "
        "[benchmarks-quadriflow.md](benchmarks-quadriflow.md) (`scripts/bench.sh`).\n\n";
  md << "| model | vertices in | target quads | quads out |";
  for (const auto& c : columns) md << " " << c << " |";
  md << " total | cpu |\n|---|---|---|---|";
  for (size_t i = 0; i <= columns.size() + 1; ++i) md << "---|";
  md << "\n";
  for (const Row& row : rows) {
    md << "| " << row.model << " | " << row.runs[0].vertices_in << " | " << row.target << " | "
       << row.runs[0].quads_out << " |";
    for (const auto& c : columns) {
      std::vector<double> values;
      for (const Run& run : row.runs)
        if (run.stages.count(c)) values.push_back(run.stages.at(c));
      if (values.empty()) md << " |";
      else md << " " << std::setprecision(3) << median(values) << " |";
    }
    std::vector<double> totals, cpu;
    for (const Run& run : row.runs) {
      totals.push_back(run.total);
      cpu.push_back(run.cpu);
    }
    md << " " << std::setprecision(3) << median(totals) << " | " << median(cpu) << " |\n";
  }
  if (!skipped.empty()) {
    md << "\nSkipped:\n\n";
    for (const auto& s : skipped) md << "- " << s << "\n";
  }
  return md.str();
}

void write_table(const fs::path& path, const std::string& md) {
  std::ofstream out(path);
  out << md;
  if (!out) throw polypipe::Error("cannot write '" + path.string() + "'");
}

int run(const Arguments& a) {
  const std::string load_before = load_average();
  const fs::path work = fs::temp_directory_path() / "polypipe_bench";
  fs::create_directories(work);
  std::vector<Row> rows;
  std::vector<std::string> skipped;
  for (const std::string& model : a.models) {
    const fs::path mesh = a.data / "meshes" / (model + ".off");
    const fs::path skeleton = a.data / "skeletons" / (model + ".json");
    if (!fs::exists(mesh) || !fs::exists(skeleton)) {
      skipped.push_back(model + ": no " + (fs::exists(mesh) ? skeleton : mesh).string());
      continue;
    }
    for (int quads : a.quads) {
      Row row{model, quads, {}};
      try {
        for (int k = 0; k < a.repeats; ++k) {
          row.runs.push_back(run_once(mesh, skeleton, quads, a.metrics, work));
          std::cerr << model << " " << quads << " quads, run " << k + 1 << ": "
                    << row.runs.back().total << " s\n";
        }
        rows.push_back(std::move(row));
      } catch (const polypipe::Error& e) {
        skipped.push_back(model + " at " + std::to_string(quads) + " quads: " + e.what());
      }
      // Rows so far, so a long run that is stopped still leaves its table.
      if (!a.out.empty()) write_table(a.out, table(a, rows, skipped, load_before));
    }
  }
  const std::string md = table(a, rows, skipped, load_before);
  std::cout << md;
  if (!a.out.empty()) {
    write_table(a.out, md);
    std::cerr << "wrote " << fs::absolute(a.out).string() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return polypipe::cli::main_of(argc, argv, "polypipe_bench", kUsage, parse, run);
}
