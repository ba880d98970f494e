// Keep-out and paint-only zones: their geometry and file form, the gun turned off along a pass
// against the distances by hand, and on a scanned door: no spraying within the margin the spray
// model gives (its closed form), the film inside a keep-out against the film outside, the area
// left out of the figures against the zone's true area on the door, a mask cloud as a keep-out,
// a fixture kept clear of every motion, paint-only zones and zones in the part's frame.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"
#include "spraypath/zones.hpp"

namespace sp = spraypath;

namespace {

sp::Zone box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return sp::zonesFromJson(fmt::format("[{}, {}, {}, {}, {}, {}]", x0, y0, z0, x1, y1, z1), sp::Zone::Kind::keep_out, "test")
      .front();
}

// A straight pass along x at y = 0 over a flat surface at z = 0, a waypoint every 5 mm.
sp::ToolPath straightPass(double length_mm) {
  sp::ToolPath path;
  sp::Pass& p = path.passes.emplace_back();
  p.part = 1;
  for (double x = 0; x <= length_mm + 1e-9; x += 5) {
    sp::Waypoint w;
    w.surface_point = {x, 0, 0};
    w.position = {x, 0, 110};
    p.waypoints.push_back(w);
  }
  return path;
}

// The door of the film tests, scanned with noise and outliers.
const sp::PointCloud& door() {
  static const sp::PointCloud cloud = [] {
    sp::ScannerOptions so;
    so.noise_mm = 0.1, so.outliers = 0.005, so.seed = 21;
    return sp::synthesize(sp::makePart("door"), so).cloud;
  }();
  return cloud;
}

// The margin the spray model gives by hand: (1 − y²/A²)^e = 0.1.
double modelMargin(const sp::SprayModel& m) { return m.maxRadius() * std::sqrt(1 - std::pow(0.1, 1 / m.crossExponent())); }

const sp::PointCloud& filmCloudOf(const sp::PlanResult& r) { return r.planned_cloud.empty() ? door() : r.planned_cloud; }

// Area-weighted mean film over the points `inside` picks, and the area.
std::pair<double, double> meanFilm(const sp::PlanResult& r, const std::function<bool(const Eigen::Vector3f&)>& inside) {
  const sp::PointCloud& cloud = filmCloudOf(r);
  const sp::CoatingResult& c = *r.coating;
  double film = 0, area = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (c.on_surface[i] && inside(cloud.points[i])) film += c.thickness_um[i] * c.area_mm2[i], area += c.area_mm2[i];
  return {area > 0 ? film / area : 0, area};
}

std::size_t count(const sp::Diagnostics& d, sp::DiagnosticCode code) {
  return static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [&](const sp::Diagnostic& x) { return x.code == code; }));
}

}  // namespace

TEST(Zones, DistancesToABoxAndAnLShapedOutline) {
  const sp::Zone b = box(0, 0, -10, 100, 50, 10);
  EXPECT_NEAR(b.lateralDistance({50, 25, 0}), -25, 1e-9);  // inside: minus the distance to the nearest side
  EXPECT_NEAR(b.lateralDistance({130, 25, 0}), 30, 1e-9);
  EXPECT_NEAR(b.lateralDistance({103, 54, 0}), 5, 1e-9);  // off a corner
  EXPECT_TRUE(b.spans({0, 0, 10}));
  EXPECT_FALSE(b.spans({0, 0, 10.5}));
  const auto l =
      sp::zonesFromJson(R"({"name": "L", "polygon": [[0,0],[100,0],[100,40],[40,40],[40,100],[0,100]], "z_mm": [-5, 5]})",
                        sp::Zone::Kind::paint_only, "paint_only");
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0].name, "L");
  EXPECT_NEAR(l[0].lateralDistance({70, 70, 0}), 30, 1e-9);                    // in the notch: to the inner side x = 40
  EXPECT_NEAR(l[0].lateralDistance({110, 50, 0}), 10 * std::sqrt(2.0), 1e-9);  // off the corner (100, 40)
  EXPECT_NEAR(l[0].lateralDistance({20, 70, 0}), -20, 1e-9);
  // Read back what is written.
  const std::string text = sp::zonesToJson(l, sp::Zone::Kind::paint_only);
  const auto again = sp::zonesFromJson(text, sp::Zone::Kind::paint_only, "again");
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].outline, l[0].outline);
  EXPECT_EQ(sp::zonesToJson(l, sp::Zone::Kind::keep_out), "null");
}

TEST(Zones, FileFormsAndTheirErrorsNameTheKey) {
  auto fails = [](const std::string& json, const std::string& words) {
    try {
      (void)sp::zonesFromJson(json, sp::Zone::Kind::keep_out, "keep_out");
      ADD_FAILURE() << json;
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  fails("[1, 2, 3]", "6 numbers");
  fails("[0, 0, 0, -1, 1, 1]", "min < max");
  fails(R"({"box": [0,0,0,1,1,1], "colour": "red"})", "unknown key 'colour'");
  fails(R"({"name": "hook"})", "box or a polygon");
  fails(R"({"polygon": [[0,0],[1,0],[1,1]], "frame": "part", "obstacle": true})", "obstacle");
  fails(R"([{"box": [0,0,0,1,1,1]}, {"polygon": [[0,0]]}])", "keep_out[1]");
  EXPECT_EQ(sp::zonesFromJson("[[0,0,0,1,1,1], [2,2,2,3,3,3]]", sp::Zone::Kind::keep_out, "k").size(), 2u);
  EXPECT_TRUE(sp::zonesFromJson("null", sp::Zone::Kind::keep_out, "k").empty());
}

TEST(Zones, TheGunIsOffWhereAnAimPointComesWithinTheMarginAndEmptyPassesGo) {
  sp::ZoneOptions o;
  o.zones.push_back(box(200, -50, -10, 300, 50, 10));
  const sp::ZoneMap map(o, 20);
  sp::ToolPath path = straightPass(500);
  sp::ToolPath far = straightPass(100);  // a second pass wholly inside a paint-only zone's margin is taken out below
  const sp::ZoneResult r = sp::keepOutOfZones(path, map, {nullptr});
  const auto& w = path.passes[0].waypoints;
  double off_mm = 0;
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const double a = w[i].surface_point.x(), b = w[i + 1].surface_point.x();
    const bool near = (a >= 180 && a <= 320) || (b >= 180 && b <= 320);
    EXPECT_EQ(w[i].spray, !near) << a;
    if (!w[i].spray) off_mm += b - a;
  }
  EXPECT_NEAR(off_mm, 150, 1e-9);  // segments with an end in [180, 320]: from 175 to 325
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.diagnostics[0].code, sp::DiagnosticCode::zone_gun_off);
  EXPECT_NEAR(r.diagnostics[0].figures.at("length_mm"), 150, 1e-9);
  EXPECT_NE(r.diagnostics[0].message.find("keep-out 1"), std::string::npos);
  // A paint-only zone far from the pass: nothing to spray, the pass is taken out.
  sp::ZoneOptions only;
  only.zones = sp::zonesFromJson("[1000, 1000, -10, 1200, 1200, 10]", sp::Zone::Kind::paint_only, "paint_only");
  const sp::ZoneResult g = sp::keepOutOfZones(far, sp::ZoneMap(only, 0), {nullptr});
  EXPECT_TRUE(far.passes.empty());
  EXPECT_EQ(g.passes_dropped, 1u);
}

TEST(Zones, AKeepOutOnADoorGetsAMistAndIsLeftOutOfTheFigures) {
  sp::PlanOptions o;
  o.simulate = true;
  o.zones.zones = sp::zonesFromJson(R"({"name": "label", "box": [-50, 200, -10, 50, 300, 100]})", sp::Zone::Kind::keep_out, "k");
  const sp::PlanResult r = sp::plan(door(), o);
  const double margin = modelMargin(o.spray);
  EXPECT_NEAR(margin, 103.4, 0.1);
  // No spraying segment has an end whose aim point is within the margin of the label.
  const sp::Zone& label = o.zones.zones.front();
  std::size_t off = 0;
  for (const auto& p : r.path.passes)
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
      if (!p.waypoints[i].spray) {
        ++off;
        continue;
      }
      for (const auto* w : {&p.waypoints[i], &p.waypoints[i + 1]})
        ASSERT_GT(label.lateralDistance(w->surface_point), margin - 1e-6) << "a spraying segment near the label";
    }
  EXPECT_GT(off, 50u);
  // The label gets a mist: under 15 % of the film beside it, 200 mm away.
  auto in = [](const Eigen::Vector3f& p) { return p.x() > -50 && p.x() < 50 && p.y() > 200 && p.y() < 300; };
  auto away = [](const Eigen::Vector3f& p) {
    return std::abs(p.x()) > 250 && std::abs(p.x()) < 280 && p.y() > 100 && p.y() < 400;
  };
  const auto [inside_um, inside_mm2] = meanFilm(r, in);
  const auto [away_um, away_mm2] = meanFilm(r, away);
  EXPECT_NEAR(inside_mm2, 100 * 100, 300);
  EXPECT_LT(inside_um, 0.15 * away_um) << inside_um << " µm in the label, " << away_um << " µm away";
  // Left out of the figures: the label's true area on the door.
  ASSERT_TRUE(r.coating);
  EXPECT_NEAR(r.coating->kept_out_area_mm2, 100 * 100, 300);
  EXPECT_EQ(count(r.diagnostics, sp::DiagnosticCode::zone_gun_off), 1u);
  EXPECT_EQ(count(r.diagnostics, sp::DiagnosticCode::zone_left_out), 1u);
  // A mask cloud of the label's points keeps the same surface out.
  sp::PlanOptions m;
  m.simulate = true;
  for (const auto& p : door().points)
    if (in(p)) m.zones.mask.push_back(p);
  m.zones.mask_radius_mm = 1;
  const sp::PlanResult rm = sp::plan(door(), m);
  ASSERT_TRUE(rm.coating);
  EXPECT_NEAR(rm.coating->kept_out_area_mm2, 100 * 100, 400);
  EXPECT_LT(meanFilm(rm, in).first, 0.15 * meanFilm(rm, away).first);
}

TEST(Zones, AFixtureIsKeptClearOfEveryMotion) {
  sp::PlanOptions o;
  o.zones.zones = sp::zonesFromJson(R"({"name": "hook", "box": [-20, 240, 0, 20, 260, 150], "obstacle": true})",
                                    sp::Zone::Kind::keep_out, "k");
  const sp::PlanResult r = sp::plan(door(), o);
  ASSERT_TRUE(r.path.safe.value_or(false));
  // Independently of the clearance stage: every gun position keeps the minimum clearance from the
  // hook's box (the straight moves between them are the clearance stage's own check).
  const Eigen::AlignedBox3d hook(Eigen::Vector3d(-20, 240, 0), Eigen::Vector3d(20, 260, 150));
  std::size_t near = 0;
  for (const auto& p : r.path.passes)
    for (const auto& w : p.waypoints) {
      EXPECT_GE(hook.exteriorDistance(w.position), o.minClearance() - 1e-6) << w.position.transpose();
      near += hook.exteriorDistance(w.position) < 120;
    }
  EXPECT_GT(near, 0u);  // the passes do come by it
  EXPECT_GE(r.clearance.travel_height_mm, 150 + o.minClearance());
}

TEST(Zones, PaintOnlyAndPartFrameZones) {
  // Paint only the left half of the door: nothing sprays within the margin of its right half.
  sp::PlanOptions o;
  o.simulate = true;
  o.zones.zones = sp::zonesFromJson("[-400, -100, -10, 0, 700, 100]", sp::Zone::Kind::paint_only, "paint_only");
  o.zones.margin_mm = 40;
  const sp::PlanResult r = sp::plan(door(), o);
  for (const auto& p : r.path.passes)
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
      if (p.waypoints[i].spray) {
        ASSERT_LT(p.waypoints[i].surface_point.x(), -40 + 1e-6);
      }
    }
  auto right = [](const Eigen::Vector3f& q) { return q.x() > 150; };
  auto left = [](const Eigen::Vector3f& q) { return q.x() < -100 && q.x() > -250; };
  EXPECT_LT(meanFilm(r, right).first, 0.05 * meanFilm(r, left).first);
  EXPECT_NEAR(r.coating->kept_out_area_mm2, 300 * 500, 0.02 * 300 * 500);  // the right half of the 600 × 500 door
  // A keep-out in the part's frame follows the part: the same door turned 90° keeps the same
  // share of its film out.
  sp::PlanOptions pf;
  pf.simulate = true;
  pf.zones.zones = sp::zonesFromJson(R"({"box": [-60, -60, -50, 60, 60, 50], "frame": "part"})", sp::Zone::Kind::keep_out, "k");
  double kept[2];
  for (const int yaw : {0, 90}) {
    sp::ScannerOptions so;
    so.yaw_deg = yaw, so.noise_mm = 0.1, so.seed = 3;
    const sp::PlanResult rp = sp::plan(sp::synthesize(sp::makePart("door"), so).cloud, pf);
    kept[yaw / 90] = rp.coating->kept_out_area_mm2;
  }
  EXPECT_NEAR(kept[0], 120 * 120, 400);  // around the centroid, in the door's own plane
  EXPECT_NEAR(kept[1], kept[0], 200);
}

// The tool path keeps the zones and each part's frame, so that `simulate` leaves out what the plan did.
TEST(Zones, TheToolPathCarriesTheZonesAndThePartsFrames) {
  sp::PlanOptions o;
  o.zones.zones = sp::zonesFromJson(R"([{"name": "hinge", "box": [-60, -60, -50, 60, 60, 50], "frame": "part"},
                                        [-300, 0, -10, -250, 500, 100]])",
                                    sp::Zone::Kind::keep_out, "k");
  const sp::PlanResult r = sp::plan(door(), o);
  const sp::ToolPathDocument d = sp::parseToolPath(sp::toolPathToJson(r, o, {"door.ply", door().size(), "mm"}), "door");
  ASSERT_EQ(d.options.zones.zones.size(), 2u);
  EXPECT_EQ(d.options.zones.zones[0].name, "hinge");
  EXPECT_EQ(d.options.zones.zones[0].frame, sp::Zone::Frame::part);
  EXPECT_EQ(d.options.zones.zones[1].outline, o.zones.zones[1].outline);
  ASSERT_EQ(d.part_frames.size(), 1u);
  ASSERT_TRUE(d.part_frames[0]);
  EXPECT_LT((d.part_frames[0]->centroid - r.parts[0].frame.centroid).norm(), 1e-3);
  EXPECT_LT((d.part_frames[0]->axes - r.parts[0].frame.axes).norm(), 1e-6);
}
