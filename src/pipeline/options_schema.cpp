#include "spraypath/options_schema.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"

namespace spraypath {

namespace {

using nlohmann::json;

// A value being read: the JSON and the name errors give it.
struct Value {
  const json& v;
  std::string_view name;
  const OptionRange& range;
  [[noreturn]] void bad(std::string_view what) const {
    std::string given = v.dump();
    if (given.size() > 60) given = given.substr(0, 57) + "...";
    throw Error(ErrorKind::usage, fmt::format("{} must be {}, got {}", name, what, given));
  }
  [[nodiscard]] double num() const {
    if (!v.is_number()) bad("a number");
    const double x = v.get<double>();
    if (!range.contains(x)) bad(range.text());
    return x;
  }
  [[nodiscard]] int integer() const {
    if (!v.is_number_integer()) bad("an integer");
    const auto n = v.get<long long>();
    if (n < -1'000'000'000 || n > 1'000'000'000) bad("an integer of at most 10^9");
    if (!range.contains(static_cast<double>(n))) bad("an integer " + range.text());
    return static_cast<int>(n);
  }
  [[nodiscard]] std::size_t count() const {  // an integer whose range starts at 0 or above
    return static_cast<std::size_t>(integer());
  }
  [[nodiscard]] bool boolean() const {
    if (!v.is_boolean()) bad("true or false");
    return v.get<bool>();
  }
  [[nodiscard]] bool is(std::string_view word) const { return v.is_string() && v.get<std::string>() == word; }
  [[nodiscard]] std::string text() const {
    if (!v.is_string()) bad("a string");
    return v.get<std::string>();
  }
  [[nodiscard]] std::vector<double> numbers(std::size_t n) const {
    const std::string what =
        fmt::format("an array of {} numbers{}", n,
                    std::isfinite(range.min) || std::isfinite(range.max) ? ", each " + range.text() : std::string());
    if (!v.is_array() || v.size() != n) bad(what);
    std::vector<double> out;
    for (const json& x : v) {
      if (!x.is_number() || !range.contains(x.get<double>())) bad(what);
      out.push_back(x.get<double>());
    }
    return out;
  }
};

struct Entry {
  PlanOptionSpec spec;
  json (*get)(const PlanOptions&);
  void (*set)(PlanOptions&, const Value&);
};

// Ranges of the table: gt(0) is > 0, ge(0) >= 0, in(a, b) [a, b], and in_oc / in_co / in_oo the
// half-open and open intervals.
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr OptionRange gt(double a) { return {a, kInf, true, false}; }
constexpr OptionRange ge(double a) { return {a, kInf, false, false}; }
constexpr OptionRange in(double a, double b) { return {a, b, false, false}; }
constexpr OptionRange in_oc(double a, double b) { return {a, b, true, false}; }
constexpr OptionRange in_co(double a, double b) { return {a, b, false, true}; }
constexpr OptionRange in_oo(double a, double b) { return {a, b, true, true}; }
constexpr OptionRange finite() { return {}; }

// keep_out / paint_only: the zones of that kind replaced by the value's (inline JSON, or a file's).
void setZones(PlanOptions& o, const Value& v, Zone::Kind kind) {
  const std::string what(v.name);
  std::vector<Zone> given;
  if (v.v.is_string()) {
    given = zonesFromJson(readAll(v.v.get<std::string>()), kind, fmt::format("{} (file {})", what, v.v.get<std::string>()));
  } else {
    given = zonesFromJson(v.v.dump(), kind, what);
  }
  std::erase_if(o.zones.zones, [kind](const Zone& z) { return z.kind == kind; });
  o.zones.zones.insert(o.zones.zones.end(), given.begin(), given.end());
  std::stable_partition(o.zones.zones.begin(), o.zones.zones.end(), [](const Zone& z) { return z.kind == Zone::Kind::keep_out; });
}

// Scan gaps: [from, to] or a list of them (belt positions, mm; the flag's FROM,TO is the first);
// null or [] for none.
void setScanGaps(PlanOptions& o, const Value& v) {
  const json list = v.v.is_array() && v.v.size() == 2 && v.v[0].is_number() ? json::array({v.v}) : v.v;
  if (!list.is_null() && !list.is_array()) v.bad("a list of [from, to] belt positions, mm");
  std::vector<ScanGap> gaps;
  for (const json& g : list.is_null() ? json::array() : list) {
    if (!g.is_array() || g.size() != 2 || !g[0].is_number() || !g[1].is_number() || !(g[0].get<double>() < g[1].get<double>()) ||
        !std::isfinite(g[1].get<double>() - g[0].get<double>()))
      v.bad("a list of [from, to] belt positions, mm, each to after from");
    gaps.push_back({g[0].get<double>(), g[1].get<double>()});
  }
  o.scan_gaps = std::move(gaps);
}

json scanGapsJson(const PlanOptions& o) {
  json out = json::array();
  for (const ScanGap& g : o.scan_gaps) out.push_back({g.from_mm, g.to_mm});
  return out;
}

// A plain number member: one line of the table.
#define SPRAYPATH_NUMBER(key, flag, member, range, help)                                  \
  Entry {                                                                                 \
    {key, flag, false, help, range}, [](const PlanOptions& o) { return json(o.member); }, \
        [](PlanOptions& o, const Value& v) { o.member = v.num(); }                        \
  }
#define SPRAYPATH_INTEGER(key, flag, member, range, help)                                 \
  Entry {                                                                                 \
    {key, flag, false, help, range}, [](const PlanOptions& o) { return json(o.member); }, \
        [](PlanOptions& o, const Value& v) { o.member = v.integer(); }                    \
  }
#define SPRAYPATH_COUNT(key, flag, member, range, help)                                   \
  Entry {                                                                                 \
    {key, flag, false, help, range}, [](const PlanOptions& o) { return json(o.member); }, \
        [](PlanOptions& o, const Value& v) { o.member = v.count(); }                      \
  }
#define SPRAYPATH_SWITCH(key, flag, member, help)                                 \
  Entry {                                                                         \
    {key, flag, true, help}, [](const PlanOptions& o) { return json(o.member); }, \
        [](PlanOptions& o, const Value& v) { o.member = v.boolean(); }            \
  }

const std::vector<Entry>& table() {
  static const std::vector<Entry> entries = {
      // Preprocessing.
      Entry{{"background", "--background", false,
             "belt removal before planning: \"none\", \"auto\" (the dominant plane under the part) or its height, mm"},
            [](const PlanOptions& o) {
              const auto& bg = o.preprocess.background;
              return bg.mode == BackgroundMode::none        ? json("none")
                     : bg.mode == BackgroundMode::automatic ? json("auto")
                                                            : json(bg.height_mm);
            },
            [](PlanOptions& o, const Value& v) {
              auto& bg = o.preprocess.background;
              if (v.v.is_number())
                bg.mode = BackgroundMode::height, bg.height_mm = v.v.get<double>();
              else if (v.is("none"))
                bg.mode = BackgroundMode::none;
              else if (v.is("auto"))
                bg.mode = BackgroundMode::automatic;
              else
                v.bad("\"none\", \"auto\" or a height in mm");
            }},
      SPRAYPATH_NUMBER("background_tolerance_mm", "", preprocess.background.tolerance_mm, gt(0),
                       "points this close to the belt plane are belt, mm"),
      Entry{{"crop", "", false, "keep only the box [xmin, ymin, zmin, xmax, ymax, zmax], mm; null: no crop"},
            [](const PlanOptions& o) {
              const auto& c = o.preprocess.crop;
              return c ? json::array({c->min.x(), c->min.y(), c->min.z(), c->max.x(), c->max.y(), c->max.z()}) : json(nullptr);
            },
            [](PlanOptions& o, const Value& v) {
              if (v.v.is_null())
                o.preprocess.crop.reset();
              else if (v.v.is_array() && v.v.size() == 6 &&
                       std::all_of(v.v.begin(), v.v.end(), [](const json& x) { return x.is_number(); }))
                o.preprocess.crop = Aabb{Eigen::Vector3f(v.v[0].get<float>(), v.v[1].get<float>(), v.v[2].get<float>()),
                                         Eigen::Vector3f(v.v[3].get<float>(), v.v[4].get<float>(), v.v[5].get<float>())};
              else
                v.bad("null or [xmin, ymin, zmin, xmax, ymax, zmax]");
            }},
      SPRAYPATH_NUMBER("voxel_mm", "--voxel", preprocess.voxel_mm, ge(0), "voxel downsampling before planning, mm (0: off)"),
      SPRAYPATH_SWITCH("sor", "--sor", preprocess.sor, "statistical outlier removal before planning"),
      SPRAYPATH_INTEGER("sor_k", "", preprocess.sor_options.k, in(1, 256), "neighbours of the statistical outlier removal"),
      SPRAYPATH_NUMBER("sor_std", "", preprocess.sor_options.std_ratio, gt(0),
                       "statistical outlier removal: drop beyond mean + this × std of the neighbour distance"),
      SPRAYPATH_NUMBER("radius_mm", "", preprocess.radius.radius_mm, ge(0), "radius outlier removal radius, mm (0: off)"),
      SPRAYPATH_INTEGER("radius_min_neighbors", "", preprocess.radius.min_neighbors, ge(1),
                        "radius outlier removal: least neighbours within radius_mm"),
      SPRAYPATH_NUMBER("mesh_spacing_mm", "--mesh-spacing", mesh.spacing_mm, ge(0),
                       "a mesh input (faces) is planned as samples of its faces this far apart, mm (coarser beyond 500 k "
                       "samples; 0: its vertices)"),
      SPRAYPATH_NUMBER("outlier_radius_spacings", "", outliers.radius_spacings, ge(0),
                       "isolated points: fewer than outlier_min_neighbors within this many point spacings are dropped"),
      SPRAYPATH_INTEGER("outlier_min_neighbors", "", outliers.min_neighbors, in(1, 64),
                        "isolated points: the least neighbours within outlier_radius_spacings"),
      SPRAYPATH_NUMBER("debris_share", "", outliers.debris_share, in_co(0, 1),
                       "pieces smaller than this share of the largest are debris (left unplanned, still obstacles)"),
      SPRAYPATH_SWITCH("separate_parts", "", outliers.separate_parts, "plan each connected piece of the cloud as a part"),
      Entry{{"part", "--part", false,
             "which objects of the cloud to plan: \"all\" (each its own passes, one tool path), \"largest\", or N (the "
             "N-th largest); the others stay obstacles"},
            [](const PlanOptions& o) { return o.part == 0 ? json("all") : json(o.part); },
            [](PlanOptions& o, const Value& v) {
              if (v.is("all"))
                o.part = 0;
              else if (v.is("largest"))
                o.part = 1;
              else if (v.v.is_number_integer() && v.v.get<long long>() >= 1)
                o.part = v.v.get<std::size_t>();
              else
                v.bad("\"all\", \"largest\" or a part number >= 1");
            }},
      SPRAYPATH_NUMBER("visibility_gap_spacings", "", visibility.gap_spacings, ge(0),
                       "points under another surface by a gap of more than this many spacings are not planned (0: off)"),
      Entry{{"regions", "--regions", false,
             "which surface is planned: \"all\" (the top and every wall the scan shows, each from its own side), "
             "\"top\" (the top only, from one side; walls figured apart) or \"auto\" (all for a scan with side "
             "views, from a rig of several sensors; else top)"},
            [](const PlanOptions& o) { return json(toString(o.regions)); },
            [](PlanOptions& o, const Value& v) {
              const auto mode = v.v.is_string() ? parseRegionMode(v.v.get<std::string>()) : std::nullopt;
              if (!mode) v.bad("\"all\", \"top\" or \"auto\"");
              o.regions = *mode;
            }},
      SPRAYPATH_NUMBER("region_wall_angle_deg", "", region.wall_angle_deg, in_oc(0, 90),
                       "regions: surface turned more than this from the top's normal is a wall, deg"),
      SPRAYPATH_NUMBER("region_group_angle_deg", "", region.group_angle_deg, in_oc(0, 90),
                       "regions: wall surface within this of a region's first normal joins it, deg"),
      SPRAYPATH_NUMBER("region_min_area_mm2", "", region.min_area_mm2, ge(0),
                       "regions: a smaller wall region is not planned on its own (figured apart), mm²"),
      // Pose and slicing.
      Entry{{"pass_direction", "--pass-direction", false,
             "\"paper\" (passes across the longest extent), \"long\" (along it), or an angle in base xy, deg"},
            [](const PlanOptions& o) {
              return o.frame.direction == PassDirection::paper     ? json("paper")
                     : o.frame.direction == PassDirection::longest ? json("long")
                                                                   : json(o.frame.angle_deg);
            },
            [](PlanOptions& o, const Value& v) {
              if (v.v.is_number())
                o.frame.direction = PassDirection::angle, o.frame.angle_deg = v.v.get<double>();
              else if (v.is("paper"))
                o.frame.direction = PassDirection::paper;
              else if (v.is("long"))
                o.frame.direction = PassDirection::longest;
              else
                v.bad("\"paper\", \"long\" or degrees");
            }},
      Entry{{"path_interval_mm", "--path-interval", false,
             "largest distance between passes, mm, or \"auto\": the plane layout whose film, simulated on the part, "
             "is the most even and no less even than the default's (pass placement; uniformity_tolerance bounds "
             "the raster CV of the layouts tried)",
             gt(0)},
            [](const PlanOptions& o) { return o.auto_interval ? json("auto") : json(o.slice.interval_mm); },
            [](PlanOptions& o, const Value& v) {
              if (v.is("auto"))
                o.auto_interval = true;
              else
                o.auto_interval = false, o.slice.interval_mm = v.num();
            }},
      SPRAYPATH_NUMBER("uniformity_tolerance", "--uniformity-tolerance", spacing.tolerance, in_oo(0, 1),
                       "largest raster film CV for path_interval_mm \"auto\", (0, 1)"),
      Entry{{"slice_band", "--slice-band", false, "band round each plane: \"adaptive\" or \"paper\" (a/2)"},
            [](const PlanOptions& o) { return json(o.slice.band == BandMode::paper ? "paper" : "adaptive"); },
            [](PlanOptions& o, const Value& v) {
              if (v.is("paper"))
                o.slice.band = BandMode::paper;
              else if (v.is("adaptive"))
                o.slice.band = BandMode::adaptive;
              else
                v.bad("\"paper\" or \"adaptive\"");
            }},
      SPRAYPATH_NUMBER("band_factor", "", slice.band_factor, in(1, 100), "adaptive band half-width in point spacings"),
      SPRAYPATH_NUMBER("gap_factor", "", slice.gap_factor, gt(1),
                       "a slice splits where points are more than this many spacings apart"),
      SPRAYPATH_NUMBER("pair_factor", "", slice.pair_factor, ge(1), "slice point pairs at most this many spacings apart"),
      SPRAYPATH_SWITCH("arc_length_spacing", "", slice.arc_length_spacing, "planes evenly spaced by arc length over the part"),
      SPRAYPATH_COUNT("min_segment_points", "", slice.min_segment_points, ge(2), "shorter slice fragments are dropped, points"),
      SPRAYPATH_NUMBER("knot_spacing_mm", "--knot-spacing", spline.knot_spacing_mm, gt(0), "B-spline knot spacing, mm"),
      SPRAYPATH_NUMBER("step_mm", "--step", spline.step_mm, gt(0), "waypoint spacing along the passes, mm"),
      SPRAYPATH_INTEGER("normal_k", "--normal-k", normals.k, in(3, 512), "neighbours for normals from the original cloud"),
      SPRAYPATH_NUMBER("normal_radius_factor", "", normals.radius_factor, gt(0), "normals: neighbours within this many spacings"),
      SPRAYPATH_NUMBER("normal_inlier_sigmas", "", normals.inlier_sigmas, in(0, 20),
                       "normals: neighbours this many robust sigmas off the plane are refitted without (0: fit once)"),
      SPRAYPATH_NUMBER("standoff_mm", "--standoff", pose.standoff_mm, gt(0), "gun to surface distance, mm"),
      SPRAYPATH_NUMBER("normal_smoothing_mm", "--normal-smoothing", pose.normal_smoothing_mm, ge(0),
                       "sigma of the spray-axis smoothing along a pass, mm (0: off)"),
      SPRAYPATH_NUMBER("max_axis_turn_deg_per_mm", "--max-axis-turn", pose.max_axis_turn_deg_per_mm, ge(0),
                       "the fastest the spray axis turns along a pass, deg per mm of gun travel (0: no bound); smoothed "
                       "further where it would turn faster"),
      SPRAYPATH_NUMBER("max_axis_smoothing_deg", "", pose.max_axis_smoothing_deg, in(0, 45),
                       "the most that bound turns an axis from its smoothed normal, deg"),
      SPRAYPATH_NUMBER("gap_margin_share", "", pose.gap_margin_share, in_co(0, 0.5),
                       "at an interior gap of width g the margin is at most this × g"),
      SPRAYPATH_NUMBER("margin_mm", "--margin", margin_mm, finite(),
                       "overspray margin of the surface passes past the edge, mm; < 0: the spray radius, a quarter of it "
                       "with edge passes"),
      // Edge passes.
      Entry{{"edges", "--edges", false, "edge patch passes: \"after\", \"before\", \"off\" or \"only\" (no surface passes)"},
            [](const PlanOptions& o) { return json(toString(o.edges.mode)); },
            [](PlanOptions& o, const Value& v) {
              const auto mode = v.v.is_string() ? parseEdgeMode(v.v.get<std::string>()) : std::nullopt;
              if (!mode) v.bad("\"after\", \"before\", \"off\" or \"only\"");
              o.edges.mode = *mode;
            }},
      SPRAYPATH_INTEGER("edge_k", "", edges.boundary.k, in(4, 256), "boundary detection: neighbours per point"),
      SPRAYPATH_NUMBER("edge_radius_mm", "", edges.boundary.radius_mm, ge(0),
                       "boundary detection: neighbours within, mm (0: k only)"),
      SPRAYPATH_NUMBER("edge_angle_deg", "", edges.boundary.angle_threshold_deg, in_oo(0, 360),
                       "boundary detection: a gap between neighbours wider than this is a rim, deg"),
      SPRAYPATH_NUMBER("edge_inlier_sigmas", "", edges.boundary.inlier_sigmas, in(0, 20),
                       "boundary detection: plane refit without neighbours this many robust sigmas off (0: fit once)"),
      SPRAYPATH_NUMBER("edge_cluster_factor", "", edges.cluster_factor, gt(0), "edge clustering distance in point spacings"),
      SPRAYPATH_NUMBER("edge_height_weight", "", edges.height_weight, in_oc(0, 1),
                       "how much height along the part normal counts in edge clustering"),
      SPRAYPATH_COUNT("edge_min_points", "", edges.min_cluster_points, ge(1), "smaller edge clusters are noise, points"),
      SPRAYPATH_NUMBER("edge_min_length_mm", "", edges.min_length_mm, ge(0), "shorter closed contours get no pass, mm"),
      SPRAYPATH_NUMBER("edge_open_min_length_mm", "", edges.open_min_length_mm, ge(0),
                       "shorter open contours (or their smooth stretches) get no pass, mm"),
      SPRAYPATH_NUMBER("edge_max_turn_deg_per_10mm", "", edges.max_turn_deg_per_10mm, in_oc(0, 180),
                       "a plausible rim turns at most this within 10 mm, deg"),
      SPRAYPATH_NUMBER("edge_tilt_deg", "--edge-tilt", edges.tilt_deg, in(0, 80),
                       "lean the gun outward over the rim, deg (30-45 reaches the side faces)"),
      SPRAYPATH_NUMBER("edge_knot_spacing_mm", "", edges.knot_spacing_mm, gt(0), "edge B-spline knot spacing, mm"),
      Entry{{"edge_offset_mm", "--edge-offset", false,
             "move the outer edge path outward (+) or inward (-) from the rim, mm, or \"auto\": half the spray footprint "
             "across the pass"},
            [](const PlanOptions& o) { return o.edges.offset_mm ? json(*o.edges.offset_mm) : json("auto"); },
            [](PlanOptions& o, const Value& v) {
              if (v.is("auto"))
                o.edges.offset_mm.reset();
              else
                o.edges.offset_mm = v.num();
            }},
      SPRAYPATH_NUMBER("edge_hole_offset_mm", "--edge-hole-offset", edges.hole_offset_mm, finite(),
                       "move the edge paths round holes into the hole (+), mm"),
      // Spray and film.
      SPRAYPATH_NUMBER("gun_speed_mm_s", "--gun-speed", gun_speed_mm_s, gt(0), "gun speed, mm/s"),
      SPRAYPATH_NUMBER("target_thickness_um", "--target-thickness", target_thickness_um, ge(0),
                       "dry film to aim for, um: sets the gun speed from the deposition rate (0: use gun_speed_mm_s)"),
      Entry{{"spray_model", "--model,--spray-model", false, "deposition footprint: \"beta\" or \"double-beta\""},
            [](const PlanOptions& o) { return json(toString(o.spray.kind)); },
            [](PlanOptions& o, const Value& v) {
              const auto kind = v.v.is_string() ? parseSprayModelKind(v.v.get<std::string>()) : std::nullopt;
              if (!kind) v.bad("\"beta\" or \"double-beta\"");
              o.spray.kind = *kind;
            }},
      SPRAYPATH_NUMBER("spray_radius_mm", "--spray-radius", spray.radius_mm, gt(0),
                       "beta footprint radius R at the standoff, mm"),
      SPRAYPATH_NUMBER("spray_beta", "--beta", spray.beta, in(1, 20), "beta footprint exponent"),
      Entry{{"spray_axes_mm", "--spray-axes", false, "double-beta semi-axes [A across, B along the pass], mm", gt(0)},
            [](const PlanOptions& o) {
              return json::array({o.spray.semi_axis_y_mm, o.spray.semi_axis_x_mm});
            },
            [](PlanOptions& o, const Value& v) {
              if (!v.v.is_array() || v.v.size() != 2 || !v.v[0].is_number() || !v.v[1].is_number() ||
                  !v.range.contains(v.v[0].get<double>()) || !v.range.contains(v.v[1].get<double>()))
                v.bad("[a across, b along], each > 0 mm (on the command line: A,B)");
              o.spray.semi_axis_y_mm = v.v[0].get<double>(), o.spray.semi_axis_x_mm = v.v[1].get<double>();
            }},
      SPRAYPATH_NUMBER("spray_beta1", "--beta1", spray.beta1, in(1, 20), "double-beta exponent across the pass"),
      SPRAYPATH_NUMBER("spray_beta2", "--beta2", spray.beta2, in(1, 20), "double-beta exponent along the pass"),
      SPRAYPATH_NUMBER("deposition_rate_ml_min", "--deposition-rate", spray.deposition_rate_ml_min, gt(0),
                       "dry-film volume the gun lays down, ml/min"),
      SPRAYPATH_SWITCH("simulate", "--simulate", simulate, "simulate the film on the planned cloud and report its uniformity"),
      Entry{{"optimise", "--optimise", false,
             "\"film\": solve the gun speed along every pass against the target film (target_thickness_um, or the mean "
             "at gun_speed_mm_s) over the whole facing surface, within min/max_speed_mm_s and max_accel_mm_s2 (implies "
             "simulate); \"off\": the planned speed"},
            [](const PlanOptions& o) { return json(toString(o.optimise)); },
            [](PlanOptions& o, const Value& v) {
              if (v.is("film"))
                o.optimise = FilmOptimisation::film;
              else if (v.is("off"))
                o.optimise = FilmOptimisation::off;
              else
                v.bad("\"film\" or \"off\"");
            }},
      SPRAYPATH_NUMBER("min_speed_mm_s", "--min-speed", speeds.min_speed_mm_s, gt(0),
                       "optimise film: the slowest gun speed on a spraying segment, mm/s"),
      SPRAYPATH_NUMBER("max_speed_mm_s", "--max-speed", speeds.max_speed_mm_s, gt(0),
                       "optimise film: the fastest, mm/s (at least min_speed_mm_s)"),
      SPRAYPATH_NUMBER("max_accel_mm_s2", "--max-accel", speeds.max_accel_mm_s2, gt(0),
                       "optimise film: how fast the speed may change along a pass (|v2² - v1²| <= 2 a s), mm/s²"),
      SPRAYPATH_NUMBER("film_floor", "", speeds.floor, in(0, 1),
                       "optimise film: a sample thinner than this share of the target is lifted by the floor term"),
      SPRAYPATH_NUMBER("film_floor_weight", "", speeds.floor_weight, ge(0),
                       "optimise film: weight of the floor term against the area-weighted deviation (0: plain least squares)"),
      SPRAYPATH_INTEGER("optimise_sweeps", "", speeds.max_sweeps, in(1, 100000),
                        "optimise film: coordinate-descent sweeps at most"),
      SPRAYPATH_NUMBER("film_sample_spacing_mm", "", film_model.sample_spacing_mm, gt(0),
                       "optimise film: the surface samples of the film model are this far apart, mm"),
      SPRAYPATH_SWITCH("film_rim_samples", "", film_model.rim_samples,
                       "optimise film: the model also samples the rim, a point per cube where the least surface is round it"),
      SPRAYPATH_SWITCH("simulate_occlusion", "--occlusion", coating.occlusion,
                       "with simulate: points hidden from the gun by the part get no paint"),
      SPRAYPATH_NUMBER("simulate_step_mm", "", coating.step_mm, ge(0), "gun sample step of the simulation, mm (0: R / 25)"),
      SPRAYPATH_NUMBER("simulate_depth_mm", "", coating.depth_mm, finite(),
                       "surface deeper than standoff + this gets no paint, mm (< 0: half the standoff)"),
      SPRAYPATH_NUMBER("interior_distance_mm", "", coating.interior_distance_mm, finite(),
                       "the film's interior is farther than this from the rim, mm (< 0: R / 2)"),
      SPRAYPATH_NUMBER("wall_angle_deg", "", coating.wall_angle_deg, in_oc(0, 90),
                       "surface steeper than this to the spray side is a wall, figured apart, deg (90: none)"),
      SPRAYPATH_NUMBER("film_cv_tolerance", "", film_cv_tolerance, in_oc(0, 1),
                       "with simulate: warn when the interior film CV is above this"),
      // Coverage and clearance.
      SPRAYPATH_NUMBER("min_coverage", "--min-coverage", min_coverage, in(0, 1),
                       "least share of the part within reach of a spraying pass, else refuse (0: no check)"),
      Entry{{"min_clearance_mm", "--min-clearance", false,
             "least distance from the gun to the part and belt on every move, mm; null: half the standoff", gt(0)},
            [](const PlanOptions& o) { return o.min_clearance_mm ? json(*o.min_clearance_mm) : json(nullptr); },
            [](PlanOptions& o, const Value& v) {
              if (v.v.is_null())
                o.min_clearance_mm.reset();
              else
                o.min_clearance_mm = v.num();
            }},
      SPRAYPATH_NUMBER("travel_margin_mm", "", clearance.travel_margin_mm, ge(0),
                       "the travel plane is this far above the highest point + the minimum clearance, mm"),
      SPRAYPATH_NUMBER("max_backoff_mm", "", clearance.max_backoff_mm, ge(0),
                       "a waypoint too close may move back along its gun axis this far, mm (0: never)"),
      SPRAYPATH_NUMBER("max_tilt_deg", "", clearance.max_tilt_deg, in(0, 60),
                       "then it may turn about its aim point away from the obstacle this far, deg (0: never)"),
      SPRAYPATH_NUMBER("tilt_rate_deg_per_mm", "", clearance.tilt_rate_deg_per_mm, gt(0),
                       "how fast that tilt may change along a pass, deg per mm of gun travel"),
      SPRAYPATH_NUMBER("repair_margin_mm", "", clearance.repair_margin_mm, ge(0),
                       "repaired waypoints keep this much more than the minimum clearance, mm"),
      SPRAYPATH_NUMBER("clearance_cell_mm", "", clearance.cell_mm, ge(0),
                       "the clearance height map's cell, mm (0: the point spacing within [1, 5])"),
      SPRAYPATH_NUMBER("approach_mm", "", motion.approach_mm, ge(0),
                       "approach and retract distance that the clearance check assumes (back along the spray axis, up for a gun "
                       "turned over 60° from down), mm"),
      SPRAYPATH_NUMBER("travel_speed_mm_s", "", motion.travel_speed_mm_s, gt(0),
                       "approach, retract and travel speed of the motions checked, mm/s"),
      // Keep-out and paint-only zones.
      Entry{{"scan_gaps", "--scan-gap", false,
             "belt bands the scan holds no frames for, [from, to] mm along y or a list of them (line mode: a part's "
             "frames_missing_in_part; the flag: FROM,TO): pieces facing each other across one are one part and no rim "
             "opens along it; [] none"},
            scanGapsJson,
            setScanGaps},
      Entry{{"keep_out", "--keep-out", false,
             "zones not to paint: a box [xmin, ymin, zmin, xmax, ymax, zmax] (base frame, mm), zone objects {name, box | "
             "polygon + z_mm, frame base|part, obstacle} or a list of them, or a JSON file holding them; null: none "
             "(docs/zones.md)"},
            [](const PlanOptions& o) { return json::parse(zonesToJson(o.zones.zones, Zone::Kind::keep_out)); },
            [](PlanOptions& o, const Value& v) { setZones(o, v, Zone::Kind::keep_out); }},
      Entry{{"paint_only", "--paint-only", false,
             "the only zones to paint, as keep_out (no obstacles); the gun is off outside them all; null: paint everywhere"},
            [](const PlanOptions& o) { return json::parse(zonesToJson(o.zones.zones, Zone::Kind::paint_only)); },
            [](PlanOptions& o, const Value& v) { setZones(o, v, Zone::Kind::paint_only); }},
      Entry{{"keep_out_mask", "--keep-out-mask", false,
             "a point cloud file (base frame, mm): the surface within keep_out_mask_radius_mm of its points is a keep-out; "
             "null: none"},
            [](const PlanOptions& o) { return o.zones.mask_file.empty() ? json(nullptr) : json(o.zones.mask_file); },
            [](PlanOptions& o, const Value& v) {
              o.zones.mask.clear(), o.zones.mask_file.clear();
              if (v.v.is_null()) return;
              o.zones.mask_file = v.text();
              o.zones.mask = readFile(o.zones.mask_file).cloud.points;
              if (o.zones.mask.empty()) v.bad("a point cloud file with points");
            }},
      SPRAYPATH_NUMBER("keep_out_mask_radius_mm", "", zones.mask_radius_mm, gt(0),
                       "the mask's keep-out reaches this far from its points, mm"),
      SPRAYPATH_NUMBER("zone_margin_mm", "--zone-margin", zones.margin_mm, finite(),
                       "the gun is off while its aim point is this close to a keep-out or to leaving the paint-only zones, "
                       "mm; < 0: where the film beside a pass falls to 10 % of its peak"),
  };
  return entries;
}

#undef SPRAYPATH_NUMBER
#undef SPRAYPATH_INTEGER
#undef SPRAYPATH_COUNT
#undef SPRAYPATH_SWITCH

const Entry& entry(std::string_view key) {
  for (const Entry& e : table())
    if (e.spec.key == key) return e;
  throw Error(ErrorKind::usage,
              fmt::format("configuration: unknown option '{}' (spraypath plan --print-config lists them)", key));
}

}  // namespace

struct ConfigValue::Parsed {  // NOLINT(bugprone-exception-escape): json's default constructor does not throw
  nlohmann::json v;
};

ConfigValue::ConfigValue(std::string_view text, std::string name, OptionRange range)
    : p_(std::make_unique<Parsed>()), name_(std::move(name)), range_(range) {
  try {
    p_->v = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw Error(ErrorKind::usage, fmt::format("{}: '{}' is not a value", name_, text));
  }
}
ConfigValue::~ConfigValue() = default;
bool ConfigValue::isNull() const { return p_->v.is_null(); }
bool ConfigValue::isNumber() const { return p_->v.is_number(); }
bool ConfigValue::isString() const { return p_->v.is_string(); }
bool ConfigValue::is(std::string_view word) const { return Value{p_->v, name_, range_}.is(word); }
double ConfigValue::number() const { return Value{p_->v, name_, range_}.num(); }
int ConfigValue::integer() const { return Value{p_->v, name_, range_}.integer(); }
std::size_t ConfigValue::count() const { return Value{p_->v, name_, range_}.count(); }
bool ConfigValue::boolean() const { return Value{p_->v, name_, range_}.boolean(); }
std::string ConfigValue::text() const { return Value{p_->v, name_, range_}.text(); }
std::vector<double> ConfigValue::numbers(std::size_t n) const { return Value{p_->v, name_, range_}.numbers(n); }
std::string ConfigValue::json() const { return p_->v.dump(); }
void ConfigValue::bad(std::string_view what) const { Value{p_->v, name_, range_}.bad(what); }

bool OptionRange::contains(double v) const {
  return std::isfinite(v) && (min_open ? v > min : v >= min) && (max_open ? v < max : v <= max);
}

std::string OptionRange::text() const {
  const bool low = std::isfinite(min), high = std::isfinite(max);
  if (low && high) return fmt::format("in {}{:g}, {:g}{}", min_open ? '(' : '[', min, max, max_open ? ')' : ']');
  if (low) return fmt::format("{} {:g}", min_open ? ">" : ">=", min);
  if (high) return fmt::format("{} {:g}", max_open ? "<" : "<=", max);
  return "finite";
}

std::string PlanOptionSpec::describe() const {
  const bool any = !std::isfinite(range.min) && !std::isfinite(range.max);
  return any ? std::string(help) : fmt::format("{}; {}", help, range.text());
}

const std::vector<PlanOptionSpec>& planOptionSpecs() {
  static const std::vector<PlanOptionSpec> specs = [] {
    std::vector<PlanOptionSpec> s;
    for (const Entry& e : table()) s.push_back(e.spec);
    return s;
  }();
  return specs;
}

std::string planOptionValue(const PlanOptions& o, std::string_view key) { return entry(key).get(o).dump(); }

void setPlanOption(PlanOptions& o, std::string_view key, std::string_view value_json, std::string_view name) {
  const Entry& e = entry(key);
  json v;
  try {
    v = json::parse(value_json);
  } catch (const json::exception&) {
    throw Error(ErrorKind::usage, fmt::format("{}: '{}' is not a value", name, value_json));
  }
  e.set(o, Value{v, name, e.spec.range});
}

std::string planOptionTableMarkdown() {
  auto cell = [](std::string_view text) {  // a table cell: its pipes escaped
    std::string out;
    for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  const PlanOptions defaults;
  std::string t = "| key | flag | default | accepts | meaning |\n|---|---|---|---|---|\n";
  for (const Entry& e : table()) {
    const PlanOptionSpec& s = e.spec;
    const bool any = !std::isfinite(s.range.min) && !std::isfinite(s.range.max);
    t += fmt::format("| `{}` | {} | `{}` | {} | {} |\n", s.key, s.flag.empty() ? "—" : cell(fmt::format("`{}`", s.flag)),
                     cell(e.get(defaults).dump()),
                     s.is_switch ? "true, false"
                     : any       ? "—"
                                 : cell(s.range.text()),
                     cell(s.help));
  }
  return t;
}

}  // namespace spraypath
