// spraypath info: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include "spraypath/error.hpp"

namespace spraypath::cli {

namespace {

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

}  // namespace

Command addInfoCommand(CLI::App& app) {
  const auto holder = std::make_shared<InfoArgs>();
  InfoArgs& info = *holder;
  auto* c_info = app.add_subcommand("info", "print format, point count, bounding box and units of a cloud or mesh");
  c_info->add_option("file", info.input, "PLY, PCD, XYZ/CSV/TXT, STL or OBJ file")->required();
  c_info->add_option("--input-units", info.units, "units of the file: mm or m")->check(CLI::IsMember({"mm", "m"}));
  return {c_info, [holder](const Globals&) { runInfo(*holder); }};
}

}  // namespace spraypath::cli
