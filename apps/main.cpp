// spraypath command-line tool: subcommands info, assemble, synth, preprocess, plan, simulate, export, report, synth-line,
// line, replay.
// Errors become one line on stderr and an exit code: 2 usage, 3 bad input, 4 output failure, 5 unsafe path.
#include <fmt/format.h>
#include <omp.h>

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/heatmap.hpp"
#include "spraypath/report.hpp"
#include "spraypath/io.hpp"
#include "spraypath/line_runner.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/scan.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {

[[noreturn]] void usageError(const std::string& m) { throw sp::Error(sp::ErrorKind::usage, m); }

std::vector<double> parseList(const std::string& text, std::size_t expected, const char* what) {
  std::vector<double> v;
  std::string item;
  std::stringstream ss(text);
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      usageError(fmt::format("{}: '{}' is not a number", what, item));
    }
  }
  if (v.size() != expected) usageError(fmt::format("{}: expected {} comma-separated numbers, got {}", what, expected, v.size()));
  return v;
}

void printStages(const std::vector<sp::StageReport>& stages) {
  fmt::print("{:<12} {:>10} {:>10} {:>10}  {}\n", "stage", "ms", "in", "out", "note");
  double total = 0;
  for (const auto& s : stages) {
    fmt::print("{:<12} {:>10.2f} {:>10} {:>10}  {}\n", s.name, s.ms, s.in, s.out, s.note);
    total += s.ms;
  }
  fmt::print("{:<12} {:>10.2f}\n", "total", total);
}

sp::WriteOptions outputOptions(const std::string& encoding, const std::string& units) {
  sp::WriteOptions o;
  o.units = sp::parseUnits(units);
  if (encoding.empty()) return o;
  if (encoding == "ascii")
    o.encoding = sp::Encoding::ascii;
  else if (encoding == "binary")
    o.encoding = sp::Encoding::binary;
  else if (encoding == "binary_big_endian")
    o.encoding = sp::Encoding::binary_big_endian;
  else if (encoding == "binary_compressed")
    o.encoding = sp::Encoding::binary_compressed;
  else
    usageError(fmt::format("unknown --encoding '{}'", encoding));
  return o;
}

// "auto", "none" or a plane height in mm, as --background takes it.
void parseBackground(const std::string& text, sp::BackgroundOptions& bg) {
  if (text == "none")
    bg.mode = sp::BackgroundMode::none;
  else if (text == "auto")
    bg.mode = sp::BackgroundMode::automatic;
  else {
    bg.mode = sp::BackgroundMode::height;
    bg.height_mm = parseList(text, 1, "--background (auto, none or a height in mm)")[0];
  }
}

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// The cloud planned for what a reader read: a mesh's faces sampled (mesh_sampling.hpp) unless its
// spacing is 0, else its points. The sampling's stage row goes to `stages` when given.
sp::PointCloud surfaceOf(const sp::ReadResult& in, const sp::MeshSamplingOptions& mesh, std::vector<sp::StageReport>* stages) {
  if (in.faces.empty() || mesh.spacing_mm == 0) return in.cloud;
  const auto t0 = Clock::now();
  sp::MeshSampling s = sp::sampleMesh(in.cloud.points, in.faces, mesh);
  s.cloud.sensor_origin = in.cloud.sensor_origin;
  if (stages)
    stages->push_back({"mesh sampling", msSince(t0), in.faces.size(), s.cloud.size(),
                       fmt::format("faces sampled every {:.2f} mm ({:.0f} mm2{}){}", s.spacing_mm, s.area_mm2,
                                   s.spacing_mm > mesh.spacing_mm ? fmt::format(", coarser than {} mm for at most {} samples",
                                                                                mesh.spacing_mm, mesh.max_points)
                                                                  : "",
                                   s.degenerate_faces ? fmt::format(", {} faces without area", s.degenerate_faces) : "")});
  return std::move(s.cloud);
}

// ---- info ----------------------------------------------------------------------------------
struct InfoArgs {
  std::string input;
  std::string units = "mm";
};
void runInfo(const InfoArgs& a) {
  const auto r = sp::readFile(a.input, {sp::parseUnits(a.units)});
  const sp::Aabb box = sp::boundingBox(r.cloud.points);
  fmt::print("file        {}\n", a.input);
  fmt::print("format      {} ({})\n", sp::toString(r.format), sp::toString(r.encoding));
  fmt::print("points      {}", r.cloud.size());
  if (r.dropped_non_finite) fmt::print(" ({} non-finite dropped of {})", r.dropped_non_finite, r.declared_points);
  fmt::print("\n");
  if (r.height > 1) fmt::print("organised   {} × {}\n", r.width, r.height);
  if (!r.faces.empty() || r.dropped_faces) fmt::print("faces       {}\n", r.faces.size());
  fmt::print("normals     {}\n", r.cloud.hasNormals() ? "yes" : "no");
  fmt::print("units       {} in the file (assumed{}); shown in mm\n", sp::toString(r.units),
             a.units == "mm" ? "; use --input-units m for metres" : "");
  if (box.empty()) {
    fmt::print("bbox        (empty)\n");
  } else {
    fmt::print("bbox min    {:.3f} {:.3f} {:.3f}\n", box.min.x(), box.min.y(), box.min.z());
    fmt::print("bbox max    {:.3f} {:.3f} {:.3f}\n", box.max.x(), box.max.y(), box.max.z());
    fmt::print("extent      {:.3f} × {:.3f} × {:.3f} mm\n", box.extent().x(), box.extent().y(), box.extent().z());
  }
}

// ---- assemble --------------------------------------------------------------------------------
struct AssembleArgs {
  std::string input, output, encoding, output_units = "mm";
  sp::ScanOptions scan;
  std::string extrinsic;
  bool quiet = false;
};
void runAssemble(AssembleArgs a) {
  if (!a.extrinsic.empty()) {
    std::string text = a.extrinsic;
    if (fs::exists(text)) text = sp::readAll(text);
    for (char& c : text)
      if (c == '\n' || c == ' ' || c == '\t' || c == ';' || c == '\r') c = ',';
    std::string compact;
    for (std::size_t i = 0; i < text.size(); ++i)
      if (!(text[i] == ',' && (compact.empty() || compact.back() == ','))) compact += text[i];
    while (!compact.empty() && compact.back() == ',') compact.pop_back();
    const auto v = parseList(compact, 16, "--extrinsic");
    Eigen::Matrix4d T;
    for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
    a.scan.extrinsic = T;
  }
  a.scan.validate();
  const auto t0 = Clock::now();
  const sp::ProfileData data = sp::readProfiles(a.input);
  const double t_read = msSince(t0);
  const auto t1 = Clock::now();
  const sp::AssembleResult r = sp::assemble(data.samples, a.scan);
  const double t_asm = msSince(t1);
  if (r.cloud.empty())
    throw sp::Error(sp::ErrorKind::bad_input,
                    fmt::format("{}: no valid samples ({} samples, {} no return, {} out of range, {} garbled lines)", a.input,
                                r.samples, r.no_return, r.out_of_range, data.garbled_lines));
  const auto t2 = Clock::now();
  sp::writeCloud(a.output, r.cloud, outputOptions(a.encoding, a.output_units));
  if (a.quiet) return;
  printStages(
      {{"read", t_read, data.samples.size() + data.garbled_lines, data.samples.size(),
        data.garbled_lines ? fmt::format("{} garbled lines skipped (first: line {})", data.garbled_lines, data.first_garbled_line)
                           : ""},
       {"assemble", t_asm, r.samples, r.cloud.size(),
        fmt::format("{} no return, {} out of range; frames {}..{}, {} mm/frame", r.no_return, r.out_of_range, r.first_frame,
                    r.last_frame, a.scan.framePitch())},
       {"write", msSince(t2), r.cloud.size(), r.cloud.size(), a.output}});
}

// ---- synth -----------------------------------------------------------------------------------
struct SynthArgs {
  std::string part, output, profiles, truth, offset, encoding, output_units = "mm";
  bool quiet = false;
  sp::ScannerOptions scanner;
  double pitch = 1.0;
  double speed = 100;
  double rate = 0;
  std::string mesh_units = "mm";
};
void writeTruth(const fs::path& dir, const sp::PartModel& part, const sp::SynthScan& s, const SynthArgs& a) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw sp::Error(sp::ErrorKind::output, fmt::format("{}: cannot create the truth folder ({})", dir.string(), ec.message()));
  nlohmann::json j;
  j["schema"] = "spraypath.synth-truth/1";
  j["units"] = "mm";
  j["frame"] = "base";
  j["part"] = part.name;
  j["size_mm"] = {part.length_mm, part.width_mm};
  j["thickness_mm"] = part.thickness_mm;
  j["yaw_deg"] = a.scanner.yaw_deg;
  const Eigen::Vector3d t = s.part_to_base.translation();
  j["offset_mm"] = {t.x(), t.y()};
  Eigen::Matrix4d M = s.part_to_base.matrix();
  j["part_to_base"] = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j["part_to_base"].push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
  j["scanner"] = {{"sensor_height_mm", a.scanner.sensor_height_mm},
                  {"x_pitch_mm", a.scanner.x_pitch_mm},
                  {"frame_pitch_mm", a.scanner.frame_pitch_mm},
                  {"speed_mm_s", a.speed},
                  {"rate_hz", a.speed / a.scanner.frame_pitch_mm},
                  {"noise_mm", a.scanner.noise_mm},
                  {"dropouts", a.scanner.dropouts},
                  {"outliers", a.scanner.outliers},
                  {"background", a.scanner.background},
                  {"seed", a.scanner.seed}};
  j["counts"] = {{"points", s.cloud.size()},
                 {"part", s.part_points},
                 {"belt", s.belt_points},
                 {"outlier", s.outlier_points},
                 {"dropped", s.dropped}};
  j["labels"] = {{"file", "labels.txt"}, {"values", {{"0", "part"}, {"1", "belt"}, {"2", "outlier"}}}};
  j["rims"] = nlohmann::json::array();
  for (const auto& rim : s.rims) {
    nlohmann::json c = nlohmann::json::array();
    for (const auto& p : rim) c.push_back({p.x(), p.y(), p.z()});
    j["rims"].push_back(c);
  }
  sp::writeFileAtomic(dir / "part.json", j.dump() + "\n");
  std::string labels;
  labels.reserve(s.cloud.size() * 2);
  for (auto l : s.cloud.labels) labels += static_cast<char>('0' + l), labels += '\n';
  sp::writeFileAtomic(dir / "labels.txt", labels);
  sp::Mesh mesh = sp::tessellate(part, 5.0);
  for (auto& v : mesh.vertices) v = (s.part_to_base * v.cast<double>()).cast<float>();
  sp::writeMesh(dir / "mesh.ply", mesh);
}
void runSynth(SynthArgs a) {
  const auto t0 = Clock::now();
  sp::PartModel part;
  const auto names = sp::partNames();
  if (std::find(names.begin(), names.end(), a.part) != names.end()) {
    part = sp::makePart(a.part);
  } else if (fs::exists(a.part)) {
    const auto r = sp::readFile(a.part, {sp::parseUnits(a.mesh_units)});
    part = sp::meshPart(r.mesh(), fs::path(a.part).filename().string());
  } else {
    part = sp::makePart(a.part);  // throws with the list of known parts
  }
  if (!a.offset.empty()) {
    const auto v = parseList(a.offset, 2, "--offset");
    a.scanner.offset = Eigen::Vector2d(v[0], v[1]);
  }
  a.scanner.x_pitch_mm = a.pitch;
  a.scanner.frame_pitch_mm = a.rate > 0 ? a.speed / a.rate : a.pitch;
  const sp::SynthScan s = sp::synthesize(part, a.scanner);
  const double t_scan = msSince(t0);
  const auto t1 = Clock::now();
  if (s.cloud.empty()) throw sp::Error(sp::ErrorKind::usage, "the simulated scan saw nothing: check --offset");
  sp::PointCloud out = s.cloud;
  out.labels.clear();  // a scan file carries geometry only; labels go to the truth folder
  sp::writeCloud(a.output, out, outputOptions(a.encoding, a.output_units));
  if (!a.profiles.empty()) sp::writeFileAtomic(a.profiles, sp::encodeProfiles(s.profiles));
  if (!a.truth.empty()) writeTruth(a.truth, part, s, a);
  if (a.quiet) return;
  printStages({{"scan", t_scan, s.profiles.size(), s.cloud.size(),
                fmt::format("{}: {} part, {} belt, {} outliers, {} dropped", part.name, s.part_points, s.belt_points,
                            s.outlier_points, s.dropped)},
               {"write", msSince(t1), s.cloud.size(), s.cloud.size(), a.output}});
  fmt::print("assemble the profiles with: --sensor-height {} --speed {} --rate {}\n", a.scanner.sensor_height_mm, a.speed,
             a.speed / a.scanner.frame_pitch_mm);
}

// ---- preprocess ------------------------------------------------------------------------------
struct PreprocessArgs {
  std::string input, output, units = "mm", background = "none", crop, encoding, output_units = "mm";
  sp::PreprocessOptions options;
  bool no_sor = false, quiet = false;
};
void runPreprocess(PreprocessArgs a) {
  parseBackground(a.background, a.options.background);
  if (!a.crop.empty()) {
    const auto v = parseList(a.crop, 6, "--crop (xmin,ymin,zmin,xmax,ymax,zmax)");
    a.options.crop = sp::Aabb{Eigen::Vector3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])),
                              Eigen::Vector3f(static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5]))};
  }
  a.options.sor = !a.no_sor;
  a.options.validate();
  if (!sp::formatFromExtension(a.output))
    usageError(fmt::format("{}: cannot tell the output format from the extension; use .ply, .pcd or .xyz", a.output));
  auto t0 = Clock::now();
  const auto in = sp::readFile(a.input, {sp::parseUnits(a.units)});
  std::vector<sp::StageReport> stages{{"read", msSince(t0), in.declared_points, in.cloud.size(),
                                       in.dropped_non_finite ? fmt::format("{} non-finite dropped", in.dropped_non_finite)
                                                             : std::string(sp::toString(in.format))}};
  sp::PreprocessResult r = sp::preprocess(in.cloud, a.options);
  stages.insert(stages.end(), r.stages.begin(), r.stages.end());
  t0 = Clock::now();
  sp::writeCloud(a.output, r.cloud, outputOptions(a.encoding, a.output_units));
  stages.push_back({"write", msSince(t0), r.cloud.size(), r.cloud.size(), a.output});
  if (!a.quiet) printStages(stages);
  for (const auto& w : r.warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
}

// ---- spray model flags (plan and simulate) ------------------------------------------------------
struct SprayArgs {
  std::string model, axes;
  double radius = 0, beta = 0, beta1 = 0, beta2 = 0, rate = 0;
  CLI::App* cmd = nullptr;
};

void addSprayOptions(CLI::App* c, SprayArgs& s) {
  s.cmd = c;
  c->add_option("--model,--spray-model", s.model, "deposition footprint: beta (default) or double-beta")
      ->check(CLI::IsMember({"beta", "double-beta"}));
  c->add_option("--spray-radius", s.radius, "beta footprint radius R at the standoff, mm (default 125)");
  c->add_option("--beta", s.beta, "beta footprint exponent, 1-20 (default 2.5)");
  c->add_option("--spray-axes", s.axes, "double-beta semi-axes A,B: across and along the pass, mm (default 125,125)");
  c->add_option("--beta1", s.beta1, "double-beta exponent across the pass (default 2.5)");
  c->add_option("--beta2", s.beta2, "double-beta exponent along the pass (default 2.5)");
  c->add_option("--deposition-rate", s.rate, "dry-film volume the gun lays down, ml/min (default 60)");
}

void applySprayArgs(const SprayArgs& s, sp::SprayModel& m) {
  auto given = [&](const char* f) { return s.cmd->count(f) > 0; };
  if (given("--model")) m.kind = sp::parseSprayModelKind(s.model).value();  // CLI11 checked the name
  if (given("--spray-radius")) m.radius_mm = s.radius;
  if (given("--beta")) m.beta = s.beta;
  if (given("--spray-axes")) {
    const auto v = parseList(s.axes, 2, "--spray-axes (A across, B along, mm)");
    m.semi_axis_y_mm = v[0], m.semi_axis_x_mm = v[1];
  }
  if (given("--beta1")) m.beta1 = s.beta1;
  if (given("--beta2")) m.beta2 = s.beta2;
  if (given("--deposition-rate")) m.deposition_rate_ml_min = s.rate;
  m.validate();
}

void printCoating(const sp::CoatingResult& c, const sp::SprayModel& m) {
  fmt::print("{:<10} {:>9} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>12}\n", "film", "mean um", "std um", "CV %", "min um", "max um",
             "+-10 %", "<50 %", "area mm2");
  for (const auto& [name, f] :
       {std::pair<const char*, const sp::CoatingFigures&>{"surface", c.surface}, {"interior", c.interior_figures}})
    if (f.points == 0)  // no figure over an empty set
      fmt::print("{:<10} {:>9} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>12}\n", name, "–", "–", "–", "–", "–", "–", "–", "–");
    else
      fmt::print("{:<10} {:>9.2f} {:>8.2f} {:>7} {:>8.2f} {:>8.2f} {:>8.1f} {:>8.1f} {:>12.0f}\n", name, f.mean_um, f.std_um,
                 f.mean_um > 0 ? fmt::format("{:.2f}", 100 * f.cv) : "–", f.min_um, f.max_um, 100 * f.within_10pct,
                 100 * f.below_50pct, f.area_mm2);
  fmt::print(
      "{} footprint, {} ml/min; reference {:.2f} um; interior beyond {:.1f} mm of the rim; paint sprayed {:.2f} ml, "
      "on the part {:.2f} ml ({} %), gun on {:.2f} s\n",
      sp::toString(m.kind), m.deposition_rate_ml_min, c.surface.reference_um, c.interior_distance_mm, c.sprayed_volume_mm3 / 1000,
      c.deposited_volume_mm3 / 1000,
      c.sprayed_volume_mm3 > 0 ? fmt::format("{:.1f}", 100 * c.deposited_volume_mm3 / c.sprayed_volume_mm3) : "–",
      c.spray_time_s);
}

// Writes the cloud with its `thickness` property (µm) and, when asked, the PNG map.
void writeCoatingOutputs(const sp::PointCloud& cloud, const sp::CoatingResult& c, const sp::ToolPath& path,
                         const std::string& ply, const std::string& png, std::vector<sp::StageReport>& stages) {
  const auto t0 = Clock::now();
  if (!ply.empty()) {
    sp::PointCloud out = cloud;
    out.scalars.erase(std::remove_if(out.scalars.begin(), out.scalars.end(), [](const auto& f) { return f.name == "thickness"; }),
                      out.scalars.end());
    out.scalars.push_back({"thickness", c.thickness_um});
    sp::writeCloud(ply, out);
  }
  if (!png.empty()) {
    sp::HeatmapOptions h;
    h.reference_um = c.surface.reference_um;
    const std::vector<std::uint8_t> bytes = sp::encodePng(sp::renderHeatmap(cloud, c.thickness_um, path, h));
    sp::writeFileAtomic(png, std::string(bytes.begin(), bytes.end()));
  }
  if (!ply.empty() || !png.empty())
    stages.push_back({"write film", msSince(t0), cloud.size(), cloud.size(),
                      ply.empty()   ? png
                      : png.empty() ? ply
                                    : ply + ", " + png});
}

// ---- synth-line -------------------------------------------------------------------------------
struct SynthLineArgs {
  std::string output, truth, names, dropped, format;
  sp::LineStreamOptions o;
  bool quiet = false;
};

// csv or binary: as given, else from the extension (.spf or .bin: binary).
sp::FrameDecoder::Format streamFormat(const std::string& given, const std::string& file) {
  if (given == "binary") return sp::FrameDecoder::Format::binary;
  if (given == "csv") return sp::FrameDecoder::Format::csv;
  const std::string ext = fs::path(file).extension().string();
  return ext == ".spf" || ext == ".bin" ? sp::FrameDecoder::Format::binary : sp::FrameDecoder::Format::csv;
}

void runSynthLine(SynthLineArgs a) {
  const auto t0 = Clock::now();
  if (!a.names.empty()) {
    std::stringstream ss(a.names);
    for (std::string n; std::getline(ss, n, ',');) a.o.names.push_back(n);
  }
  if (!a.dropped.empty()) {  // FROM-TO,FROM-TO frame counter ranges, TO excluded
    std::stringstream ss(a.dropped);
    for (std::string r; std::getline(ss, r, ',');) {
      const auto dash = r.find('-');
      if (dash == std::string::npos) usageError(fmt::format("--drop-frames: '{}' is not FROM-TO", r));
      const auto v = parseList(r.substr(0, dash) + "," + r.substr(dash + 1), 2, "--drop-frames");
      a.o.dropped_frames.emplace_back(static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[1]));
    }
  }
  // Frame by frame into a temporary file beside the output, renamed at the end: a long stream
  // (a 200-part soak is ~2.3 GB in binary) never sits in memory.
  sp::LineGenerator g(a.o);
  const bool binary = streamFormat(a.format, a.output) == sp::FrameDecoder::Format::binary;
  const fs::path tmp = a.output + ".part";
  std::size_t samples = 0;
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw sp::Error(sp::ErrorKind::output, fmt::format("cannot write {}", tmp.string()));
    if (!binary) out << "frame,x,z\n";
    sp::ProfileFrame f;
    std::vector<sp::ProfileSample> rows;
    while (g.next(f.counter, f.samples)) {
      samples += f.samples.size();
      if (binary) {
        out << sp::encodeFrame(f);
      } else {
        rows.clear();
        for (const auto& s : f.samples) rows.push_back({f.counter, s.x(), s.y()});
        std::string text = sp::encodeProfiles(rows);
        text.erase(0, text.find('\n') + 1);  // its header: written once above
        out << text;
      }
    }
    out.flush();
    if (!out) throw sp::Error(sp::ErrorKind::output, fmt::format("cannot write {} (disk full?)", tmp.string()));
  }
  fs::rename(tmp, a.output);
  if (!a.truth.empty()) {
    nlohmann::json parts = nlohmann::json::array();
    for (const auto& p : g.parts())
      parts.push_back({{"name", p.name},
                       {"yaw_deg", p.yaw_deg},
                       {"centre_mm", {p.part_to_base.translation().x(), p.part_to_base.translation().y()}},
                       {"min_mm", {p.min.x(), p.min.y()}},
                       {"max_mm", {p.max.x(), p.max.y()}}});
    const nlohmann::json j = {{"frames", g.frames()},
                              {"pitch_mm", a.o.pitch_mm},
                              {"sensor_height_mm", a.o.sensor_height_mm},
                              {"belt_width_mm", a.o.belt_width_mm},
                              {"parts", std::move(parts)}};
    sp::writeFileAtomic(a.truth, j.dump(2) + "\n");
  }
  if (a.quiet) return;
  printStages({{"synth-line", msSince(t0), g.parts().size(), samples,
                fmt::format("{} parts, {} frames, pitch {} mm, {}", g.parts().size(), g.frames(), a.o.pitch_mm,
                            binary ? "binary frames" : "profile CSV")}});
}

// ---- line -------------------------------------------------------------------------------------
struct LineArgs {
  std::string config;
  bool quiet = false;
};

// SIGINT and SIGTERM are blocked in every thread and taken by one waiting thread, which asks the
// run to stop: the part in hand is finished, the log closed, and the exit code is 0.
void runLineCommand(const LineArgs& a) {
  const sp::LineConfig c = sp::parseLineConfig(sp::readAll(a.config), fs::path(a.config).parent_path());
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::stop_source stop;
  std::jthread signals([&](std::stop_token done) {
    const timespec wait{0, 200'000'000};
    while (!done.stop_requested()) {
      siginfo_t info;
      const int sig = sigtimedwait(&set, &info, &wait);
      if (sig == SIGINT || sig == SIGTERM) {
        fmt::print(stderr, "spraypath: {}: finishing the parts in hand, then stopping\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
        stop.request_stop();
      }
    }
  });
  std::function<void(const std::string&)> echo;
  if (!a.quiet && c.output.events != "-")
    echo = [](const std::string& line) {
      const auto j = nlohmann::json::parse(line);
      const std::string ev = j["event"];
      if (ev == "part_planned")
        fmt::print("part {:>6}: {} passes, {} waypoints, plan {:.1f} ms, latency {:.1f} ms -> {}\n",
                   j["part"].get<std::uint64_t>(), j["passes"].get<std::size_t>(), j["waypoints"].get<std::size_t>(),
                   j["ms"].get<double>(), j["latency_ms"].get<double>(), j["folder"].get<std::string>());
      else if (ev == "part_failed")
        fmt::print(stderr, "spraypath: warning: part {} not planned: {}\n", j["part"].get<std::uint64_t>(),
                   j["error"].get<std::string>());
      else if (ev == "line_started")
        fmt::print("line: {} ({}), parts into {}\n", j["source"].get<std::string>(), j["format"].get<std::string>(),
                   j["folder"].get<std::string>());
      else if (ev != "part_started" && ev != "part_completed" && ev != "parts_joined" && ev != "line_finished" &&
               ev != "source_ended")
        fmt::print("{}\n", line);  // faults and stops, as logged
      std::fflush(stdout);
    };
  const sp::LineSummary s = sp::runLine(c, stop.get_token(), echo);
  signals.request_stop();
  if (!a.quiet)
    fmt::print(
        "{} parts planned, {} unsafe (no program), {} failed, {} unfinished; {} frames ({} dropped), {} garbled; log: {}\n",
        s.planned, s.unsafe, s.failed, s.unfinished, s.stats.frames, s.stats.dropped_frames, s.garbled,
        (c.output.events.empty() ? c.output.folder / "events.jsonl" : c.output.events).string());
}

// ---- replay -----------------------------------------------------------------------------------
struct ReplayArgs {
  std::string input, to, format;
  double rate = 500;
  bool quiet = false;
};

// Plays a recorded stream to a TCP listener (a `spraypath line` with source.listen) frame by frame
// at the frame rate, as a line sensor would: binary frames on the wire.
void runReplay(const ReplayArgs& a) {
  if (!(a.rate > 0)) usageError("--rate must be > 0 Hz");
  const auto colon = a.to.rfind(':');
  if (colon == std::string::npos) usageError(fmt::format("--to: '{}' is not HOST:PORT", a.to));
  const std::string host = a.to.substr(0, colon);
  const int port = static_cast<int>(parseList(a.to.substr(colon + 1), 1, "--to port")[0]);
  std::ifstream in(a.input, std::ios::binary);
  if (!in) throw sp::Error(sp::ErrorKind::bad_input, fmt::format("cannot open {}", a.input));
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res) != 0 || !res)
    usageError(fmt::format("--to: cannot resolve '{}'", host));
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {  // the listener may start after us: 10 s of tries
    fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (connect(fd, res->ai_addr, res->ai_addrlen) != 0)
      close(fd), fd = -1, std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  freeaddrinfo(res);
  if (fd < 0) throw sp::Error(sp::ErrorKind::output, fmt::format("cannot connect to {}", a.to));
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sp::FrameDecoder dec(streamFormat(a.format, a.input));
  std::optional<std::int64_t> first;
  Clock::time_point start;
  std::size_t sent = 0;
  std::string chunk(1 << 20, '\0');
  auto send = [&](std::vector<sp::ProfileFrame> frames) {
    for (const auto& f : frames) {
      if (!first) first = f.counter, start = Clock::now();
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(static_cast<double>(f.counter - *first) / a.rate)));
      const std::string bytes = sp::encodeFrame(f);
      for (std::size_t at = 0; at < bytes.size();) {
        const ssize_t n = ::send(fd, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
        if (n <= 0)
          throw sp::Error(sp::ErrorKind::output,
                          fmt::format("{}: the listener closed the connection after {} frames", a.to, sent));
        at += static_cast<std::size_t>(n);
      }
      ++sent;
    }
  };
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    send(dec.feed(std::string_view(chunk.data(), static_cast<std::size_t>(in.gcount()))));
  }
  send(dec.finish());
  close(fd);
  if (!a.quiet)
    fmt::print("replayed {} frames to {} at {} Hz in {:.1f} s ({} garbled skipped)\n", sent, a.to, a.rate, msSince(start) / 1000,
               dec.garbled());
}

// ---- robot program flags (export and plan --export) -------------------------------------------
struct ExportArgs {
  std::string format, work_frame, tool_frame, home, gun, name;
  double speed = 0, travel = 0, zone = 0, clearance = 0;
  std::size_t max_targets = 0;
  CLI::App* cmd = nullptr;
};

void addExportOptions(CLI::App* c, ExportArgs& e, const char* format_flag) {
  e.cmd = c;
  c->add_option(format_flag, e.format, "robot program: rapid, krl, urscript, fanuc-ls, poses-yaml or csv")
      ->check(CLI::IsMember({"rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv"}));
  c->add_option("--work-frame", e.work_frame,
                "spraypath's base frame in the robot base: X,Y,Z,RX,RY,RZ (mm, degrees, R = Rz Ry Rx)");
  c->add_option("--tool-frame", e.tool_frame, "gun tip in the robot flange frame: X,Y,Z,RX,RY,RZ (mm, degrees)");
  c->add_option("--speed", e.speed, "spray speed, mm/s (default: the tool path's speeds)");
  c->add_option("--travel-speed", e.travel, "approach, retract and moves between passes, mm/s (default 500)");
  c->add_option("--zone", e.zone, "blending, mm (default 5; 0: exact stops)");
  c->add_option("--gun-out", e.gun, "gun signal: RAPID name (default doGun), KRL $OUT / FANUC DO number (1), UR output (0)");
  c->add_option("--clearance", e.clearance, "approach and retract distance back along the spray axis, mm (default 100)");
  c->add_option("--home", e.home, "home pose in the work frame X,Y,Z,RX,RY,RZ (default: above the path, gun down)");
  c->add_option("--name", e.name, "program name (default: the output file's stem)");
  c->add_option("--max-targets", e.max_targets, "targets per KRL module / FANUC program before splitting (default 2000 / 1000)");
}

sp::Frame6 parseFrame(const std::string& text, const char* flag) {
  const auto v = parseList(text, 6, flag);
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

// The export options the flags give (the program name defaults to the output's stem).
sp::ExportOptions exportOptions(const ExportArgs& e, const std::string& output) {
  auto given = [&](const char* f) { return e.cmd->count(f) > 0; };
  sp::ExportOptions o;
  o.format = sp::parseProgramFormat(e.format).value();  // CLI11 checked the name
  if (given("--work-frame")) o.work_frame = parseFrame(e.work_frame, "--work-frame");
  if (given("--tool-frame")) o.tool_frame = parseFrame(e.tool_frame, "--tool-frame");
  if (given("--home")) o.home = parseFrame(e.home, "--home");
  if (given("--speed")) o.speed_mm_s = e.speed;
  if (given("--travel-speed")) o.travel_speed_mm_s = e.travel;
  if (given("--zone")) o.zone_mm = e.zone;
  if (given("--gun-out")) o.gun_output = e.gun;
  if (given("--clearance")) o.clearance_mm = e.clearance;
  if (given("--max-targets")) o.max_targets = e.max_targets;
  if (given("--name")) {
    o.name = e.name;
  } else {  // the output's stem, made a valid name
    std::string n;
    for (char c : fs::path(output).stem().string()) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    if (n.empty() || !std::isalpha(static_cast<unsigned char>(n[0]))) n = "sp_" + n;
    o.name = n.substr(0, 20);
  }
  o.validate();
  return o;
}

// Writes the program: the main file at `output`, the others (KRL .dat, split modules) beside it.
void writeProgram(const sp::ToolPath& path, double speed, const sp::ExportOptions& o, const std::string& output,
                  std::vector<sp::StageReport>& stages, bool quiet) {
  const auto t0 = Clock::now();
  const sp::ExportResult r = sp::exportProgram(path, speed, o);
  const fs::path dir = fs::path(output).parent_path();
  for (std::size_t i = 0; i < r.files.size(); ++i)
    sp::writeFileAtomic(i == 0 ? fs::path(output) : dir / r.files[i].name, r.files[i].text);
  stages.push_back({"robot program", msSince(t0), path.waypointCount(), r.motions,
                    fmt::format("{} ({} file(s), {} module(s), {} gun switches)", sp::toString(o.format), r.files.size(),
                                r.modules, r.gun_switches)});
  if (!quiet)
    fmt::print("robot program ({}): {}{}\n", sp::toString(o.format), output,
               r.files.size() > 1 ? fmt::format(" and {} more file(s) beside it", r.files.size() - 1) : "");
}

// ---- export -----------------------------------------------------------------------------------
struct ExportCommandArgs {
  std::string toolpath, output, cloud, units;
  bool quiet = false;
  ExportArgs e;
  CLI::App* cmd = nullptr;
};

void runExport(const ExportCommandArgs& a) {
  std::vector<sp::StageReport> stages;
  auto t0 = Clock::now();
  const sp::ToolPathDocument doc = sp::readToolPath(a.toolpath);
  stages.push_back({"read", msSince(t0), doc.path.waypointCount(), doc.path.waypointCount(), a.toolpath});
  if (doc.path.safe && !*doc.path.safe)
    throw sp::Error(sp::ErrorKind::unsafe, fmt::format("{}: the tool path failed its clearance check (\"safe\": false, see its "
                                                       "\"safety\" block): no robot program is written for it",
                                                       a.toolpath));
  const sp::ExportOptions o = exportOptions(a.e, a.output);
  // The clearance of the program's own motions (its approach, home and travel may differ from the
  // plan's), against what the plan's clearance stage kept clear of in the scan it was planned on.
  const std::string cloud_file = !a.cloud.empty() ? a.cloud : doc.source.file;
  if (cloud_file.empty() || !fs::exists(cloud_file))
    throw sp::Error(sp::ErrorKind::bad_input,
                    fmt::format("{}: the clearance check needs the scan the path was planned on ({}): give it with --cloud FILE",
                                a.toolpath, cloud_file.empty() ? "the tool path names none" : "'" + cloud_file + "' not found"));
  t0 = Clock::now();
  const std::string units = a.cmd->count("--input-units") ? a.units : doc.source.units;
  const auto in = sp::readFile(cloud_file, {sp::parseUnits(units)});
  const sp::PointCloud cloud = sp::clearanceObstacles(surfaceOf(in, doc.options.mesh, nullptr), doc.options);
  const Eigen::Vector3d up = doc.path.travel ? doc.path.travel->up : Eigen::Vector3d::UnitZ();
  const double spacing = doc.point_spacing_mm > 0 ? doc.point_spacing_mm : sp::medianSpacing(sp::KdTree(cloud.points));
  const sp::Obstacles obstacles(cloud.points, up, doc.belt, doc.options.clearance.cellFor(spacing));
  const auto motions = sp::motionList(doc.path, doc.options.gun_speed_mm_s, o);
  const sp::ClearanceResult c = sp::checkMotions(obstacles, motions, doc.options.minClearance());
  stages.push_back(
      {"clearance", msSince(t0), c.motions, c.violations(),
       fmt::format("min {:.1f} mm of {:.1f} required, against {}", c.closest.clearance_mm, c.required_mm, cloud_file)});
  if (!c.safe)
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("unsafe program: {} of {} motions come closer than {:.1f} mm to the part; "
                                "first: {}; no program written",
                                c.violations(), c.motions, c.required_mm, c.problems.empty() ? "-" : c.problems.front()));
  writeProgram(doc.path, doc.options.gun_speed_mm_s, o, a.output, stages, a.quiet);
  if (!a.quiet) printStages(stages);
}

// ---- report -------------------------------------------------------------------------------------
void writeReport(const sp::PointCloud& cloud, const std::vector<float>& thickness, const sp::ToolPath& path,
                 const std::string& parameters, const std::string& coating, const std::string& source, std::size_t max_points,
                 const std::string& output, std::vector<sp::StageReport>& stages) {
  const auto t0 = Clock::now();
  sp::ReportOptions ro;
  if (max_points) ro.max_points = max_points;
  ro.title = "spraypath: " + fs::path(source).filename().string();
  const std::string html = sp::reportHtml(cloud, thickness, path, {parameters, coating, source}, ro);
  sp::writeFileAtomic(output, html);
  stages.push_back({"report", msSince(t0), cloud.size(), std::min(cloud.size(), ro.max_points),
                    fmt::format("{} ({:.1f} MB)", output, static_cast<double>(html.size()) / 1e6)});
}

struct ReportArgs {
  std::string input, toolpath, thickness, output, units = "mm";
  std::size_t max_points = 0;
  bool quiet = false;
  CLI::App* cmd = nullptr;
};

void runReport(const ReportArgs& a) {
  std::vector<sp::StageReport> stages;
  auto t0 = Clock::now();
  const std::string text = sp::readAll(a.toolpath);
  const sp::ToolPathDocument doc = sp::parseToolPath(text, a.toolpath);
  const auto j = nlohmann::json::parse(text);
  const std::string parameters = j.contains("parameters") ? j["parameters"].dump() : "{}";
  std::string coating = j.contains("coating") ? j["coating"].dump() : "";
  sp::PointCloud cloud;
  std::vector<float> thickness;
  if (!a.thickness.empty()) {  // the coated cloud itself, with its thickness property
    auto t = sp::readFile(a.thickness);
    const auto f =
        std::find_if(t.cloud.scalars.begin(), t.cloud.scalars.end(), [](const auto& s) { return s.name == "thickness"; });
    if (f == t.cloud.scalars.end())
      throw sp::Error(sp::ErrorKind::bad_input,
                      fmt::format("{}: no 'thickness' property (write it with spraypath simulate -o)", a.thickness));
    thickness = f->values;
    cloud = std::move(t.cloud);
  } else {
    const std::string units = a.cmd->count("--input-units") ? a.units : doc.source.units;
    const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
    const auto& pre = doc.options.preprocess;
    const sp::PointCloud surface = surfaceOf(in, doc.options.mesh, nullptr);
    cloud = pre.enabled() ? sp::preprocess(surface, pre).cloud : surface;
  }
  sp::ToolPath path = doc.path;
  stages.push_back({"read", msSince(t0), cloud.size(), cloud.size(), a.toolpath});
  writeReport(cloud, thickness, path, parameters, coating, a.input, a.max_points, a.output, stages);
  if (!a.quiet) {
    printStages(stages);
    fmt::print("report: {}\n", a.output);
  }
}

// ---- plan -------------------------------------------------------------------------------------
struct PlanArgs {
  std::string input, output, csv, config, units = "mm";
  std::string pass_direction, background, slice_band, edges;
  std::string interval, thickness_out, png;
  std::string edge_offset, part;
  double edge_tilt = 0, hole_offset = 0, tolerance = 0, target = 0;
  double mesh_spacing = 0, standoff = 0, gun_speed = 0, margin = 0, min_clearance = 0, min_coverage = 0, voxel = 0, knots = 0,
         step = 0, smoothing = 0;
  int normal_k = 0;
  bool sor = false, quiet = false, print_config = false, simulate = false, occlusion = false;
  SprayArgs spray;
  ExportArgs program;
  std::string program_out, report;
  CLI::App* cmd = nullptr;
  [[nodiscard]] bool given(const char* flag) const { return cmd->count(flag) > 0; }
};

sp::PlanOptions planOptions(const PlanArgs& a, std::string& units) {
  sp::PlanOptions o;
  if (!a.config.empty()) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(sp::readAll(a.config));
    } catch (const nlohmann::json::exception& e) {
      throw sp::Error(sp::ErrorKind::usage, fmt::format("{}: not valid JSON ({})", a.config, e.what()));
    }
    if (j.is_object() && j.contains("input_units")) {
      if (!j["input_units"].is_string()) usageError(fmt::format("{}: 'input_units' must be \"mm\" or \"m\"", a.config));
      units = j["input_units"].get<std::string>();
      (void)sp::parseUnits(units);
      j.erase("input_units");
    }
    try {
      o = sp::planOptionsFromJson(j.dump(), o);
    } catch (const sp::Error& e) {
      throw sp::Error(sp::ErrorKind::usage, fmt::format("{}: {}", a.config, e.what()));
    }
  }
  if (a.given("--input-units")) units = a.units;
  if (a.given("--path-interval")) {
    if (a.interval == "auto")
      o.auto_interval = true;
    else
      o.auto_interval = false, o.slice.interval_mm = parseList(a.interval, 1, "--path-interval (mm or auto)")[0];
  }
  if (a.given("--uniformity-tolerance")) o.spacing.tolerance = a.tolerance;
  if (a.given("--target-thickness")) o.target_thickness_um = a.target;
  applySprayArgs(a.spray, o.spray);
  if (a.given("--simulate")) o.simulate = a.simulate;
  if (!a.thickness_out.empty() || !a.png.empty()) o.simulate = true;
  if (a.given("--occlusion")) o.coating.occlusion = a.occlusion;
  if (a.given("--standoff")) o.pose.standoff_mm = a.standoff;
  if (a.given("--gun-speed")) o.gun_speed_mm_s = a.gun_speed;
  if (a.given("--margin")) o.margin_mm = a.margin;
  if (a.given("--min-clearance")) o.min_clearance_mm = a.min_clearance;
  if (a.given("--min-coverage")) o.min_coverage = a.min_coverage;
  if (a.given("--mesh-spacing")) o.mesh.spacing_mm = a.mesh_spacing;
  if (a.given("--part")) {
    if (a.part == "all")
      o.part = 0;
    else if (a.part == "largest")
      o.part = 1;
    else {
      const double n = parseList(a.part, 1, "--part (all, largest or a part number)")[0];
      if (!(n >= 1) || n != std::floor(n))
        usageError(fmt::format("--part must be all, largest or a part number >= 1, got {}", a.part));
      o.part = static_cast<std::size_t>(n);
    }
  }
  if (a.given("--voxel")) o.preprocess.voxel_mm = a.voxel;
  if (a.given("--sor")) o.preprocess.sor = a.sor;
  if (a.given("--knot-spacing")) o.spline.knot_spacing_mm = a.knots;
  if (a.given("--step")) o.spline.step_mm = a.step;
  if (a.given("--normal-smoothing")) o.pose.normal_smoothing_mm = a.smoothing;
  if (a.given("--normal-k")) o.normals.k = a.normal_k;
  if (a.given("--slice-band")) o.slice.band = a.slice_band == "paper" ? sp::BandMode::paper : sp::BandMode::adaptive;
  if (a.given("--pass-direction")) {
    if (a.pass_direction == "paper")
      o.frame.direction = sp::PassDirection::paper;
    else if (a.pass_direction == "long")
      o.frame.direction = sp::PassDirection::longest;
    else {
      o.frame.direction = sp::PassDirection::angle;
      o.frame.angle_deg = parseList(a.pass_direction, 1, "--pass-direction (paper, long or degrees)")[0];
    }
  }
  if (a.given("--background")) parseBackground(a.background, o.preprocess.background);
  if (a.given("--edges")) o.edges.mode = sp::parseEdgeMode(a.edges).value();  // CLI11 checked the name
  if (a.given("--edge-tilt")) o.edges.tilt_deg = a.edge_tilt;
  if (a.given("--edge-offset")) {
    if (a.edge_offset == "auto")
      o.edges.offset_mm.reset();
    else
      o.edges.offset_mm = parseList(a.edge_offset, 1, "--edge-offset (mm or auto)")[0];
  }
  if (a.given("--edge-hole-offset")) o.edges.hole_offset_mm = a.hole_offset;
  o.validate();
  return o;
}

void runPlan(const PlanArgs& a) {
  std::string units = "mm";
  const sp::PlanOptions o = planOptions(a, units);
  if (a.print_config) {
    auto j = nlohmann::json::parse(sp::planOptionsToJson(o));
    j["input_units"] = units;
    fmt::print("{}\n", j.dump(2));
    return;
  }
  if (a.input.empty()) usageError("plan needs an INPUT cloud (or --print-config)");
  std::string output = a.output;
  if (output.empty()) output = (fs::path(a.input).parent_path() / fs::path(a.input).stem()).string() + ".toolpath.json";
  if (a.cmd->count("--export") && a.cmd->count("--format")) usageError("--export is the old name of --format: give one of them");
  const bool program = !a.program.format.empty() || !a.program_out.empty();
  if (program && (a.program.format.empty() || a.program_out.empty()))
    usageError("--format FORMAT and --program FILE go together (the robot program)");
  sp::PlanOptions po = o;
  std::optional<sp::ExportOptions> eo;
  if (program) eo = exportOptions(a.program, a.program_out), po.motion = eo->motion();  // the plan checks the program's moves
  auto t0 = Clock::now();
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  std::vector<sp::StageReport> first{
      {"read", msSince(t0), in.declared_points, in.cloud.size(), std::string(sp::toString(in.format))}};
  const sp::PointCloud surface = surfaceOf(in, po.mesh, &first);
  sp::PlanResult r = sp::plan(surface, po);
  r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
  t0 = Clock::now();
  const std::string doc = sp::toolPathToJson(r, o, {a.input, in.cloud.size(), units});
  sp::writeFileAtomic(output, doc);
  if (!a.csv.empty()) sp::writeFileAtomic(a.csv, sp::toolPathToCsv(r.path));
  r.path.stages.push_back({"write", msSince(t0), r.path.waypointCount(), r.path.waypointCount(), output});
  if (r.coating && (!a.thickness_out.empty() || !a.png.empty())) {
    writeCoatingOutputs(r.planned_cloud, *r.coating, r.path, a.thickness_out, a.png, r.path.stages);
  }
  const bool safe = !r.path.safe || *r.path.safe;
  if (eo && safe) writeProgram(r.path, r.gun_speed_mm_s, *eo, a.program_out, r.path.stages, a.quiet);
  if (!a.report.empty()) {
    const auto j = nlohmann::json::parse(doc);
    // The cloud the path was planned on: the input after the plan's preprocessing.
    const sp::PointCloud& planned = r.planned_cloud.empty() ? in.cloud : r.planned_cloud;
    writeReport(planned, r.coating ? r.coating->thickness_um : std::vector<float>{}, r.path, j["parameters"].dump(),
                r.coating ? j["coating"].dump() : "", a.input, 0, a.report, r.path.stages);
  }
  if (!safe) {
    for (const auto& w : r.path.warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
    const auto& c = r.clearance;
    throw sp::Error(
        sp::ErrorKind::unsafe,
        fmt::format("unsafe path: {} of {} motions come closer than {:.1f} mm to the part (closest {:.1f} mm, {} move "
                    "of pass {}); {} written with \"safe\": false for diagnosis, no robot program",
                    c.violations(), c.motions, c.required_mm, c.closest.clearance_mm, sp::toString(c.closest.role),
                    c.closest.pass + 1, output));
  }
  if (!a.quiet) {
    printStages(r.path.stages);
    if (r.coating) printCoating(*r.coating, o.spray);
    std::size_t edge = 0;
    for (const auto& p : r.path.passes) edge += p.kind == sp::PassKind::edge;
    fmt::print(
        "{} passes ({} surface, {} edge), {} waypoints, {} slice points; interval {:.3f} mm, gun {:.1f} mm/s; "
        "tool path: {}{}\n",
        r.path.passes.size(), r.path.passes.size() - edge, edge, r.path.waypointCount(), r.slice_points, r.interval_used_mm,
        r.gun_speed_mm_s, output, a.csv.empty() ? "" : ", csv: " + a.csv);
  }
  for (const auto& w : r.path.warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
}

// ---- simulate ---------------------------------------------------------------------------------
struct SimulateArgs {
  std::string input, toolpath, output, png, json, units = "mm";
  double gun_speed = 0, standoff = 0, target = 0, step = 0, depth = 0, interior = 0;
  bool occlusion = false, no_preprocess = false, quiet = false;
  SprayArgs spray;
  CLI::App* cmd = nullptr;
  [[nodiscard]] bool given(const char* flag) const { return cmd->count(flag) > 0; }
};

void runSimulate(const SimulateArgs& a) {
  std::vector<sp::StageReport> stages;
  auto t0 = Clock::now();
  const sp::ToolPathDocument doc = sp::readToolPath(a.toolpath);
  sp::PlanOptions o = doc.options;
  applySprayArgs(a.spray, o.spray);
  sp::CoatingOptions c = o.coating;
  c.gun_speed_mm_s = a.given("--gun-speed") ? a.gun_speed : o.gun_speed_mm_s;
  c.standoff_mm = a.given("--standoff") ? a.standoff : o.pose.standoff_mm;
  c.target_thickness_um = a.given("--target-thickness") ? a.target : o.target_thickness_um;
  if (a.given("--step")) c.step_mm = a.step;
  if (a.given("--depth")) c.depth_mm = a.depth;
  if (a.given("--interior-distance")) c.interior_distance_mm = a.interior;
  if (a.given("--occlusion")) c.occlusion = a.occlusion;
  c.validate();
  sp::ToolPath path = doc.path;
  if (a.given("--gun-speed"))
    for (auto& p : path.passes)
      for (auto& w : p.waypoints) w.speed_mm_s = 0;  // the given speed everywhere
  const std::string units = a.given("--input-units") ? a.units : doc.source.units;
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  stages.push_back({"read", msSince(t0), in.declared_points, in.cloud.size(), a.toolpath});
  // The same preprocessing as the plan, so the film lies on the cloud the path was planned on.
  const auto& pre = o.preprocess;
  const bool any_pre = !a.no_preprocess && pre.enabled();
  sp::PointCloud cloud;
  std::vector<std::string> warnings;
  sp::PointCloud surface = surfaceOf(in, o.mesh, &stages);  // a mesh sampled as the plan sampled it
  if (any_pre) {
    sp::PreprocessResult pr = sp::preprocess(surface, pre);
    stages.insert(stages.end(), pr.stages.begin(), pr.stages.end());
    warnings = std::move(pr.warnings);
    cloud = std::move(pr.cloud);
  } else {
    cloud = std::move(surface);
  }
  const sp::CoatingResult r = sp::simulateCoating(cloud, path, o.spray, c);
  stages.insert(stages.end(), r.stages.begin(), r.stages.end());
  warnings.insert(warnings.end(), r.warnings.begin(), r.warnings.end());
  writeCoatingOutputs(cloud, r, path, a.output, a.png, stages);
  if (!a.json.empty()) sp::writeFileAtomic(a.json, sp::coatingToJson(r, o.spray) + "\n");
  if (!a.quiet) {
    printStages(stages);
    printCoating(r, o.spray);
  }
  for (const auto& w : warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
}

}  // namespace

// A plan touches tens of MB of fresh arrays, and on a virtual machine each first touch of a 4 KiB
// page is a costly fault (a third of a 300 k-point plan's time, BENCHMARKS.md). glibc backs its
// heap with transparent huge pages when a tunable read at start-up asks it to, so the tool runs
// itself again once with that tunable, unless GLIBC_TUNABLES is set already (set it, even empty,
// to keep glibc's default). Where exec fails the tool carries on as it is.
void preferHugePages(char** argv) {
#ifdef __GLIBC__
  if (std::getenv("GLIBC_TUNABLES")) return;
  if (setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) == 0) execv("/proc/self/exe", argv);
#else
  (void)argv;
#endif
}

int main(int argc, char** argv) {
  preferHugePages(argv);
  CLI::App app{"spraypath: spray-painting robot paths from 3D scans of unknown workpieces"};
  app.require_subcommand(1);
  app.fallthrough();  // --threads and -q may also follow the subcommand
  app.set_version_flag("--version", "spraypath 0.1.0");
  int threads = 0;
  bool quiet = false;
  app.add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "print nothing but warnings and errors (line mode still writes its event log)");

  InfoArgs info;
  auto* c_info = app.add_subcommand("info", "print format, point count, bounding box and units of a cloud or mesh");
  c_info->add_option("file", info.input, "PLY, PCD, XYZ/CSV/TXT, STL or OBJ file")->required();
  c_info->add_option("--input-units", info.units, "units of the file: mm or m")->check(CLI::IsMember({"mm", "m"}));

  AssembleArgs as;
  auto* c_asm = app.add_subcommand("assemble", "line-laser profiles (CSV frame,x,z) to a cloud (paper eq. 1-2)");
  c_asm->add_option("profiles", as.input, "profile CSV: frame,x,z with z the range down from the sensor")->required();
  c_asm->add_option("-o,--output", as.output, "output cloud (.ply, .pcd, .xyz)")->required();
  c_asm->add_option("--sensor-height", as.scan.sensor_height_mm, "h: sensor above the belt, mm")->default_val(600);
  c_asm->add_option("--speed", as.scan.speed_mm_s, "v: conveyor speed, mm/s")->default_val(100);
  c_asm->add_option("--rate", as.scan.rate_hz, "f: frame rate, Hz")->default_val(100);
  c_asm->add_option("--pitch", as.scan.pitch_mm_per_frame, "encoder pitch, mm per frame (replaces v/f)");
  c_asm->add_option("--extrinsic", as.extrinsic, "4x4 sensor-to-base matrix, 16 numbers row-major or a file");
  c_asm->add_option("--min-range", as.scan.min_range_mm, "ranges below this are invalid, mm");
  c_asm->add_option("--max-range", as.scan.max_range_mm, "ranges above this are invalid, mm (0: none)");

  SynthArgs sy;
  auto* c_syn = app.add_subcommand("synth", "simulate a line-laser scan of a synthetic part or a mesh");
  c_syn->add_option("part", sy.part, "door, holes, curved, raised, saddle, lshape, or a mesh file (PLY/STL/OBJ)")->required();
  c_syn->add_option("-o,--output", sy.output, "scanned cloud (.ply, .pcd, .xyz)")->required();
  c_syn->add_option("--yaw", sy.scanner.yaw_deg, "part rotation on the belt, degrees");
  c_syn->add_option("--offset", sy.offset, "part centre X,Y on the belt, mm");
  c_syn->add_option("--pitch", sy.pitch, "sample spacing across and along the belt, mm")->default_val(1.0);
  c_syn->add_option("--speed", sy.speed, "conveyor speed, mm/s")->default_val(100);
  c_syn->add_option("--rate", sy.rate, "frame rate, Hz (default: speed / pitch)");
  c_syn->add_option("--sensor-height", sy.scanner.sensor_height_mm, "sensor above the belt, mm")->default_val(600);
  c_syn->add_option("--noise", sy.scanner.noise_mm, "Gaussian range noise sigma, mm");
  c_syn->add_option(
      "--outliers", sy.scanner.air_outliers,
      "fraction of outliers round the part (reflections in its box grown 50 mm, streaks off the rims, blobs on the belt)");
  c_syn->add_option("--range-outliers", sy.scanner.outliers, "fraction of samples displaced 3-150 mm in range");
  c_syn->add_option("--dropouts", sy.scanner.dropouts, "fraction of samples with no return");
  c_syn->add_flag("--background", sy.scanner.background, "also return the belt around the part");
  c_syn->add_option("--margin", sy.scanner.margin_mm, "belt margin scanned around the part, mm")->default_val(30);
  c_syn->add_option("--seed", sy.scanner.seed, "random seed")->default_val(1);
  c_syn->add_option("--mesh-units", sy.mesh_units, "units of a mesh file: mm or m")->check(CLI::IsMember({"mm", "m"}));
  c_syn->add_option("--profiles", sy.profiles, "also write the raw profiles as CSV (frame,x,z)");
  c_syn->add_option("--truth", sy.truth, "folder for ground truth: part.json (rims, placement), labels.txt, mesh.ply");

  PreprocessArgs pp;
  auto* c_pre = app.add_subcommand("preprocess", "clean a scan: background, crop, voxel grid, outlier removal");
  c_pre->add_option("input", pp.input, "input cloud")->required();
  c_pre->add_option("-o,--output", pp.output, "output cloud (.ply, .pcd, .xyz)")->required();
  c_pre->add_option("--input-units", pp.units, "units of the input: mm or m")->check(CLI::IsMember({"mm", "m"}));
  c_pre->add_option("--background", pp.background, "belt removal: auto (RANSAC), none, or a plane height in mm")
      ->default_val("none");
  c_pre
      ->add_option("--background-tolerance", pp.options.background.tolerance_mm, "points this close above the plane are belt, mm")
      ->default_val(3.0);
  c_pre->add_option("--crop", pp.crop, "crop box xmin,ymin,zmin,xmax,ymax,zmax, mm");
  c_pre->add_option("--voxel", pp.options.voxel_mm, "voxel edge for downsampling, mm (0: off)")->default_val(0);
  c_pre->add_option("--sor-k", pp.options.sor_options.k, "statistical outlier removal: neighbours")->default_val(16);
  c_pre->add_option("--sor-std", pp.options.sor_options.std_ratio, "statistical outlier removal: std ratio")->default_val(2.0);
  c_pre->add_flag("--no-sor", pp.no_sor, "skip statistical outlier removal");
  c_pre->add_option("--radius", pp.options.radius.radius_mm, "radius outlier removal radius, mm (0: off)")->default_val(0);
  c_pre->add_option("--radius-min", pp.options.radius.min_neighbors, "radius outlier removal: neighbours needed")->default_val(4);

  PlanArgs pl;
  auto* c_plan = app.add_subcommand("plan", "plan surface raster passes for a scan and write the tool path JSON");
  pl.cmd = c_plan;
  c_plan->add_option("input", pl.input, "input cloud (PLY, PCD, XYZ, ...)");
  c_plan->add_option("-o,--output", pl.output, "tool path JSON (default: INPUT stem + .toolpath.json)");
  c_plan->add_option("--csv", pl.csv, "also write one CSV row per waypoint");
  c_plan->add_option("--config", pl.config, "JSON file of options (see --print-config); flags override it");
  c_plan->add_flag("--print-config", pl.print_config, "print the effective options as JSON and exit");
  c_plan->add_option("--input-units", pl.units, "units of the input: mm or m")->check(CLI::IsMember({"mm", "m"}));
  c_plan->add_option("--path-interval", pl.interval,
                     "largest distance between passes, mm (default 133.125), or auto: the fewest passes whose film "
                     "stays within --uniformity-tolerance for the spray model");
  c_plan->add_option("--uniformity-tolerance", pl.tolerance, "largest raster CV for --path-interval auto (default 0.03)");
  c_plan->add_option("--target-thickness", pl.target, "dry film to aim for, um: sets the gun speed from --deposition-rate");
  c_plan->add_option("--standoff", pl.standoff, "gun to surface distance, mm (default 110)");
  c_plan->add_option("--gun-speed", pl.gun_speed, "gun speed, mm/s (default 300)");
  addSprayOptions(c_plan, pl.spray);
  c_plan->add_flag("--simulate", pl.simulate, "simulate the film on the planned cloud and report its uniformity");
  c_plan->add_flag("--occlusion", pl.occlusion, "with --simulate: points hidden from the gun get no paint");
  c_plan->add_option("--thickness", pl.thickness_out, "with --simulate: write the cloud with a thickness property (PLY, PCD)");
  c_plan->add_option("--png", pl.png, "with --simulate: write a top-view heat map of the film (PNG)");
  c_plan->add_option("--min-clearance", pl.min_clearance,
                     "least distance from the gun to the part and belt on every move, mm (default: half the standoff)");
  c_plan->add_option("--mesh-spacing", pl.mesh_spacing,
                     "a mesh input (faces) is planned as samples of its faces this far apart, mm (default 2; coarser "
                     "beyond 500 k samples; 0: its vertices)");
  c_plan->add_option("--part", pl.part,
                     "which objects of the cloud to plan: all (default: each its own passes, one tool path), largest, "
                     "or N (the N-th largest); the others stay obstacles");
  c_plan->add_option("--min-coverage", pl.min_coverage,
                     "least share of the part within reach of a spraying pass, else refuse (default 0.9; 0: no check)");
  c_plan->add_option("--margin", pl.margin,
                     "overspray margin of the surface passes past the edge, mm (default: the spray radius, a quarter "
                     "of it with edge passes)");
  c_plan->add_option("--pass-direction", pl.pass_direction, "paper (across the longest extent), long, or degrees in base xy");
  c_plan->add_option("--background", pl.background, "belt removal before planning: auto, none or a height in mm");
  c_plan->add_option("--voxel", pl.voxel, "voxel downsampling before planning, mm (0: off)");
  c_plan->add_flag("--sor,!--no-sor", pl.sor, "statistical outlier removal before planning (default off)");
  c_plan->add_option("--slice-band", pl.slice_band, "band around each plane: adaptive (default) or paper (a/2)")
      ->check(CLI::IsMember({"adaptive", "paper"}));
  c_plan->add_option("--knot-spacing", pl.knots, "B-spline knot spacing, mm (default 25)");
  c_plan->add_option("--step", pl.step, "waypoint spacing along the passes, mm (default 5)");
  c_plan->add_option("--normal-k", pl.normal_k, "neighbours for normals from the original cloud (default 150)");
  c_plan->add_option("--normal-smoothing", pl.smoothing, "sigma of the spray-axis smoothing along a pass, mm (default 15)");
  c_plan->add_option("--edges", pl.edges, "edge patch passes: after (default), before, off or only the surface passes")
      ->check(CLI::IsMember({"after", "before", "off", "only"}));
  c_plan->add_option("--edge-tilt", pl.edge_tilt, "lean the gun outward over the rim by DEG (30-45 reaches the side faces)");
  c_plan->add_option("--edge-offset", pl.edge_offset,
                     "move the outer edge path outward (+) or inward (-) from the rim, mm, or auto (default): half "
                     "the spray footprint across the pass");
  c_plan->add_option("--edge-hole-offset", pl.hole_offset, "move the edge paths round holes into the hole (+), mm (default 0)");
  // The robot program: --format and --program, as in `spraypath export` (--export: the old name of --format).
  addExportOptions(c_plan, pl.program, "--format");
  c_plan->add_option("--export", pl.program.format, "the old name of --format")
      ->check(CLI::IsMember({"rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv"}))
      ->group("");
  c_plan->add_option("--program", pl.program_out, "with --format: the robot program file");
  c_plan->add_option("--report", pl.report, "write the self-contained HTML report (3-D view, stages, figures)");

  SynthLineArgs sl;
  auto* c_sl = app.add_subcommand("synth-line", "simulate a line scan of many mixed synthetic parts (profile CSV + truth)");
  c_sl->add_option("-o,--output", sl.output, "profile CSV (frame,x,z; frame counter c at y = c x pitch)")->required();
  c_sl->add_option("--truth", sl.truth, "JSON: which part is where (name, yaw, centre, box)");
  c_sl->add_option("--parts", sl.o.parts, "number of parts")->default_val(10);
  c_sl->add_option("--names", sl.names, "part names cycled through, comma-separated (default: every built-in part)");
  c_sl->add_option("--pitch", sl.o.pitch_mm, "sample spacing across and along the belt, mm")->default_val(1.0);
  c_sl->add_option("--belt-width", sl.o.belt_width_mm, "scanned width, mm")->default_val(1800);
  c_sl->add_option("--gap-min", sl.o.gap_min_mm, "smallest free belt between parts, mm")->default_val(60);
  c_sl->add_option("--gap-max", sl.o.gap_max_mm, "largest free belt between parts, mm")->default_val(250);
  c_sl->add_option("--side-by-side", sl.o.side_by_side, "share of parts placed beside the previous one")->default_val(0.2);
  c_sl->add_option("--noise", sl.o.noise_mm, "range noise sigma, mm")->default_val(0.1);
  c_sl->add_option("--drop-frames", sl.dropped, "frame counter ranges never sent, FROM-TO[,FROM-TO...]");
  c_sl->add_option("--seed", sl.o.seed, "random seed")->default_val(1);
  c_sl->add_option("--format", sl.format, "csv or binary frames (default: binary for .spf/.bin, else csv)")
      ->check(CLI::IsMember({"csv", "binary"}));

  LineArgs ln;
  auto* c_line = app.add_subcommand(
      "line", "line mode: plan every part on the conveyor as it is scanned (profiles from a file, stdin or TCP)");
  c_line->add_option("--config", ln.config, "line config JSON: source, scan, separation, plan, output (README, Line mode)")
      ->required();

  ReplayArgs rp_line;
  auto* c_replay =
      app.add_subcommand("replay", "play a recorded profile stream to a TCP listener at the frame rate, like a line sensor");
  c_replay->add_option("input", rp_line.input, "profile CSV or binary frames (.spf)")->required();
  c_replay->add_option("--to", rp_line.to, "HOST:PORT of the listener (spraypath line with source.listen)")->required();
  c_replay->add_option("--rate", rp_line.rate, "frames per second, by frame counter (default 500)");
  c_replay->add_option("--format", rp_line.format, "csv or binary (default: binary for .spf/.bin, else csv)")
      ->check(CLI::IsMember({"csv", "binary"}));

  ReportArgs rp;
  auto* c_rep =
      app.add_subcommand("report", "write a self-contained HTML report: 3-D view of scan and passes, stages, parameters, film");
  rp.cmd = c_rep;
  c_rep->add_option("input", rp.input, "the scan the path was planned for")->required();
  c_rep->add_option("toolpath", rp.toolpath, "tool path JSON (spraypath.toolpath/1)")->required();
  c_rep->add_option("-o,--output", rp.output, "the HTML file")->required();
  c_rep->add_option("--thickness", rp.thickness, "cloud with a thickness property from spraypath simulate -o: colours the part");
  c_rep->add_option("--max-points", rp.max_points, "points shown, after voxel decimation (default 200000)");
  c_rep->add_option("--input-units", rp.units, "units of the input: mm or m (default: the tool path's)")
      ->check(CLI::IsMember({"mm", "m"}));

  ExportCommandArgs ex;
  auto* c_exp =
      app.add_subcommand("export", "write a robot program (RAPID, KRL, URScript, FANUC LS, poses YAML, CSV) for a tool path");
  c_exp->add_option("toolpath", ex.toolpath, "tool path JSON (spraypath.toolpath/1)")->required();
  c_exp->add_option("-o,--output,--program", ex.output, "the program file (others, such as KRL's .dat, are written beside it)")
      ->required();
  addExportOptions(c_exp, ex.e, "--format");
  c_exp->get_option("--format")->required();
  c_exp->add_option("--cloud", ex.cloud,
                    "the scan the path was planned on, for the clearance check (default: the tool path's source file)");
  c_exp->add_option("--input-units", ex.units, "units of --cloud: mm or m (default: as the tool path says)")
      ->check(CLI::IsMember({"mm", "m"}));
  ex.cmd = c_exp;

  SimulateArgs sm;
  auto* c_sim = app.add_subcommand("simulate", "predict the film thickness a tool path lays on a scan, with uniformity figures");
  sm.cmd = c_sim;
  c_sim->add_option("input", sm.input, "the scan the path was planned for (preprocessed as the plan was)")->required();
  c_sim->add_option("toolpath", sm.toolpath, "tool path JSON (spraypath.toolpath/1)")->required();
  c_sim->add_option("-o,--output", sm.output, "cloud with a per-point thickness property, um (.ply, .pcd)");
  c_sim->add_option("--png", sm.png, "top-view heat map with colour bar and the path (PNG)");
  c_sim->add_option("--json", sm.json, "figures as JSON");
  addSprayOptions(c_sim, sm.spray);
  c_sim->add_option("--gun-speed", sm.gun_speed, "gun speed everywhere, mm/s (default: the tool path's)");
  c_sim->add_option("--standoff", sm.standoff, "nominal standoff of the footprint, mm (default: the tool path's)");
  c_sim->add_option("--target-thickness", sm.target, "reference for the +-10 % and <50 % shares, um (default: the mean)");
  c_sim->add_option("--step", sm.step, "gun sample step along the path, mm (default: footprint radius / 25)");
  c_sim->add_option("--depth", sm.depth, "surface deeper than standoff + this gets no paint, mm (default: standoff / 2)");
  c_sim->add_option("--interior-distance", sm.interior, "interior: farther than this from the rim, mm (default R / 2)");
  c_sim->add_flag("--occlusion", sm.occlusion, "points hidden from the gun by the part get no paint");
  c_sim->add_flag("--no-preprocess", sm.no_preprocess, "use INPUT as it is, without the tool path's preprocessing");
  c_sim->add_option("--input-units", sm.units, "units of the input: mm or m (default: the tool path's)")
      ->check(CLI::IsMember({"mm", "m"}));

  for (auto [cmd, enc, units] :
       std::initializer_list<std::tuple<CLI::App*, std::string*, std::string*>>{{c_asm, &as.encoding, &as.output_units},
                                                                                {c_syn, &sy.encoding, &sy.output_units},
                                                                                {c_pre, &pp.encoding, &pp.output_units}}) {
    cmd->add_option("--encoding", *enc,
                    "output encoding: ascii, binary (PLY little endian, PCD binary), binary_big_endian (PLY), "
                    "binary_compressed (PCD); default binary")
        ->check(CLI::IsMember({"ascii", "binary", "binary_big_endian", "binary_compressed"}));
    cmd->add_option("--output-units", *units, "units of the written coordinates: mm or m")->check(CLI::IsMember({"mm", "m"}));
  }
  for (CLI::App* sub : app.get_subcommands({}))
    sub->footer(
        "Global options, before or after the command: --threads N (worker threads), -q/--quiet (only warnings and errors)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    for (char& c : msg)
      if (c == '\n') c = ' ';
    fmt::print(stderr, "spraypath: error: {} (see spraypath --help)\n", msg);
    return 2;
  }
  for (bool* q :
       {&as.quiet, &sy.quiet, &pp.quiet, &pl.quiet, &sl.quiet, &ln.quiet, &rp_line.quiet, &rp.quiet, &ex.quiet, &sm.quiet})
    *q = quiet;
  try {
    if (threads > 0) omp_set_num_threads(threads);
    if (c_info->parsed())
      runInfo(info);
    else if (c_asm->parsed())
      runAssemble(as);
    else if (c_syn->parsed())
      runSynth(sy);
    else if (c_pre->parsed())
      runPreprocess(pp);
    else if (c_plan->parsed())
      runPlan(pl);
    else if (c_sim->parsed())
      runSimulate(sm);
    else if (c_exp->parsed())
      runExport(ex);
    else if (c_rep->parsed())
      runReport(rp);
    else if (c_sl->parsed())
      runSynthLine(sl);
    else if (c_line->parsed())
      runLineCommand(ln);
    else if (c_replay->parsed())
      runReplay(rp_line);
  } catch (const sp::Error& e) {
    fmt::print(stderr, "spraypath: error: {}\n", e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "spraypath: error: out of memory\n");
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "spraypath: internal error: {}\n", e.what());
    return 1;
  }
  return 0;
}
