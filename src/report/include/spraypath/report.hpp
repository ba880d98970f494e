#pragma once
/// \file report.hpp
/// A self-contained HTML report of a plan: a 3-D view (three.js, bundled into the file at build time
/// from the npm package `three`; nothing is fetched when the report is viewed) of the decimated
/// cloud, coloured by film thickness when one is given, the surface and edge passes with gun
/// directions, the moves between passes dimmed; orbit, zoom and pan; the stage table, parameters
/// and film figures beside it.

#include <string>
#include <vector>

#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Options of the report.
struct ReportOptions {
  std::size_t max_points = 200000;  ///< the cloud is voxel-decimated to about this many points, [1000, 5000000]
  std::string title = "spraypath report";
  double clearance_mm = 100;  ///< approach and retract shown this far back along the spray axis, mm, >= 0
  void validate() const;      ///< throws Error(usage)
};

/// What the report shows besides the geometry (JSON objects as text, each may be empty).
struct ReportTables {
  std::string parameters_json;   ///< the tool path's `parameters`
  std::string coating_json;      ///< the tool path's `coating` block (figures), if any
  std::string source;            ///< where the scan came from
  std::string diagnostics_json;  ///< the tool path's `diagnostics` array, if any
  std::string robot_json;        ///< the tool path's `robot` block (feasibility, cycle time), if any
  std::string brushes_json;      ///< the tool path's `brushes` block (the table and where each ran), if any
  std::string parts_json;        ///< the tool path's `parts` array (its spray regions and their film), if any
};

/// The report as one HTML document. `thickness_um` is empty or one value per cloud point (µm).
/// Throws Error(usage) for mismatched sizes or bad options. O(n) in the cloud.
[[nodiscard]] std::string reportHtml(const PointCloud& cloud, const std::vector<float>& thickness_um, const ToolPath& path,
                                     const ReportTables& tables, const ReportOptions& options = {});

/// The bundled three.js (its module source and version), for tests.
[[nodiscard]] std::string_view bundledThreeJs();

}  // namespace spraypath
