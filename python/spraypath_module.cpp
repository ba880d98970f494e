// The Python module's native part, `spraypath._spraypath` (docs/python.md): clouds as numpy arrays
// in and out, the plan, the tool-path document and the robot programs, each by the library's own
// functions, so that what Python gets is what the command line writes. The Python package
// (python/spraypath/__init__.py) gives it its keyword arguments and help.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <type_traits>
#include <optional>
#include <string>

#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/robot_placement.hpp"
#include "spraypath/simulate.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace py = pybind11;
namespace sp = spraypath;

namespace {

// A cloud as Python holds it: what a reader read (or the arrays given), with where it came from
// for the tool path's `source` block.
struct Cloud {
  sp::ReadResult in;
  std::string file;                     // "" for arrays
  std::string units = "mm";             // of the file
  std::vector<sp::StageReport> stages;  // its reading, the first row of the plan's stage table
};

// A plan made here (result and the options it ran with) or read from a file; its document either way.
struct Plan {
  std::optional<sp::PlanResult> result;
  sp::PlanOptions options;
  std::optional<sp::ToolPathDocument> loaded;
  sp::ToolPathSource source;  // of a plan made here
  mutable std::string json;   // made when first asked for (the plan itself does not need it)
  [[nodiscard]] const sp::ToolPath& path() const { return result ? result->path : loaded->path; }
  [[nodiscard]] const std::string& document() const {
    if (json.empty()) {
      const py::gil_scoped_release free;
      json = sp::toolPathToJson(*result, options, source);
    }
    return json;
  }
};

[[noreturn]] void valueError(const std::string& m) { throw py::value_error(m); }

// An (N, 3) array of any float dtype and layout read into `out` (one copy, no temporary); `what`
// names it in errors. NaN and infinite values are refused.
template <typename Scalar>
void readRows(const py::array& a, const char* what, std::vector<Eigen::Matrix<Scalar, 3, 1>>& out) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    valueError(fmt::format("{} must be an (N, 3) array, got shape {}", what,
                           std::string(py::str(py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())))))));
  const auto n = static_cast<std::size_t>(a.shape(0));
  const char* base = static_cast<const char*>(a.data());
  const py::ssize_t s0 = a.strides(0), s1 = a.strides(1);
  out.resize(n);
  auto fill = [&](auto tag) {
    using T = decltype(tag);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        const T v = *reinterpret_cast<const T*>(base + static_cast<py::ssize_t>(i) * s0 + k * s1);
        if constexpr (std::is_floating_point_v<T>)
          if (!std::isfinite(v)) valueError(fmt::format("{} row {} holds a value that is not finite ({})", what, i, v));
        out[i][k] = static_cast<Scalar>(v);
      }
  };
  const py::dtype dt = a.dtype();
  const auto is = [&dt](char kind, py::ssize_t size) { return dt.kind() == kind && dt.itemsize() == size; };
  if constexpr (std::is_integral_v<Scalar>) {
    if (is('i', 8))
      fill(std::int64_t{});
    else if (is('i', 4))
      fill(std::int32_t{});
    else if (is('u', 8))
      fill(std::uint64_t{});
    else if (is('u', 4))
      fill(std::uint32_t{});
    else
      valueError(fmt::format("{} must hold integers, got dtype {}", what, std::string(py::str(py::handle(dt)))));
  } else {
    if (is('f', 8))
      fill(double{});
    else if (is('f', 4))
      fill(float{});
    else
      valueError(fmt::format("{} must hold float32 or float64 values, got dtype {}", what, std::string(py::str(py::handle(dt)))));
  }
}

Cloud cloudFromArrays(const py::array& points, const std::optional<py::array>& normals, const std::optional<py::array>& faces) {
  Cloud c;
  c.in.format = sp::FileFormat::xyz;
  readRows(points, "points", c.in.cloud.points);
  if (normals) {
    readRows(*normals, "normals", c.in.cloud.normals);
    if (c.in.cloud.normals.size() != c.in.cloud.points.size())
      valueError(
          fmt::format("normals must have one row per point ({}), got {}", c.in.cloud.points.size(), c.in.cloud.normals.size()));
  }
  if (faces) {
    std::vector<Eigen::Matrix<std::int64_t, 3, 1>> f;
    readRows(*faces, "faces", f);
    for (std::size_t i = 0; i < f.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        if (f[i][k] < 0 || f[i][k] >= static_cast<std::int64_t>(c.in.cloud.size()))
          valueError(fmt::format("faces row {} names vertex {}, not one of the {} points", i, f[i][k], c.in.cloud.size()));
      c.in.faces.push_back(
          {static_cast<std::uint32_t>(f[i][0]), static_cast<std::uint32_t>(f[i][1]), static_cast<std::uint32_t>(f[i][2])});
    }
  }
  c.in.declared_points = c.in.cloud.size();
  return c;
}

// A read-only (N, 3) view of `rows` that keeps `owner` alive.
template <typename T>
py::array view(const T* data, std::size_t n, const py::object& owner) {
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(n), py::ssize_t{3}},
              {static_cast<py::ssize_t>(3 * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))}, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// One pass as a dict of numpy arrays.
py::dict passDict(const sp::Pass& p) {
  const auto m = static_cast<py::ssize_t>(p.waypoints.size());
  py::array_t<double> pos({m, py::ssize_t{3}}), sur({m, py::ssize_t{3}}), nor({m, py::ssize_t{3}}), ori({m, py::ssize_t{4}});
  py::array_t<bool> spray(m);
  py::array_t<double> speed(m);
  auto P = pos.mutable_unchecked<2>(), S = sur.mutable_unchecked<2>(), N = nor.mutable_unchecked<2>(),
       O = ori.mutable_unchecked<2>();
  auto G = spray.mutable_unchecked<1>();
  auto V = speed.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < m; ++i) {
    const sp::Waypoint& w = p.waypoints[static_cast<std::size_t>(i)];
    for (int k = 0; k < 3; ++k) P(i, k) = w.position[k], S(i, k) = w.surface_point[k], N(i, k) = w.normal[k];
    O(i, 0) = w.orientation.w(), O(i, 1) = w.orientation.x(), O(i, 2) = w.orientation.y(), O(i, 3) = w.orientation.z();
    G(i) = w.spray, V(i) = w.speed_mm_s;
  }
  py::dict d;
  d["kind"] = p.kind == sp::PassKind::edge ? "edge" : "surface";
  d["part"] = p.part, d["region"] = p.region, d["closed"] = p.closed, d["hole"] = p.hole, d["via_home"] = p.via_home;
  d["positions"] = pos, d["surface_points"] = sur, d["normals"] = nor, d["orientations"] = ori, d["spray"] = spray,
  d["speeds"] = speed;
  return d;
}

Plan planCloud(const Cloud& cloud, const std::string& options_json, const std::string& robot, int threads) {
  Plan p;
  p.source = {cloud.file, cloud.in.cloud.size(), cloud.units};
  p.options = sp::planOptionsFromJson(options_json);
  if (!robot.empty()) p.options.robot = sp::readRobotModel(robot);
  p.options.threads = threads;
  p.options.validate();
  {
    const py::gil_scoped_release free;
    std::vector<sp::StageReport> first = cloud.stages;
    const sp::PointCloud surface = sp::surfaceToPlan(cloud.in, p.options.mesh, &first);
    p.result = sp::plan(surface, p.options);
    p.result->path.stages.insert(p.result->path.stages.begin(), first.begin(), first.end());
  }
  return p;
}

Plan loadPlan(const std::string& file) {
  Plan p;
  p.json = sp::readAll(file);
  p.loaded = sp::parseToolPath(p.json, file);
  p.options = p.loaded->options;
  return p;
}

// The frames and program options export() takes by keyword (its docstring lists them).
sp::Frame6 frame6(const py::handle& v, const char* what) {
  const auto f = v.cast<std::vector<double>>();
  if (f.size() != 6) valueError(fmt::format("{} must be 6 numbers X, Y, Z, RX, RY, RZ (mm, degrees), got {}", what, f.size()));
  return {f[0], f[1], f[2], f[3], f[4], f[5]};
}

py::dict exportPlan(const Plan& p, const std::string& format, const std::string& robot, const py::dict& kw) {
  sp::ExportOptions o;
  const auto f = sp::parseProgramFormat(format);
  if (!f)
    throw sp::Error(sp::ErrorKind::usage,
                    fmt::format("format must be rapid, krl, urscript, fanuc-ls, poses-yaml or csv, got '{}'", format));
  o.format = *f;
  if (!robot.empty()) o.robot = sp::readRobotModel(robot);
  // The moves the plan checked: its approach, travel speed and home (plan options), never others.
  o.clearance_mm = p.options.motion.approach_mm, o.travel_speed_mm_s = p.options.motion.travel_speed_mm_s;
  o.speed_mm_s = p.options.motion.spray_speed_mm_s;
  if (p.options.motion.home) o.home = sp::Frame6::fromIsometry(*p.options.motion.home);
  o.zone_mm = p.options.cycle.zone_mm;
  o.brushes = p.options.brushes;
  for (const auto& [key, value] : kw) {
    const auto k = key.cast<std::string>();
    if (k == "name")
      o.name = value.cast<std::string>();
    else if (k == "work_frame")
      o.work_frame = frame6(value, "work_frame");
    else if (k == "tool_frame")
      o.tool_frame = frame6(value, "tool_frame");
    else if (k == "gun_output")
      o.gun_output = value.cast<std::string>();
    else if (k == "max_targets")
      o.max_targets = value.cast<std::size_t>();
    else
      throw sp::Error(sp::ErrorKind::usage,
                      fmt::format("export() takes no option '{}' (name, work_frame, tool_frame, gun_output, max_targets; the "
                                  "moves are the plan's: give approach_mm or travel_speed_mm_s to plan())",
                                  k));
  }
  if (o.robot && (kw.contains("work_frame") || kw.contains("tool_frame")))
    throw sp::Error(sp::ErrorKind::usage,
                    "with a robot its base and tool are the work and tool frames: leave out work_frame "
                    "and tool_frame");
  o.validate();
  const sp::Verdict verdict = p.result ? p.result->verdict : p.loaded->verdict;
  if (verdict != sp::Verdict::ok)
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("its plan may not be run ({}: {}): no robot program is written for it", sp::toString(verdict),
                                p.result ? p.result->verdict_message : p.loaded->verdict_message));
  if (o.robot && p.loaded) o.joints = p.loaded->checked_joints;  // a plan made here: deliverProgram gives them
  const std::optional<sp::ExportResult> x =
      p.result ? sp::deliverProgram(*p.result, o) : sp::gatedProgram(p.loaded->path, p.options.gun_speed_mm_s, verdict, o);
  py::dict files;
  for (const sp::ProgramFile& file : x->files) files[py::str(file.name)] = file.text;
  return files;
}

// The film `p`'s tool path lays on `cloud` (spraypath simulate): `spray_json` the spray model's
// keys of the schema, then the simulation's own (as simulate's flags).
py::dict simulatePlan(const Cloud& cloud, const Plan& p, const std::string& spray_json, const py::dict& kw) {
  const sp::ToolPathDocument doc = p.loaded ? *p.loaded : sp::parseToolPath(p.document(), "the plan");
  sp::PlanOptions o = sp::planOptionsFromJson(spray_json, doc.options);
  sp::CoatingOptions c = sp::planCoatingOptions(o);
  sp::SimulateOptions s;
  for (const auto& [key, value] : kw) {
    const auto k = key.cast<std::string>();
    if (k == "gun_speed_mm_s")
      s.gun_speed_mm_s = value.cast<double>();
    else if (k == "standoff_mm")
      c.standoff_mm = value.cast<double>();
    else if (k == "target_thickness_um")
      c.target_thickness_um = value.cast<double>();
    else if (k == "step_mm")
      c.step_mm = value.cast<double>();
    else if (k == "depth_mm")
      c.depth_mm = value.cast<double>();
    else if (k == "interior_distance_mm")
      c.interior_distance_mm = value.cast<double>();
    else if (k == "wall_angle_deg")
      c.wall_angle_deg = value.cast<double>();
    else if (k == "occlusion")
      c.occlusion = value.cast<bool>();
    else if (k == "as_planned")
      s.as_planned = value.cast<bool>();
    else
      throw sp::Error(sp::ErrorKind::usage,
                      fmt::format("simulate() takes no option '{}' (the spray model's spray_* keys and deposition_rate_ml_min, "
                                  "gun_speed_mm_s, standoff_mm, target_thickness_um, step_mm, depth_mm, interior_distance_mm, "
                                  "wall_angle_deg, occlusion, as_planned)",
                                  k));
  }
  std::optional<sp::SimulatedFilm> f;
  std::string figures;
  {
    const py::gil_scoped_release free;
    f = sp::simulateToolPath(cloud.in, doc, o, c, s);
    figures = sp::coatingToJson(f->coating, o.spray);
  }
  const auto& t = f->coating.thickness_um;
  py::array_t<float> thickness(static_cast<py::ssize_t>(t.size()));
  std::copy(t.begin(), t.end(), thickness.mutable_data());
  py::array_t<float> points({static_cast<py::ssize_t>(f->cloud.size()), py::ssize_t{3}});
  if (!f->cloud.empty()) std::memcpy(points.mutable_data(), f->cloud.points.front().data(), f->cloud.size() * 3 * sizeof(float));
  py::dict out;
  out["points"] = points, out["thickness_um"] = thickness, out["figures"] = figures;
  out["diagnostics"] = sp::diagnosticsToJson(f->coating.diagnostics);
  return out;
}

// A 4×4 pose as numpy, and back (a (4, 4) array whose top-left 3×3 is a rotation).
py::array_t<double> matrix(const Eigen::Isometry3d& t) {
  py::array_t<double> a({py::ssize_t{4}, py::ssize_t{4}});
  auto A = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) A(r, c) = t.matrix()(r, c);
  return a;
}
Eigen::Isometry3d isometry(const py::array_t<double, py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) valueError("a pose must be a (4, 4) array");
  const auto A = a.unchecked<2>();
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = A(r, c);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    valueError("a pose's top-left 3×3 must be a rotation (orthonormal, determinant +1)");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = R, t.translation() = m.topRightCorner<3, 1>();
  return t;
}
sp::Joints joints(const py::array_t<double, py::array::forcecast>& q) {
  if (q.ndim() != 1 || q.shape(0) != 6) valueError("joint values must be 6 numbers, radians");
  sp::Joints j{};
  for (int k = 0; k < 6; ++k) j[k] = q.at(k);
  return j;
}

// The solutions for the TCP pose `tcp` (spraypath's base frame) within the joint limits: (K, 6)
// radians and each one's configuration.
py::tuple inverse(const sp::RobotModel& r, const py::array_t<double, py::array::forcecast>& tcp) {
  std::vector<sp::IkSolution> within;
  for (const sp::IkSolution& s : sp::inverseKinematics(r.arm, r.flangeFor(isometry(tcp))))
    if (r.withinLimits(s.joints)) within.push_back(s);
  py::array_t<double> q({static_cast<py::ssize_t>(within.size()), py::ssize_t{6}});
  py::array_t<std::uint8_t> branch(static_cast<py::ssize_t>(within.size()));
  auto Q = q.mutable_unchecked<2>();
  for (std::size_t i = 0; i < within.size(); ++i) {
    for (int k = 0; k < 6; ++k) Q(static_cast<py::ssize_t>(i), k) = within[i].joints[k];
    branch.mutable_at(static_cast<py::ssize_t>(i)) = within[i].branch;
  }
  return py::make_tuple(q, branch);
}

// A synthetic part scanned (spraypath synth): the cloud, and its ground truth as a dict.
py::tuple synthesise(const std::string& part_name, const sp::ScannerOptions& scanner, const std::string& rig) {
  sp::ScannerOptions o = scanner;
  if (rig == "top+sides")
    o.rig = sp::namedRig(rig, o.sensor_height_mm);
  else if (rig != "top")
    o.rig = sp::scanRigFromJson(sp::readAll(rig));
  const sp::PartModel part = sp::makePart(part_name);
  std::optional<sp::SynthScan> s;
  {
    const py::gil_scoped_release free;
    s = sp::synthesize(part, o);
  }
  py::array_t<std::uint8_t> labels(static_cast<py::ssize_t>(s->cloud.labels.size()));
  std::copy(s->cloud.labels.begin(), s->cloud.labels.end(), labels.mutable_data());
  Cloud c;
  c.in.declared_points = s->cloud.size();
  c.in.cloud = std::move(s->cloud);
  py::list rims;
  for (const auto& rim : s->rims) {
    py::array_t<double> a({static_cast<py::ssize_t>(rim.size()), py::ssize_t{3}});
    for (std::size_t i = 0; i < rim.size(); ++i)
      for (int k = 0; k < 3; ++k) a.mutable_at(static_cast<py::ssize_t>(i), k) = rim[i][k];
    rims.append(a);
  }
  Cloud mesh;
  sp::Mesh m = part.solid ? *part.solid : sp::tessellate(part, 5.0);
  for (auto& v : m.vertices) v = (s->part_to_base * v.cast<double>()).cast<float>();
  mesh.in.cloud.points = std::move(m.vertices), mesh.in.faces = std::move(m.faces);
  mesh.in.declared_points = mesh.in.cloud.size();
  py::dict truth;
  truth["part"] = part.name, truth["size_mm"] = py::make_tuple(part.length_mm, part.width_mm);
  truth["thickness_mm"] = part.thickness_mm, truth["part_to_base"] = matrix(s->part_to_base);
  truth["labels"] = labels, truth["rims"] = rims, truth["mesh"] = mesh;
  truth["counts"] =
      py::dict(py::arg("points") = c.in.cloud.size(), py::arg("part") = s->part_points, py::arg("belt") = s->belt_points,
               py::arg("outlier") = s->outlier_points, py::arg("dropped") = s->dropped);
  return py::make_tuple(std::move(c), truth);
}

// The options schema: one dict per option (key, default, range, help, flag).
py::list optionSchema() {
  const py::module_ json = py::module_::import("json");
  const py::dict defaults = json.attr("loads")(sp::planOptionsToJson(sp::PlanOptions{}));
  py::list out;
  for (const sp::PlanOptionSpec& s : sp::planOptionSpecs()) {
    py::dict d;
    d["name"] = std::string(s.key), d["flag"] = std::string(s.flag), d["switch"] = s.is_switch;
    d["help"] = std::string(s.help), d["range"] = s.range.text();
    const py::str key(std::string(s.key));
    d["default"] = defaults.contains(key) ? py::object(defaults[key]) : py::object(py::none());
    out.append(d);
  }
  return out;
}

// spraypath.Error and its kinds, each with the command line's message; sp::Error becomes the one of
// its kind (looked up in the module when one is thrown: nothing of Python's kept in statics).
void bindErrors(py::module_& m) {
  const auto base = py::reinterpret_steal<py::object>(PyErr_NewException("spraypath.Error", PyExc_RuntimeError, nullptr));
  auto kind = [&base](const char* name, PyObject* also) {
    const py::tuple bases = also ? py::make_tuple(base, py::handle(also)) : py::make_tuple(base);
    return py::reinterpret_steal<py::object>(PyErr_NewException(name, bases.ptr(), nullptr));
  };
  m.attr("Error") = base;
  m.attr("UsageError") = kind("spraypath.UsageError", PyExc_ValueError);
  m.attr("InputError") = kind("spraypath.InputError", nullptr);
  m.attr("OutputError") = kind("spraypath.OutputError", PyExc_OSError);
  m.attr("UnsafeError") = kind("spraypath.UnsafeError", nullptr);
  py::register_exception_translator([](std::exception_ptr e) {
    try {
      if (e) std::rethrow_exception(e);
    } catch (const sp::Error& x) {
      const char* name = x.kind() == sp::ErrorKind::usage       ? "UsageError"
                         : x.kind() == sp::ErrorKind::bad_input ? "InputError"
                         : x.kind() == sp::ErrorKind::output    ? "OutputError"
                                                                : "UnsafeError";
      PyErr_SetString(py::module_::import("spraypath._spraypath").attr(name).ptr(), x.what());
    }
  });
}

// Clouds: from arrays or a file, their views.
void bindCloud(py::module_& m) {
  py::class_<Cloud>(m, "Cloud")
      .def(py::init(&cloudFromArrays), py::arg("points"), py::arg("normals") = py::none(), py::arg("faces") = py::none())
      .def("__len__", [](const Cloud& c) { return c.in.cloud.size(); })
      .def_property_readonly("points",
                             [](py::object self) {
                               const Cloud& c = self.cast<const Cloud&>();
                               return view(c.in.cloud.points.empty() ? nullptr : c.in.cloud.points.front().data(),
                                           c.in.cloud.size(), self);
                             })
      .def_property_readonly("normals",
                             [](py::object self) -> py::object {
                               const Cloud& c = self.cast<const Cloud&>();
                               if (!c.in.cloud.hasNormals()) return py::none();
                               return view(c.in.cloud.normals.front().data(), c.in.cloud.normals.size(), self);
                             })
      .def_property_readonly("faces",
                             [](py::object self) -> py::object {
                               const Cloud& c = self.cast<const Cloud&>();
                               if (c.in.faces.empty()) return py::none();
                               return view(c.in.faces.front().data(), c.in.faces.size(), self);
                             })
      .def_property_readonly("file", [](const Cloud& c) { return c.file; })
      .def_property_readonly("units", [](const Cloud& c) { return c.units; });
  m.def(
      "read",
      [](const std::string& path, const std::string& units) {
        Cloud c;
        {
          const py::gil_scoped_release free;
          sp::StageTimer reading(c.stages, sp::StageId::read);
          c.in = sp::readFile(path, {sp::parseUnits(units)});
          reading.done(c.in.declared_points, c.in.cloud.size(), std::string(sp::toString(c.in.format)));
        }
        c.file = path, c.units = units;
        return c;
      },
      py::arg("path"), py::arg("units") = "mm");
}

// The plan, its document, its programs and its film; the options schema.
void bindPlan(py::module_& m) {
  py::class_<Plan>(m, "PlanHandle")
      .def_property_readonly("json", [](const Plan& p) { return p.document(); })
      .def_property_readonly("passes",
                             [](const Plan& p) {
                               py::list out;
                               for (const sp::Pass& pass : p.path().passes) out.append(passDict(pass));
                               return out;
                             })
      .def_property_readonly("planned_points",
                             [](const Plan& p) -> py::object {
                               if (!p.result || p.result->planned_cloud.empty()) return py::none();
                               const auto& pts = p.result->planned_cloud.points;
                               py::array_t<float> a({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}});
                               std::memcpy(a.mutable_data(), pts.front().data(), pts.size() * sizeof(Eigen::Vector3f));
                               return a;
                             })
      .def_property_readonly("thickness_um", [](const Plan& p) -> py::object {
        if (!p.result || !p.result->coating) return py::none();
        const auto& t = p.result->coating->thickness_um;
        py::array_t<float> a(static_cast<py::ssize_t>(t.size()));
        std::copy(t.begin(), t.end(), a.mutable_data());
        return a;
      });
  m.def("plan", &planCloud, py::arg("cloud"), py::arg("options_json"), py::arg("robot") = "", py::arg("threads") = 0);
  m.def("load_plan", &loadPlan, py::arg("path"));
  m.def("export", &exportPlan, py::arg("plan"), py::arg("format"), py::arg("robot") = "", py::arg("options") = py::dict());
  m.def("options", &optionSchema);
  m.def("part_names", &sp::partNames);

  m.def("simulate", &simulatePlan, py::arg("cloud"), py::arg("plan"), py::arg("spray_json"), py::arg("options"));
}

// Synthetic parts and their scans.
void bindSynth(py::module_& m) {
  py::class_<sp::ScannerOptions>(m, "ScannerOptions")
      .def(py::init<>())
      .def_readwrite("yaw_deg", &sp::ScannerOptions::yaw_deg)
      .def_property(
          "offset_mm",
          [](const sp::ScannerOptions& o) -> py::object {
            return o.offset ? py::object(py::make_tuple(o.offset->x(), o.offset->y())) : py::object(py::none());
          },
          [](sp::ScannerOptions& o, const std::optional<std::pair<double, double>>& v) {
            o.offset = v ? std::optional(Eigen::Vector2d(v->first, v->second)) : std::nullopt;
          })
      .def_readwrite("sensor_height_mm", &sp::ScannerOptions::sensor_height_mm)
      .def_readwrite("x_pitch_mm", &sp::ScannerOptions::x_pitch_mm)
      .def_readwrite("frame_pitch_mm", &sp::ScannerOptions::frame_pitch_mm)
      .def_readwrite("noise_mm", &sp::ScannerOptions::noise_mm)
      .def_readwrite("dropouts", &sp::ScannerOptions::dropouts)
      .def_readwrite("range_outliers", &sp::ScannerOptions::outliers)
      .def_readwrite("outliers", &sp::ScannerOptions::air_outliers)
      .def_readwrite("background", &sp::ScannerOptions::background)
      .def_readwrite("margin_mm", &sp::ScannerOptions::margin_mm)
      .def_readwrite("seed", &sp::ScannerOptions::seed)
      .def("validate", &sp::ScannerOptions::validate);
  m.def("synth", &synthesise, py::arg("part"), py::arg("scanner"), py::arg("rig") = "top");
}

// robot place (robot_placement.hpp): the plans' paths and the envelope (empty: none, else L, W, H),
// the search's settings; a dict of the placement, Error (unsafe) where none serves.
py::dict place(const sp::RobotModel& robot, const std::vector<const Plan*>& plans, const std::vector<double>& envelope,
               double envelope_y, int side, const std::vector<double>& across, const std::vector<double>& heights, double step,
               double standoff) {
  std::vector<sp::ToolPath> paths;
  for (const Plan* p : plans) paths.push_back(p->path());
  if (envelope.size() == 3) paths.push_back(sp::envelopePath(envelope[0], envelope[1], envelope[2], envelope_y, standoff));
  if (paths.empty()) throw sp::Error(sp::ErrorKind::usage, "place: give plans or an envelope (L, W, H)");
  sp::PlacementSearch s;
  s.side = side;
  if (across.size() == 2) s.across_min_mm = across[0], s.across_max_mm = across[1];
  s.heights_mm = heights;
  s.across_step_mm = s.along_step_mm = step;
  sp::RobotPlacement got;
  {
    const py::gil_scoped_release free;
    got = sp::placeRobot(paths, robot, s);
  }
  if (!got.found)
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("no placement of {} runs every pass ({} tried): {}", robot.name, got.candidates, got.why_not));
  py::dict d;
  d["base"] = matrix(got.base);
  d["joint_margin_deg"] = got.joint_margin_deg, d["wrist_deg"] = got.wrist_deg, d["margin_deg"] = got.margin_deg;
  d["candidates"] = got.candidates, d["reaching"] = got.reaching;
  return d;
}

// Robot models: identity, frames, limits, forward and inverse kinematics.
void bindRobot(py::module_& m) {
  py::class_<sp::RobotModel>(m, "RobotModel")
      .def_static(
          "load", [](const std::string& path) { return sp::readRobotModel(path); }, py::arg("path"))
      .def_readonly("name", &sp::RobotModel::name)
      .def_readonly("source", &sp::RobotModel::source)
      .def_property_readonly("fingerprint", &sp::robotFingerprint)
      .def_property_readonly("base", [](const sp::RobotModel& r) { return matrix(r.base); })
      .def_property_readonly("tool", [](const sp::RobotModel& r) { return matrix(r.tool); })
      .def_property_readonly("joint_limits",
                             [](const sp::RobotModel& r) {
                               py::array_t<double> a({py::ssize_t{6}, py::ssize_t{2}});
                               for (int k = 0; k < 6; ++k)
                                 a.mutable_at(k, 0) = r.joints[k].min_rad, a.mutable_at(k, 1) = r.joints[k].max_rad;
                               return a;
                             })
      .def(
          "fk",
          [](const sp::RobotModel& r, const py::array_t<double, py::array::forcecast>& q) { return matrix(r.tcpAt(joints(q))); },
          py::arg("q"))
      .def("ik", &inverse, py::arg("pose"))
      .def(
          "within_limits",
          [](const sp::RobotModel& r, const py::array_t<double, py::array::forcecast>& q) { return r.withinLimits(joints(q)); },
          py::arg("q"))
      .def("place", &place, py::arg("plans"), py::arg("envelope"), py::arg("envelope_y"), py::arg("side"), py::arg("across"),
           py::arg("heights"), py::arg("step"), py::arg("standoff"));
}
}  // namespace

PYBIND11_MODULE(_spraypath, m) {
  m.doc() = "spraypath's native part: use the package `spraypath` (docs/python.md)";
  bindErrors(m);
  bindCloud(m);
  bindPlan(m);
  bindSynth(m);
  bindRobot(m);
}
