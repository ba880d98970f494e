#include "spraypath/diagnostic.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace spraypath {

namespace {

using C = DiagnosticCode;

// The table; a test holds it complete (one entry per code, in code order) and every diagnostic
// raised to its figures.
const std::vector<DiagnosticSpec>& table() {
  static const std::vector<DiagnosticSpec> specs{
      {C::background_not_found,
       "background_not_found",
       "preprocess",
       {},
       "no belt plane was found under the part: nothing was removed as background; give --background HEIGHT"},
      {C::sensors_disagree,
       "sensors_disagree",
       "sensor agreement",
       {"p95_mm", "points"},
       "two sensors of the rig see the same surface more than 1 mm apart (p95): check the rig's calibration"},
      {C::isolated_points_dropped,
       "isolated_points_dropped",
       "outliers",
       {"points", "min_neighbors", "radius_mm"},
       "points with too few neighbours (reflections, mixed pixels in the air) were dropped before the pose"},
      {C::debris_unplanned,
       "debris_unplanned",
       "parts and debris",
       {"pieces", "points", "debris_share"},
       "small pieces were left unplanned as debris; they stay obstacles for the clearance check"},
      {C::one_part_planned,
       "one_part_planned",
       "parts (`--part`)",
       {"parts"},
       "one part of several was planned (--part); the others stay obstacles"},
      {C::part_skipped,
       "part_skipped",
       "parts",
       {"points", "x_mm", "y_mm", "z_mm"},
       "a part of several could not be planned (too small or too thin to slice): skipped, it stays an obstacle"},
      {C::walls_not_planned,
       "walls_not_planned",
       "spray regions",
       {"area_mm2", "points", "regions", "min_area_mm2"},
       "wall regions smaller than region_min_area_mm2 are not planned from their side (the top's passes and the film "
       "figures' walls cover them)"},
      {C::wall_skipped,
       "wall_skipped",
       "spray regions",
       {"area_mm2", "points", "region"},
       "a wall region could not be planned (too narrow or too sparse to slice): left unpainted from its side"},
      {C::wall_partly_covered,
       "wall_partly_covered",
       "coverage",
       {"coverage", "area_mm2", "region"},
       "a wall region's passes reach less of it than min_coverage (a sparse or ragged wall): written, the rest of the "
       "wall is left to the top's overspray"},
      {C::surface_unreachable,
       "surface_unreachable",
       "spray regions",
       {"area_mm2", "points"},
       "surface that faces down (an underside, the bottom of a closed mesh): no gun above the belt sprays it, it is "
       "left out"},
      {C::hidden_points,
       "hidden_points",
       "visibility",
       {"points", "layered_columns", "cell_mm"},
       "surface under another surface (an underside, a fold) is not planned; it stays an obstacle"},
      {C::in_plane_axes_ambiguous,
       "in_plane_axes_ambiguous",
       "pose",
       {},
       "the part is nearly isotropic in plane: the slicing axis follows base x (set --pass-direction)"},
      {C::part_smaller_than_spray,
       "part_smaller_than_spray",
       "pose",
       {"length_mm", "width_mm", "footprint_mm"},
       "the part is smaller than the spray footprint: the raster alone with the full margin, no edge passes"},
      {C::empty_slicing_planes, "empty_slicing_planes", "slicing", {"planes"}, "some slicing planes met no surface"},
      {C::slice_fragments_dropped,
       "slice_fragments_dropped",
       "slicing",
       {"fragments", "min_points"},
       "slice fragments of too few points were dropped (noise, or a rim grazed by a plane)"},
      {C::no_surface_passes, "no_surface_passes", "slicing", {}, "no slicing plane met the surface: the plan has no raster"},
      {C::segment_too_short,
       "segment_too_short",
       "curve fitting",
       {"pass"},
       "a segment of a pass was too short to fit a curve to and was skipped"},
      {C::edge_contour_left_out,
       "edge_contour_left_out",
       "edges",
       {"length_mm"},
       "an edge contour got no pass (too short, or not a plausible rim)"},
      {C::edge_contour_partly_planned,
       "edge_contour_partly_planned",
       "edges",
       {"length_mm", "stretches", "planned_mm"},
       "only the smooth stretches of an edge contour are planned, as open passes"},
      {C::edge_contour_open,
       "edge_contour_open",
       "edges",
       {"length_mm"},
       "an edge contour is not closed (cut by the scan's edge, or a gap in the rim): an open pass without tilt"},
      {C::no_edge_contour, "no_edge_contour", "edges", {}, "no edge contour was found: no edge passes"},
      {C::gun_speed_out_of_range,
       "gun_speed_out_of_range",
       "gun speed",
       {"gun_speed_mm_s", "target_thickness_um"},
       "the gun speed for the target thickness is outside 10-2000 mm/s: change the deposition rate or the target"},
      {C::target_thickness_ignored,
       "target_thickness_ignored",
       "gun speed",
       {"gun_speed_mm_s", "target_thickness_um"},
       "a target thickness needs surface passes to set the gun speed: the given speed stays"},
      {C::waypoints_backed_off,
       "waypoints_backed_off",
       "clearance",
       {"pass", "waypoints", "max_backoff_mm", "clearance_mm"},
       "waypoints moved back along the gun axis to keep the clearance (the film is thinner there)"},
      {C::waypoints_tilted,
       "waypoints_tilted",
       "clearance",
       {"pass", "waypoints", "max_tilt_deg", "clearance_mm"},
       "waypoints turned about their aim point, away from the part, to keep the clearance"},
      {C::waypoints_cut,
       "waypoints_cut",
       "clearance",
       {"pass", "waypoints", "clearance_mm"},
       "waypoints cut: no pose within the back-off and tilt limits keeps the clearance"},
      {C::edge_pass_left_out,
       "edge_pass_left_out",
       "clearance",
       {"pass", "length_mm", "clearance_mm"},
       "an edge pass was left out: its approach, retract or path comes too close to the part"},
      {C::pass_ends_trimmed,
       "pass_ends_trimmed",
       "clearance",
       {"waypoints", "passes_split", "clearance_mm"},
       "waypoints at pass ends dropped, or passes split, where the moves came too close (the film is missing there)"},
      {C::axis_turn_fast,
       "axis_turn_fast",
       "clearance",
       {"passes", "fastest_deg_per_mm", "bound_deg_per_mm"},
       "the spray axis turns faster than `max_axis_turn_deg_per_mm` along these passes (a concave bend near the standoff "
       "radius, or a clearance tilt): the wrist follows it slower there (the cycle time with `--robot` says how much)"},
      {C::zone_gun_off,
       "zone_gun_off",
       "zones",
       {"zone", "length_mm", "passes", "margin_mm", "passes_dropped"},
       "a keep-out (or the edge of a paint-only zone) turned the gun off along some passes, within the margin of it; "
       "passes left with nothing to spray were taken out"},
      {C::unsafe_path,
       "unsafe_path",
       "clearance (exit 5)",
       {"violations", "motions", "required_clearance_mm", "closest_mm"},
       "some motion comes closer than the minimum clearance and could not be repaired: no program is written"},
      {C::robot_infeasible,
       "robot_infeasible",
       "robot feasibility (`--robot`, exit 5)",
       {"pass", "waypoints"},
       "the robot cannot run a pass (reach, joint limits, one configuration, wrist): no program is written"},
      {C::region_unreachable,
       "region_unreachable",
       "robot feasibility (`--robot`)",
       {"area_mm2", "region", "passes"},
       "the robot cannot spray a wall region of the part (reach, joint limits, wrist, the moves into it, or an arm link "
       "too close spraying it): its passes are left out, its area is the tool path's unpainted_area_mm2; the rest is "
       "planned, checked and written"},
      {C::robot_spin,
       "robot_spin",
       "robot feasibility (`--robot`)",
       {"passes"},
       "passes were turned about the spray axis for the robot to reach them (a round spray only)"},
      {C::robot_speed_limited,
       "robot_speed_limited",
       "cycle time (`--robot`)",
       {"moves", "gun_on_s", "planned_gun_on_s"},
       "gun-on moves run more than 1 % slower than planned on the robot (the film is thicker there)"},
      {C::robot_joint_move,
       "robot_joint_move",
       "cycle time (`--robot`)",
       {"moves"},
       "gun-off moves run as joint moves (the wrist cannot follow the line, or a configuration change)"},
      {C::robot_travel_by_home,
       "robot_travel_by_home",
       "cycle time (`--robot`)",
       {"passes"},
       "moves between passes the arm cannot make across the travel plane go by the home pose instead (the named passes: "
       "`via_home` in the tool path); a robot base nearer the part makes them straight"},
      {C::link_too_close,
       "link_too_close",
       "link clearance (`--robot` with links, exit 5)",
       {"motions", "closest_mm", "required_mm"},
       "an arm link (a capsule of the robot file's `links`: the gun, wrist, upper or lower arm) comes closer to the part "
       "or the belt than the file's `links.clearance_mm` on some motion: no program is written; the message names the "
       "link and the first motion"},
      {C::placement_skipped,
       "placement_skipped",
       "pass placement (`auto`, `optimise film`)",
       {"waypoints", "max_waypoints"},
       "pass placement by simulation was skipped: the path is planned as configured"},
      {C::off_surface_points,
       "off_surface_points",
       "film",
       {"points"},
       "points off the surface their neighbours span (outliers the preprocessing kept) are left out of the figures"},
      {C::film_no_rim, "film_no_rim", "film", {}, "no rim was found on the coated surface: every point counts as interior"},
      {C::bare_surface, "bare_surface", "film", {"share", "area_mm2"}, "part of the surface gets no paint"},
      {C::walls,
       "walls",
       "film",
       {"share", "area_mm2", "points", "wall_angle_deg", "mean_um", "below_half_share"},
       "surface steeper than the wall angle to the spray side: walls a path from one side cannot coat, figured apart"},
      {C::film_no_interior,
       "film_no_interior",
       "film",
       {"interior_distance_mm"},
       "no point lies farther from the rim than the interior distance: the interior figures are empty"},
      {C::film_uneven,
       "film_uneven",
       "film (`plan --simulate`)",
       {"interior_cv", "cv_tolerance", "mean_um", "min_um"},
       "the predicted interior film CV is above the tolerance: the path does not coat the part evenly"},
      {C::zone_left_out,
       "zone_left_out",
       "film",
       {"area_mm2", "points"},
       "surface inside a keep-out (or outside every paint-only zone) is left out of the film figures"},
      {C::part_at_scan_side,
       "part_at_scan_side",
       "line mode",
       {"min_x_mm", "max_x_mm", "scan_min_x_mm", "scan_max_x_mm"},
       "the part reaches the scan's side edge: it may be cut off"},
      {C::part_cut_at_max_length,
       "part_cut_at_max_length",
       "line mode",
       {"max_length_mm"},
       "the part is longer than the maximum length along the belt: cut, the rest follows as the next part"},
      {C::part_continued, "part_continued", "line mode", {}, "the rest of a part cut at the maximum length"},
      {C::sensor_lost,
       "sensor_lost",
       "line mode",
       {"sensor", "frames_missing", "frames"},
       "a sensor of the rig sent nothing for part of this part (it stopped, or was given up on): the part is planned "
       "from what the others saw; check the sensor's cable and the event log's sensor_lost"},
      {C::frames_missing_in_part,
       "frames_missing_in_part",
       "line mode",
       {"frames", "from_mm", "to_mm"},
       "frames the sensor never sent (a counter jump) while the part passed: the part stays one part and the belt "
       "range between from_mm and to_mm is a hole in its scan; check the sensor's link (the event log's frames_dropped)"},
      {C::warning,
       "warning",
       "a tool-path file of an earlier version, or a code this version does not know",
       {},
       "each string of an old file's `warnings` list; an unknown code keeps its name in the message"},
  };
  return specs;
}

}  // namespace

const std::vector<DiagnosticSpec>& diagnosticSpecs() { return table(); }

const DiagnosticSpec& diagnosticSpec(DiagnosticCode code) {
  const auto& t = table();
  const auto k = static_cast<std::size_t>(code);
  return k < t.size() && t[k].code == code ? t[k] : t.back();
}

std::string_view toString(DiagnosticCode code) { return diagnosticSpec(code).name; }

std::optional<DiagnosticCode> parseDiagnosticCode(std::string_view name) {
  for (const DiagnosticSpec& s : table())
    if (s.name == name) return s.code;
  return std::nullopt;
}

const Diagnostic* findDiagnostic(const Diagnostics& list, DiagnosticCode code) {
  const auto it = std::find_if(list.begin(), list.end(), [&](const Diagnostic& d) { return d.code == code; });
  return it == list.end() ? nullptr : &*it;
}

std::size_t countDiagnostics(const Diagnostics& list, DiagnosticCode code) {
  return static_cast<std::size_t>(std::count_if(list.begin(), list.end(), [&](const Diagnostic& d) { return d.code == code; }));
}

std::string diagnosticTableMarkdown() {
  std::string t = "| code | stage | figures | meaning |\n|---|---|---|---|\n";
  for (const DiagnosticSpec& s : table()) {
    std::string figures;
    for (const std::string_view f : s.figures) figures += fmt::format("{}{}", figures.empty() ? "" : ", ", f);
    t += fmt::format("| `{}` | {} | {} | {} |\n", s.name, s.stage, figures.empty() ? "—" : figures, s.doc);
  }
  return t;
}

}  // namespace spraypath
