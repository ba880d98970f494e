// spraypath assemble: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include "spraypath/error.hpp"
#include "spraypath/scan.hpp"

namespace spraypath::cli {

namespace {

struct AssembleArgs {
  std::vector<std::string> inputs;
  std::string output, encoding, output_units = "mm";
  sp::ScanOptions scan;
  std::string extrinsic, rig;
  bool quiet = false;
};

// Several profile files, one per sensor of --rig, into one cloud with a "sensor" scalar.
void runAssembleRig(const AssembleArgs& a) {
  const sp::ScanRig rig =
      fs::exists(a.rig) ? sp::scanRigFromJson(sp::readAll(a.rig)) : sp::namedRig(a.rig, a.scan.sensor_height_mm);
  if (a.inputs.size() != rig.sensors.size())
    usageError(fmt::format("--rig {} has {} sensors: give one profile file for each, in its order ({} given)", a.rig,
                           rig.sensors.size(), a.inputs.size()));
  std::vector<sp::StageReport> stages;
  sp::StageTimer reading(stages, StageId::read);
  std::vector<std::vector<sp::ProfileSample>> profiles;
  std::size_t garbled = 0, samples = 0;
  for (const auto& f : a.inputs) {
    sp::ProfileData d = sp::readProfiles(f);
    garbled += d.garbled_lines, samples += d.samples.size();
    profiles.push_back(std::move(d.samples));
  }
  reading.done(samples + garbled, samples, garbled ? fmt::format("{} garbled lines skipped", garbled) : "");
  sp::StageTimer assembling(stages, StageId::assemble);
  const sp::AssembleResult r = sp::assembleRig(profiles, rig, a.scan);
  assembling.done(r.samples, r.cloud.size(),
                  fmt::format("{} sensors, {} no return, {} out of range; frames {}..{}, {} mm/frame", rig.sensors.size(),
                              r.no_return, r.out_of_range, r.first_frame, r.last_frame, a.scan.framePitch()));
  if (r.cloud.empty()) throw sp::Error(sp::ErrorKind::bad_input, "no valid samples in any of the profile files");
  sp::StageTimer writing(stages, StageId::write);
  sp::writeCloud(a.output, r.cloud, outputOptions(a.encoding, a.output_units));
  writing.done(r.cloud.size(), r.cloud.size(), a.output);
  if (!a.quiet) printStages(stages);
}

void runAssemble(AssembleArgs a) {
  if (!a.rig.empty()) {
    if (!a.extrinsic.empty()) usageError("--rig gives every sensor its extrinsic: leave out --extrinsic");
    a.scan.validate();
    return runAssembleRig(a);
  }
  if (a.inputs.size() != 1) usageError("several profile files are several sensors: give their --rig");
  const std::string& input = a.inputs.front();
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
  const Stopwatch t0;
  const sp::ProfileData data = sp::readProfiles(input);
  const double t_read = t0.ms();
  const Stopwatch t1;
  const sp::AssembleResult r = sp::assemble(data.samples, a.scan);
  const double t_asm = t1.ms();
  if (r.cloud.empty())
    throw sp::Error(sp::ErrorKind::bad_input,
                    fmt::format("{}: no valid samples ({} samples, {} no return, {} out of range, {} garbled lines)", input,
                                r.samples, r.no_return, r.out_of_range, data.garbled_lines));
  const Stopwatch t2;
  sp::writeCloud(a.output, r.cloud, outputOptions(a.encoding, a.output_units));
  if (a.quiet) return;
  printStages(
      {{StageId::read, t_read, data.samples.size() + data.garbled_lines, data.samples.size(),
        data.garbled_lines ? fmt::format("{} garbled lines skipped (first: line {})", data.garbled_lines, data.first_garbled_line)
                           : ""},
       {StageId::assemble, t_asm, r.samples, r.cloud.size(),
        fmt::format("{} no return, {} out of range; frames {}..{}, {} mm/frame", r.no_return, r.out_of_range, r.first_frame,
                    r.last_frame, a.scan.framePitch())},
       {StageId::write, t2.ms(), r.cloud.size(), r.cloud.size(), a.output}});
}

}  // namespace

Command addAssembleCommand(CLI::App& app) {
  const auto holder = std::make_shared<AssembleArgs>();
  AssembleArgs& as = *holder;
  auto* c_asm =
      app.add_subcommand("assemble", "line-laser profiles (CSV frame,x,z) to a cloud (paper eq. 1-2), of one sensor or a rig");
  c_asm
      ->add_option("profiles", as.inputs,
                   "profile CSV: frame,x,z with z the range down from the sensor; with --rig one file per sensor, in its order")
      ->required();
  c_asm->add_option("--rig", as.rig,
                    "the sensors on one encoder: top, top+sides or a rig file (JSON: each sensor's extrinsic and range "
                    "limits): the cloud gets a \"sensor\" property");
  c_asm->add_option("-o,--output", as.output, "output cloud (.ply, .pcd, .xyz)")->required();
  c_asm->add_option("--sensor-height", as.scan.sensor_height_mm, "h: sensor above the belt, mm")->default_val(600);
  c_asm->add_option("--speed", as.scan.speed_mm_s, "v: conveyor speed, mm/s")->default_val(100);
  c_asm->add_option("--rate", as.scan.rate_hz, "f: frame rate, Hz")->default_val(100);
  c_asm->add_option("--pitch", as.scan.pitch_mm_per_frame, "encoder pitch, mm per frame (replaces v/f)");
  c_asm->add_option("--extrinsic", as.extrinsic, "4x4 sensor-to-base matrix, 16 numbers row-major or a file");
  c_asm->add_option("--min-range", as.scan.min_range_mm, "ranges below this are invalid, mm");
  c_asm->add_option("--max-range", as.scan.max_range_mm, "ranges above this are invalid, mm (0: none)");
  addCloudOutputOptions(c_asm, as.encoding, as.output_units);
  return {c_asm, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runAssemble(*holder);
          }};
}

}  // namespace spraypath::cli
