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
  std::string output, truth, names, dropped, format;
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
  printStages({{StageId::synthetic_stream, t0.ms(), g.parts().size(), samples,
                fmt::format("{} parts, {} frames, pitch {} mm, {}", g.parts().size(), g.frames(), a.o.pitch_mm,
                            binary ? "binary frames" : "profile CSV")}});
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
  c_sl->add_option("--format", sl.format, "csv or binary frames (default: binary for .spf/.bin, else csv)")
      ->check(CLI::IsMember({"csv", "binary"}));
  return {c_sl, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runSynthLine(*holder);
          }};
}

}  // namespace spraypath::cli
