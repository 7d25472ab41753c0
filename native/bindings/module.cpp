// Thin pybind11 bindings of the PolyPipe core. Validation of Python-side
// arguments lives in the add-on's facade (addon/engine.py); here only the
// conversions and the mapping of core errors to Python exceptions.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "polypipe/errors.h"
#include "polypipe/job_arena.h"
#include "polypipe/mesh.h"
#include "polypipe/metrics.h"
#include "polypipe/pipeline.h"
#include "polypipe/polypipe.h"
#include "polypipe/report.h"
#include "polypipe/skeleton_json.h"
#include "polypipe/surface.h"
#include "polypipe/topology.h"

namespace py = pybind11;
using namespace polypipe;  // bindings file only, not a header

namespace {

Bone bone_from_dict(const py::dict& d) {
  Bone b;
  b.name = py::cast<std::string>(d["name"]);
  b.head = py::cast<Eigen::Vector3d>(d["head"]);
  b.tail = py::cast<Eigen::Vector3d>(d["tail"]);
  if (d.contains("parent") && !d["parent"].is_none()) b.parent = py::cast<std::string>(d["parent"]);
  if (d.contains("axis_head")) b.axis_head = py::cast<bool>(d["axis_head"]);
  if (d.contains("axis_tail")) b.axis_tail = py::cast<bool>(d["axis_tail"]);
  return b;
}

py::dict bone_to_dict(const Bone& b) {
  py::dict d;
  d["name"] = b.name;
  d["head"] = py::make_tuple(b.head.x(), b.head.y(), b.head.z());
  d["tail"] = py::make_tuple(b.tail.x(), b.tail.y(), b.tail.z());
  d["parent"] = b.parent;
  d["axis_head"] = b.axis_head;
  d["axis_tail"] = b.axis_tail;
  return d;
}

std::vector<Bone> bones_from_list(const py::list& bones) {
  std::vector<Bone> out;
  for (const auto& b : bones) out.push_back(bone_from_dict(py::cast<py::dict>(b)));
  return out;
}

// Unknown keys are an error so that a typo does not silently use a default.
QuadrangulateOptions options_from_dict(const py::dict& d) {
  QuadrangulateOptions o;
  for (const auto& [key, value] : d) {
    const std::string k = py::cast<std::string>(key);
    if (k == "merge_tolerance") o.polypipe.merge_tolerance = py::cast<double>(value);
    else if (k == "hinge_box_aspect") o.polypipe.hinge.box_aspect = py::cast<double>(value);
    else if (k == "min_h") o.polypipe.hinge.min_h = py::cast<double>(value);
    else if (k == "max_h") o.polypipe.hinge.max_h = py::cast<double>(value);
    else if (k == "max_subdivision_depth") o.polypipe.hinge.max_depth = py::cast<int>(value);
    else if (k == "hinge_corner_turn") o.polypipe.hinge.corner_turn_share = py::cast<double>(value);
    else if (k == "guide_weight") o.partition.guide_weight = py::cast<double>(value);
    else if (k == "smoothing_iterations") o.parameterize.smoothing_iterations = py::cast<int>(value);
    else if (k == "fairing_iterations") o.fairing.iterations = py::cast<int>(value);
    else if (k == "untangle_iterations") o.untangle.iterations = py::cast<int>(value);
    else if (k == "reach_tips") o.tips.enabled = py::cast<bool>(value);
    else if (k == "adapt_counts") o.adapt.enabled = py::cast<bool>(value);
    else if (k == "target_quads") o.resample.target_quads = py::cast<int>(value);
    else if (k == "target_edge_length") o.resample.target_edge_length = py::cast<double>(value);
    else if (k == "compute_metrics") o.compute_metrics = py::cast<bool>(value);
    else if (k == "distance_samples") o.distance.samples = py::cast<int>(value);
    else if (k == "job_arena") continue;  // the bindings' own (job_arena_from)
    else throw py::value_error("unknown option '" + k + "'");
  }
  return o;
}

// Where the job's memory comes from (job_arena.h); not a core option.
JobArenaOptions job_arena_from(const py::dict& d) {
  JobArenaOptions o;
  if (d.contains("job_arena")) o.enabled = py::cast<bool>(d["job_arena"]);
  return o;
}

// {poly-pipe vertex index: (x, y, z)} as the artist placed them (feature alignment).
std::map<int, Eigen::Vector3d> placed_from(const py::object& placed) {
  std::map<int, Eigen::Vector3d> out;
  if (placed.is_none()) return out;
  for (const auto& [index, position] : py::cast<py::dict>(placed))
    out[py::cast<int>(index)] = py::cast<Eigen::Vector3d>(position);
  return out;
}

ModelInput model_input(const RowMatrix3d& V, const RowMatrix3i& F, const py::list& bones,
                       const std::string& name, const py::object& placed = py::none()) {
  ModelInput m;
  m.name = name;
  m.mesh.V = V;
  m.mesh.F = F;
  m.bones = bones_from_list(bones);
  m.placed_vertices = placed_from(placed);
  return m;
}

// Progress callbacks run Python code: take the GIL only for the call.
std::vector<ModelInput> model_inputs(const py::list& models) {
  std::vector<ModelInput> inputs;
  for (const auto& item : models) {
    const py::dict d = py::cast<py::dict>(item);
    inputs.push_back(model_input(py::cast<RowMatrix3d>(d["vertices"]),
                                 py::cast<RowMatrix3i>(d["triangles"]),
                                 py::cast<py::list>(d["bones"]), py::cast<std::string>(d["name"]),
                                 d.contains("placed_vertices") ? py::object(d["placed_vertices"])
                                                               : py::object(py::none())));
  }
  return inputs;
}

// The Python object sits behind a shared_ptr so that copying the callback
// while the GIL is released touches no Python reference count; the last
// owner is the Progress made here, destroyed with the GIL held.
Progress progress_from(const py::object& callback) {
  if (callback.is_none()) return {};
  auto held = std::make_shared<py::object>(callback);
  return Progress([held](const std::string& stage, double fraction) {
    py::gil_scoped_acquire gil;
    const py::object keep_going = (*held)(stage, fraction);
    return keep_going.is_none() || py::cast<bool>(keep_going);
  });
}

py::dict result_to_dict(const PolyPipeResult& r) {
  const PolyPipe& p = r.polypipe;
  const Skeleton& s = r.skeleton;
  py::dict d;
  d["model"] = r.model;
  d["vertices"] = p.V;
  d["quads"] = p.Q;
  d["centers"] = p.centers;
  d["directions"] = p.directions;
  d["surface_face"] = p.surface_face;
  d["barycentric"] = p.barycentric;
  d["face_part"] = p.face_part;
  d["genus"] = r.genus;
  d["rings"] = s.rings;
  RowMatrix3d nodes(static_cast<Eigen::Index>(s.nodes.size()), 3);
  for (size_t v = 0; v < s.nodes.size(); ++v) nodes.row(v) = s.nodes[v].position;
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> arcs(
      static_cast<Eigen::Index>(s.arcs.size()), 2);
  py::list arc_bones;
  for (size_t a = 0; a < s.arcs.size(); ++a) {
    arcs.row(a) << s.arcs[a].nodes[0], s.arcs[a].nodes[1];
    arc_bones.append(s.bones[s.arcs[a].bone].name);
  }
  d["nodes"] = nodes;
  d["arcs"] = arcs;
  d["arc_bones"] = arc_bones;
  py::list axes;
  for (const auto& n : s.nodes)
    axes.append(n.valence() >= 3 ? py::object(py::make_tuple(n.axis[0], n.axis[1])) : py::none());
  d["node_axes"] = axes;
  d["timings"] = r.timings;
  return d;
}

py::dict quadrangulation_to_dict(const QuadrangulationResult& r) {
  py::dict d;
  d["model"] = r.polypipe.model;
  d["vertices"] = r.quads.mesh.V;
  d["quads"] = r.quads.mesh.Q;
  d["quad_patch"] = r.quads.quad_patch;
  d["edge_segments"] = r.edge_segments;
  d["polypipe"] = result_to_dict(r.polypipe);
  d["report"] = py::module_::import("json").attr("loads")(quadrangulation_report_json(r));
  return d;
}

// Parses the options, runs `compute` with the GIL released (the progress
// callback takes it back for each call) in the job's memory arena and
// converts the result with the GIL held.
template <typename Convert, typename Compute>
py::object run_without_gil(const py::dict& options, const py::object& progress, Convert convert,
                           Compute compute) {
  const QuadrangulateOptions o = options_from_dict(options);
  const JobArenaOptions memory = job_arena_from(options);
  const Progress pr = progress_from(progress);
  decltype(compute(o, pr)) result;
  {
    py::gil_scoped_release release;
    run_in_job_arena([&] { result = compute(o, pr); }, memory);
  }
  return convert(result);
}

// A converter of one result made into one of a vector of them.
template <typename Convert>
auto list_of(Convert convert) {
  return [convert](const auto& results) {
    py::list out;
    for (const auto& r : results) out.append(convert(r));
    return out;
  };
}

void register_exceptions(py::module_& m) {
  static py::exception<Error> base(m, "PolyPipeError");
  static py::exception<MeshError> mesh(m, "MeshError", base.ptr());
  static py::exception<SkeletonError> skeleton(m, "SkeletonError", base.ptr());
  static py::exception<CompatibilityError> compat(m, "CompatibilityError", base.ptr());
  static py::exception<CancelledError> cancelled(m, "CancelledError", base.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const SkeletonError& e) {
      // Carry the bone's name so the add-on can select it.
      py::object err = py::reinterpret_borrow<py::object>(skeleton.ptr())(e.what());
      err.attr("bone") = e.bone();
      PyErr_SetObject(skeleton.ptr(), err.ptr());
    } catch (const MeshError& e) {
      mesh(e.what());
    } catch (const CompatibilityError& e) {
      compat(e.what());
    } catch (const CancelledError& e) {
      cancelled(e.what());
    } catch (const Error& e) {
      base(e.what());
    }
  });
}

}  // namespace

PYBIND11_MODULE(polypipe_native, m) {
  m.doc() = "PolyPipe native core: poly-pipe construction (Yao et al. 2009)";
  m.attr("__version__") = "0.1.0";
  register_exceptions(m);

  m.def("read_mesh", [](const std::string& path) {
    TriMesh mesh = read_mesh(path);
    return py::make_tuple(mesh.V, mesh.F);
  }, py::arg("path"), "Reads an OFF, OBJ or PLY file: (V float64 (n,3), F int32 (m,3)).");

  m.def("skeleton_from_json", [](const std::string& text) {
    const SkeletonFile f = parse_skeleton_json(text);
    py::dict d;
    d["model"] = f.model;
    py::list bones;
    for (const Bone& b : f.bones) bones.append(bone_to_dict(b));
    d["bones"] = bones;
    return d;
  }, py::arg("text"));

  m.def("skeleton_to_json", [](const py::list& bones, const std::string& model) {
    return skeleton_to_json({model, bones_from_list(bones)});
  }, py::arg("bones"), py::arg("model") = "");

  m.def("build_polypipe", [](const RowMatrix3d& V, const RowMatrix3i& F, const py::list& bones,
                             const std::string& model, const py::dict& options,
                             const py::object& progress) {
    const ModelInput input = model_input(V, F, bones, model);
    return run_without_gil(options, progress, result_to_dict,
                           [&](const QuadrangulateOptions& o, const Progress& pr) {
                             return build_polypipe(input, o.polypipe, pr);
                           });
  }, py::arg("vertices"), py::arg("triangles"), py::arg("bones"), py::arg("model") = "model",
     py::arg("options") = py::dict(), py::arg("progress") = py::none());

  m.def("build_compatible_polypipes", [](const py::list& models, int reference,
                                         const py::dict& options, const py::object& progress) {
    const std::vector<ModelInput> inputs = model_inputs(models);
    return run_without_gil(options, progress, list_of(result_to_dict),
                           [&](const QuadrangulateOptions& o, const Progress& pr) {
                             return build_compatible_polypipes(inputs, reference, o.polypipe, pr);
                           });
  }, py::arg("models"), py::arg("reference") = 0, py::arg("options") = py::dict(),
     py::arg("progress") = py::none());

  m.def("quadrangulate", [](const RowMatrix3d& V, const RowMatrix3i& F, const py::list& bones,
                            const std::string& model, const py::dict& options,
                            const py::object& progress, const py::object& placed) {
    const ModelInput input = model_input(V, F, bones, model, placed);
    return run_without_gil(options, progress, quadrangulation_to_dict,
                           [&](const QuadrangulateOptions& o, const Progress& pr) {
                             return quadrangulate(input, o, pr);
                           });
  }, py::arg("vertices"), py::arg("triangles"), py::arg("bones"), py::arg("model") = "model",
     py::arg("options") = py::dict(), py::arg("progress") = py::none(),
     py::arg("placed_vertices") = py::none());

  m.def("quadrangulate_compatible", [](const py::list& models, int reference,
                                       const py::dict& options, const py::object& progress) {
    const std::vector<ModelInput> inputs = model_inputs(models);
    return run_without_gil(options, progress, list_of(quadrangulation_to_dict),
                           [&](const QuadrangulateOptions& o, const Progress& pr) {
                             return quadrangulate_compatible(inputs, reference, o, pr);
                           });
  }, py::arg("models"), py::arg("reference") = 0, py::arg("options") = py::dict(),
     py::arg("progress") = py::none());

  m.def("locate_on_surface", [](const RowMatrix3d& V, const RowMatrix3i& F, const RowMatrix3d& points) {
    TriMesh mesh{V, F};
    Eigen::VectorXi faces(points.rows());
    RowMatrix3d barycentric(points.rows(), 3);
    {
      py::gil_scoped_release release;
      const SurfaceQuery surface(mesh);
      for (Eigen::Index i = 0; i < points.rows(); ++i) {
        const SurfacePoint p = surface.closest_point(points.row(i).transpose());
        faces[i] = p.face;
        barycentric.row(i) = p.barycentric;
      }
    }
    return py::make_tuple(faces, barycentric);
  }, py::arg("vertices"), py::arg("triangles"), py::arg("points"),
     "Closest surface point of each point: (triangle int32 (k,), barycentric float64 (k,3)).");

  m.def("quad_quality", [](const RowMatrix3d& V, const RowMatrix4i& Q) {
    const QuadQualityResult r = quad_quality(QuadMesh{V, Q});
    py::dict d;
    d["inverted_quads"] = r.inverted_quads;
    d["degenerate_quads"] = r.degenerate_quads;
    d["min_scaled_jacobian"] = r.min_scaled_jacobian;
    d["mean_angle_deviation"] = r.mean_angle_deviation;
    d["per_quad_scaled_jacobian"] = py::array(py::cast(r.per_quad_scaled_jacobian));
    return d;
  }, py::arg("vertices"), py::arg("quads"),
     "Shape quality of a quad mesh (docs/metrics.md): inverted and degenerate quad counts, minimum and "
     "per-quad scaled Jacobian, mean |angle - 90| in degrees.");

  // Scores another tool's quad mesh exactly as quadrangulate scores ours.
  m.def("quad_mesh_metrics", [](const RowMatrix3d& V, const RowMatrix3i& F, const RowMatrix3d& QV,
                                const RowMatrix4i& Q, int samples) {
    const TriMesh input{V, F};
    const QuadMesh quads{QV, Q};
    SurfaceDistanceOptions distance;
    distance.samples = samples;
    QualityReport q;
    {
      py::gil_scoped_release release;
      q = measure_quad_mesh(input, quads, analyze_topology(F, static_cast<int>(V.rows())).genus(),
                            distance);
    }
    py::dict d = py::module_::import("json").attr("loads")(quality_report_json(q));
    d.attr("pop")("parameterization_stretch");  // not defined for a foreign mesh
    return d;
  }, py::arg("vertices"), py::arg("triangles"), py::arg("quad_vertices"), py::arg("quads"),
     py::arg("distance_samples") = 200000,
     "The figures of docs/metrics.md for any quad mesh against the input triangles: quad_mesh_stretch, "
     "distance, quads (quality, irregular vertices), validity (for the input's genus).");
}
