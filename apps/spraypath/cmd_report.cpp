// spraypath report: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/toolpath_io.hpp"
#include "spraypath/plan.hpp"

namespace spraypath::cli {

namespace {

struct ReportArgs {
  std::string input, toolpath, thickness, output, units = "mm";
  std::size_t max_points = 0;
  bool quiet = false;
  CLI::App* cmd = nullptr;
};

void runReport(const ReportArgs& a) {
  requireReport();
  std::vector<sp::StageReport> stages;
  Stopwatch t0;
  const std::string text = sp::readAll(a.toolpath);
  const sp::ToolPathDocument doc = sp::parseToolPath(text, a.toolpath);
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
    const sp::PointCloud surface = sp::surfaceToPlan(in, doc.options.mesh, nullptr);
    cloud = pre.enabled() ? sp::preprocess(surface, pre).cloud : surface;
  }
  sp::ToolPath path = doc.path;
  stages.push_back({StageId::read, t0.ms(), cloud.size(), cloud.size(), a.toolpath});
  writeReport(cloud, thickness, path, text, a.input, a.max_points, a.output, stages);
  if (!a.quiet) {
    printStages(stages);
    fmt::print("report: {}\n", a.output);
  }
}

}  // namespace

Command addReportCommand(CLI::App& app) {
  const auto holder = std::make_shared<ReportArgs>();
  ReportArgs& rp = *holder;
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
  return {c_rep, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runReport(*holder);
          }};
}

}  // namespace spraypath::cli
