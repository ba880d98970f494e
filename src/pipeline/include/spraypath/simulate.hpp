#pragma once
/// \file simulate.hpp
/// The film a tool path lays on its scan (`spraypath simulate`, Python's `spraypath.simulate`):
/// the scan seen as the tool path's plan saw it (its preprocessing, isolated points, debris and
/// hidden surface left out, its point spacing), the plan's keep-out zones left out of the
/// figures, then the coating simulation; so that the figures are the ones `plan --simulate`
/// gives for the same scan and options.

#include <optional>
#include <vector>

#include "spraypath/coating.hpp"
#include "spraypath/io.hpp"
#include "spraypath/stage.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

/// Options of simulating a tool path on its scan.
struct SimulateOptions {
  /// The film on the scan as the tool path's plan saw it (filmCloud); false: on the scan as it is.
  bool as_planned = true;
  /// The gun's speed everywhere, mm/s, > 0 (every waypoint's own speed ignored); unset: the tool
  /// path's speeds (CoatingOptions::gun_speed_mm_s where a waypoint has none).
  std::optional<double> gun_speed_mm_s;
  void validate() const;  ///< throws Error(usage)
};

/// The film and the cloud it lies on.
struct SimulatedFilm {
  PointCloud cloud;  ///< the points the film is figured on (the scan as planned, or as given)
  CoatingResult coating;
  std::vector<StageReport> stages;  ///< mesh sampling, the film's cloud, then the coating's own
};

/// The coating options of a tool path's plan: `options.coating` with the plan's gun speed,
/// standoff and target thickness, and each brush's flow on the passes it paints (edge, hole).
[[nodiscard]] CoatingOptions planCoatingOptions(const PlanOptions& options);

/// The film `doc`'s path lays on `scan` (as read: a mesh's faces are sampled as the plan sampled
/// them), with the plan options `options` (doc.options, the spray model's overrides applied) and
/// `coating` (planCoatingOptions of them, its own overrides applied). Throws what
/// simulateCoating throws. Deterministic.
[[nodiscard]] SimulatedFilm simulateToolPath(const ReadResult& scan, const ToolPathDocument& doc, const PlanOptions& options,
                                             const CoatingOptions& coating, const SimulateOptions& simulate = {});

}  // namespace spraypath
