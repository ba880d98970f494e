// spraypath preprocess: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include "spraypath/error.hpp"

namespace spraypath::cli {

namespace {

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
  Stopwatch t0;
  const auto in = sp::readFile(a.input, {sp::parseUnits(a.units)});
  std::vector<sp::StageReport> stages{{StageId::read, t0.ms(), in.declared_points, in.cloud.size(),
                                       in.dropped_non_finite ? fmt::format("{} non-finite dropped", in.dropped_non_finite)
                                                             : std::string(sp::toString(in.format))}};
  sp::PreprocessResult r = sp::preprocess(in.cloud, a.options);
  stages.insert(stages.end(), r.stages.begin(), r.stages.end());
  t0 = Stopwatch();
  sp::writeCloud(a.output, r.cloud, outputOptions(a.encoding, a.output_units));
  stages.push_back({StageId::write, t0.ms(), r.cloud.size(), r.cloud.size(), a.output});
  if (!a.quiet) printStages(stages);
  printDiagnostics(r.diagnostics);
}

}  // namespace

Command addPreprocessCommand(CLI::App& app) {
  const auto holder = std::make_shared<PreprocessArgs>();
  PreprocessArgs& pp = *holder;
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
  addCloudOutputOptions(c_pre, pp.encoding, pp.output_units);
  return {c_pre, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runPreprocess(*holder);
          }};
}

}  // namespace spraypath::cli
