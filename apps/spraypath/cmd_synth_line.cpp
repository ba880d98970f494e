// spraypath synth-line: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>
#include <fstream>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/line.hpp"

namespace spraypath::cli {

namespace {

struct SynthLineArgs {
  std::string output, truth, names, dropped, format, rig = "top";
  sp::LineStreamOptions o;
  bool quiet = false;
};

void runSynthLine(SynthLineArgs a) {
  const Stopwatch t0;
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
  if (a.rig == "top+sides") {
    a.o.rig = sp::namedRig(a.rig, a.o.sensor_height_mm);
  } else if (a.rig != "top") {
    if (!fs::exists(a.rig)) usageError(fmt::format("--rig {}: expected top, top+sides or a rig file (JSON)", a.rig));
    a.o.rig = sp::scanRigFromJson(sp::readAll(a.rig));
  }
  // Frame by frame into temporary files beside the outputs, renamed at the end: a long stream
  // (a 200-part soak is ~2.3 GB in binary) never sits in memory. A rig: one file per sensor.
  sp::LineGenerator g(a.o);
  const bool binary = streamFormat(a.format, a.output) == sp::FrameDecoder::Format::binary;
  std::vector<fs::path> files;
  if (!a.o.rig) files.emplace_back(a.output);
  for (const auto& s : a.o.rig ? a.o.rig->sensors : std::vector<sp::RigSensor>{}) {
    const fs::path p(a.output);
    files.push_back(p.parent_path() / (p.stem().string() + "." + s.name + p.extension().string()));
  }
  std::vector<std::ofstream> outs;
  for (const auto& f : files) {
    outs.emplace_back(f.string() + ".part", std::ios::binary);
    if (!outs.back()) throw sp::Error(sp::ErrorKind::output, fmt::format("cannot write {}.part", f.string()));
    if (!binary) outs.back() << "frame,x,z\n";
  }
  std::size_t samples = 0;
  std::vector<sp::ProfileSample> rows;
  auto write = [&](std::ofstream& out, const sp::ProfileFrame& f) {
    samples += f.samples.size();
    if (binary) {
      out << sp::encodeFrame(f);
      return;
    }
    rows.clear();
    for (const auto& s : f.samples) rows.push_back({f.counter, s.x(), s.y()});
    std::string text = sp::encodeProfiles(rows);
    text.erase(0, text.find('\n') + 1);  // its header: written once above
    out << text;
  };
  sp::ProfileFrame f;
  if (!a.o.rig) {
    while (g.next(f.counter, f.samples)) write(outs[0], f);
  } else {
    std::vector<std::vector<Eigen::Vector2d>> per_sensor;
    while (g.nextRig(f.counter, per_sensor))
      for (std::size_t k = 0; k < outs.size(); ++k) f.samples = std::move(per_sensor[k]), write(outs[k], f);
  }
  for (std::size_t k = 0; k < outs.size(); ++k) {
    outs[k].flush();
    if (!outs[k]) throw sp::Error(sp::ErrorKind::output, fmt::format("cannot write {}.part (disk full?)", files[k].string()));
    outs[k].close();
    fs::rename(files[k].string() + ".part", files[k]);
  }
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
                              {"dropped_frames", g.droppedFrames()},
                              {"parts", std::move(parts)}};
    nlohmann::json truth = j;
    if (a.o.rig) {  // the rig's sensors with their stream files: the line config's scan.sensors, sources to fill in
      truth["rig"] = nlohmann::json::parse(sp::scanRigToJson(*a.o.rig));
      for (std::size_t k = 0; k < files.size(); ++k) truth["rig"]["sensors"][k]["file"] = files[k].string();
    }
    sp::writeFileAtomic(a.truth, truth.dump(2) + "\n");
  }
  if (a.quiet) return;
  printStages({{StageId::synthetic_stream, t0.ms(), g.parts().size(), samples,
                fmt::format("{} parts, {} frames, pitch {} mm, {}{}", g.parts().size(), g.frames(), a.o.pitch_mm,
                            binary ? "binary frames" : "profile CSV",
                            a.o.rig ? fmt::format(", {} sensors, one file each", files.size()) : "")}});
}

}  // namespace

Command addSynthLineCommand(CLI::App& app) {
  const auto holder = std::make_shared<SynthLineArgs>();
  SynthLineArgs& sl = *holder;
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
  c_sl->add_option("--rig", sl.rig,
                   "the sensors: top (one looking down), top+sides (and one looking down at 45 deg from each side of the "
                   "belt, each seeing the parts' walls with its own occlusion), or a rig file (JSON: docs/scan.md); a rig "
                   "writes one file per sensor, OUTPUT's stem + .NAME")
      ->default_val("top");
  c_sl->add_option("--outliers", sl.o.air_outliers,
                   "realistic outliers, a share of the parts' points, as synth's: reflections in the air round the parts, "
                   "streaks of mixed pixels off the rims, specular blobs on the belt")
      ->default_val(0);
  c_sl->add_option("--range-outliers", sl.o.outliers, "share of samples displaced 3-150 mm in range")->default_val(0);
  c_sl->add_option("--dropout-parts", sl.o.dropout_parts,
                   "share of the parts whose scan loses 3-10 frames in its middle (a sensor dropout inside the part)")
      ->default_val(0);
  c_sl->add_option("--format", sl.format, "csv or binary frames (default: binary for .spf/.bin, else csv)")
      ->check(CLI::IsMember({"csv", "binary"}));
  return {c_sl, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runSynthLine(*holder);
          }};
}

}  // namespace spraypath::cli
