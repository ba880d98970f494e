// spraypath synth: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>
#include <fstream>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/scan.hpp"

namespace spraypath::cli {

namespace {

struct SynthArgs {
  std::string part, output, profiles, truth, offset, encoding, output_units = "mm", rig = "top";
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
  sp::Mesh mesh = part.solid ? *part.solid : sp::tessellate(part, 5.0);
  for (auto& v : mesh.vertices) v = (s.part_to_base * v.cast<double>()).cast<float>();
  sp::writeMesh(dir / "mesh.ply", mesh);
  if (a.scanner.rig) sp::writeFileAtomic(dir / "rig.json", sp::scanRigToJson(*a.scanner.rig) + "\n");
}

// --rig: "top" (the one top sensor, on the part's analytic surface), "top+sides", or a rig file.
std::optional<sp::ScanRig> rigOf(const SynthArgs& a) {
  if (a.rig == "top") return std::nullopt;
  if (a.rig == "top+sides") return sp::namedRig(a.rig, a.scanner.sensor_height_mm);
  if (!fs::exists(a.rig)) usageError(fmt::format("--rig {}: expected top, top+sides or a rig file (JSON)", a.rig));
  return sp::scanRigFromJson(sp::readAll(a.rig));
}

// --profiles FILE: the profiles as CSV; with a rig one file per sensor, FILE's stem + "." + its name.
std::vector<std::string> writeProfiles(const SynthArgs& a, const sp::SynthScan& s) {
  if (a.profiles.empty()) return {};
  if (!a.scanner.rig) {
    sp::writeFileAtomic(a.profiles, sp::encodeProfiles(s.profiles));
    return {a.profiles};
  }
  std::vector<std::string> files;
  const fs::path p(a.profiles);
  for (std::size_t k = 0; k < s.rig_profiles.size(); ++k) {
    const fs::path f = p.parent_path() / (p.stem().string() + "." + a.scanner.rig->sensors[k].name + p.extension().string());
    sp::writeFileAtomic(f, sp::encodeProfiles(s.rig_profiles[k]));
    files.push_back(f.string());
  }
  return files;
}
void runSynth(SynthArgs a) {
  const Stopwatch t0;
  sp::PartModel part;
  const auto names = sp::partNames();
  if (std::find(names.begin(), names.end(), a.part) == names.end() && fs::exists(a.part)) {  // a mesh file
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
  a.scanner.rig = rigOf(a);
  const sp::SynthScan s = sp::synthesize(part, a.scanner);
  const double t_scan = t0.ms();
  const Stopwatch t1;
  if (s.cloud.empty()) throw sp::Error(sp::ErrorKind::usage, "the simulated scan saw nothing: check --offset");
  sp::PointCloud out = s.cloud;
  out.labels.clear();  // a scan file carries geometry only; labels go to the truth folder
  sp::writeCloud(a.output, out, outputOptions(a.encoding, a.output_units));
  const std::vector<std::string> profile_files = writeProfiles(a, s);
  if (!a.truth.empty()) writeTruth(a.truth, part, s, a);
  if (a.quiet) return;
  printStages({{StageId::synthetic_scan, t_scan, s.profiles.size(), s.cloud.size(),
                fmt::format("{}: {} part, {} belt, {} outliers, {} dropped", part.name, s.part_points, s.belt_points,
                            s.outlier_points, s.dropped)},
               {StageId::write, t1.ms(), s.cloud.size(), s.cloud.size(), a.output}});
  if (a.scanner.rig) {
    std::string files;
    for (const auto& f : profile_files) files += f + " ";
    fmt::print("assemble the profiles with: spraypath assemble {}--rig {} --speed {} --rate {}\n",
               files.empty() ? "PROFILES... " : files, a.truth.empty() ? "RIG.json" : (fs::path(a.truth) / "rig.json").string(),
               a.speed, a.speed / a.scanner.frame_pitch_mm);
    return;
  }
  fmt::print("assemble the profiles with: --sensor-height {} --speed {} --rate {}\n", a.scanner.sensor_height_mm, a.speed,
             a.speed / a.scanner.frame_pitch_mm);
}

}  // namespace

Command addSynthCommand(CLI::App& app) {
  const auto holder = std::make_shared<SynthArgs>();
  SynthArgs& sy = *holder;
  auto* c_syn = app.add_subcommand("synth", "simulate a line-laser scan of a synthetic part or a mesh");
  c_syn
      ->add_option("part", sy.part,
                   "door, holes, curved, raised, saddle, lshape, dome, box, tray, drawer_front, cylinder_up, or a mesh file "
                   "(PLY/STL/OBJ)")
      ->required();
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
  c_syn->add_option("--rig", sy.rig,
                    "the sensors: top (default: one looking straight down), top+sides (and one looking down at 45° from "
                    "each side of the belt, each seeing the part with its own occlusion), or a rig file (JSON: docs/scan.md)");
  c_syn->add_option("--profiles", sy.profiles,
                    "also write the raw profiles as CSV (frame,x,z); with a rig one file per sensor, FILE's stem + .NAME");
  c_syn->add_option("--truth", sy.truth, "folder for ground truth: part.json (rims, placement), labels.txt, mesh.ply");
  addCloudOutputOptions(c_syn, sy.encoding, sy.output_units);
  return {c_syn, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runSynth(*holder);
          }};
}

}  // namespace spraypath::cli
