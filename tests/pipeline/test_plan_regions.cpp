// A part with walls, scanned by a rig of a top and two side sensors, planned in spray regions
// (PlanOptions::regions all): the top as ever and each wall from its own side, the walls' film
// judged on the part's true solid (its faces sampled, the film simulated there), against the same
// part planned from the top only. A part without walls plans as before.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>

#include "spraypath/coating.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {

// The robot runs the whole program (every move between the passes too) and it is timed: the time
// home to home covers the gun-on time, and the moves into a pass that go by home are the ones the
// path marks (robot_travel_by_home names as many).
void expectRunAndTimed(const sp::PlanResult& r) {
  EXPECT_EQ(r.verdict, sp::Verdict::ok) << r.verdict_message;
  ASSERT_TRUE(r.program_joints.has_value()) << r.robot_moves_problem;
  EXPECT_TRUE(r.program_joints->joints.complete) << r.program_joints->joints.problem;
  ASSERT_TRUE(r.cycle.has_value());
  EXPECT_GT(r.cycle->gun_on_s, 0);
  EXPECT_GT(r.cycle->total_s, r.cycle->gun_on_s);
  const auto by_home = std::count_if(r.path.passes.begin(), r.path.passes.end(), [](const sp::Pass& p) { return p.via_home; });
  const sp::Diagnostic* said = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::robot_travel_by_home);
  EXPECT_EQ(said ? said->figures.at("passes") : 0.0, static_cast<double>(by_home));
}

// A part scanned as a line would scan it: three sensors, noise, air outliers, turned on the belt.
sp::SynthScan rigScanned(const std::string& part, double yaw_deg) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.air_outliers = 0.005;
  so.yaw_deg = yaw_deg;
  so.rig = sp::namedRig("top+sides", 600);
  return sp::synthesize(sp::makePart(part), so);
}

// The film of a plan on the part's true faces (base frame): every face sampled about every 2 mm
// with its own normal, the bottom and the foot under 10 mm (where the belt hides it) left out.
struct TrueFilm {
  sp::PointCloud samples;    // with normals
  std::vector<double> area;  // each sample's share of its face, mm²
  std::vector<double> um;    // the film there
  // Area-weighted mean over the samples a predicate keeps, and the share within ±15 % of `about`
  // (the mean itself when 0).
  template <class Keep>
  [[nodiscard]] std::pair<double, double> meanAndShare(Keep keep, double about = 0) const {
    double a = 0, t = 0;
    for (std::size_t i = 0; i < um.size(); ++i)
      if (keep(i)) a += area[i], t += area[i] * um[i];
    const double mean = t / a, ref = about > 0 ? about : mean;
    double in = 0;
    for (std::size_t i = 0; i < um.size(); ++i)
      if (keep(i) && std::abs(um[i] - ref) <= 0.15 * ref) in += area[i];
    return {mean, in / a};
  }
};

TrueFilm filmOnTheSolid(const sp::SynthScan& s, const sp::PartModel& part, const sp::PlanResult& r, const sp::PlanOptions& o) {
  TrueFilm f;
  const sp::Mesh& m = *part.solid;
  for (const auto& face : m.faces) {
    const Eigen::Vector3d a = s.part_to_base * m.vertices[face[0]].cast<double>();
    const Eigen::Vector3d b = s.part_to_base * m.vertices[face[1]].cast<double>();
    const Eigen::Vector3d c = s.part_to_base * m.vertices[face[2]].cast<double>();
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double area = n.norm() / 2;
    if (!(area > 0)) continue;
    n.normalize();
    const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(area) / 2.0 * 1.4)));
    const double share = area / (k * (k + 1) / 2.0);
    for (int i = 0; i < k; ++i)
      for (int j = 0; i + j < k; ++j) {
        const Eigen::Vector3d p = a + (i + 1.0 / 3) / k * (b - a) + (j + 1.0 / 3) / k * (c - a);
        if (n.z() < -0.5 || p.z() < 10) continue;
        f.samples.points.push_back(p.cast<float>());
        f.samples.normals.push_back(n.cast<float>());
        f.area.push_back(share);
      }
  }
  sp::CoatingOptions co;
  co.gun_speed_mm_s = o.gun_speed_mm_s;
  co.standoff_mm = o.pose.standoff_mm;
  co.wall_angle_deg = 90;  // every face is film, however steep
  const sp::KdTree tree(f.samples.points);
  const sp::CoatingResult film = sp::simulateCoating(f.samples, tree, sp::medianSpacing(tree), r.path, o.spray, co);
  f.um.assign(film.thickness_um.begin(), film.thickness_um.end());
  return f;
}

bool isTop(const TrueFilm& f, std::size_t i) { return f.samples.normals[i].z() > 0.7f; }
bool isWall(const TrueFilm& f, std::size_t i) { return std::abs(f.samples.normals[i].z()) < 0.7f; }

}  // namespace

// Each of the box's four walls is a region of its own, planned from its side: its passes run
// along it with the gun facing it, and on the true solid each wall gets the top's film (its mean
// within 15 %), and nine tenths of the whole visible surface lies within ±15 % of its mean (the
// acceptance of all-round parts); planned from the top alone the walls get a fraction.
TEST(PlanRegions, ABoxsWallsArePaintedFromTheirSides) {
  const double yaw = 17;
  const sp::SynthScan s = rigScanned("box", yaw);
  const sp::PartModel box = sp::makePart("box");
  const sp::PlanOptions all;  // regions auto: the rig's side views make it all
  const sp::PlanResult r = sp::plan(s.cloud, all);
  ASSERT_EQ(r.parts.size(), 5u) << "the top and four walls";
  EXPECT_EQ(r.parts.front().region, 0u);
  // The walls' outward normals in the base frame: the box's ±x, ±y turned by the yaw.
  std::vector<Eigen::Vector3d> faces;
  for (const double deg : {0.0, 90.0, 180.0, 270.0}) {
    const double t = (deg + yaw) * std::numbers::pi / 180;
    faces.emplace_back(std::cos(t), std::sin(t), 0);
  }
  std::map<std::size_t, Eigen::Vector3d> wall_direction;  // by region number: 1 to 4, in travel order
  for (std::size_t k = 1; k < r.parts.size(); ++k) {
    const sp::PartSummary& w = r.parts[k];
    EXPECT_GE(w.region, 1u);
    EXPECT_LE(w.region, 4u);
    double best = -1;
    for (const auto& n : faces) best = std::max(best, n.dot(w.direction));
    EXPECT_GT(best, std::cos(5 * std::numbers::pi / 180)) << "wall " << k << " faces one of the box's sides";
    EXPECT_GT(w.area_mm2, 0.6 * 300 * 120) << "a wall of 300 or 400 mm by 120 mm";
    wall_direction[w.region] = w.direction;
  }
  EXPECT_EQ(wall_direction.size(), 4u) << "each wall once";
  for (const sp::Pass& p : r.path.passes) {
    if (p.region == 0) continue;
    for (const sp::Waypoint& wp : p.waypoints) {
      const Eigen::Vector3d axis = wp.orientation * Eigen::Vector3d::UnitZ();  // the gun sprays along its z
      EXPECT_LT(axis.dot(wall_direction.at(p.region)), -0.8) << "the gun faces its wall";
    }
  }
  EXPECT_TRUE(r.path.safe.value_or(false));

  const TrueFilm f = filmOnTheSolid(s, box, r, all);
  const auto [top_mean, top_share] = f.meanAndShare([&](std::size_t i) { return isTop(f, i); });
  for (const auto& n : faces) {
    const auto [wall_mean, wall_share] =
        f.meanAndShare([&](std::size_t i) { return isWall(f, i) && n.dot(f.samples.normals[i].cast<double>()) > 0.9; });
    EXPECT_NEAR(wall_mean, top_mean, 0.15 * top_mean) << "the wall facing " << n.transpose() << " gets the top's film";
    EXPECT_GT(wall_share, 0.8) << "the wall facing " << n.transpose() << " even within ±15 % of its mean";
  }
  EXPECT_GT(top_share, 0.9);
  const double whole_share = f.meanAndShare([](std::size_t) { return true; }).second;
  EXPECT_GE(whole_share, 0.9) << "the whole visible surface within ±15 % of its mean";

  sp::PlanOptions top_only;
  top_only.regions = sp::RegionMode::top;
  const sp::PlanResult t = sp::plan(s.cloud, top_only);
  ASSERT_EQ(t.parts.size(), 1u);
  for (const sp::Pass& p : t.path.passes) EXPECT_EQ(p.region, 0u);
  const TrueFilm g = filmOnTheSolid(s, box, t, top_only);
  const double top_only_walls = g.meanAndShare([&](std::size_t i) { return isWall(g, i); }).first;
  EXPECT_LT(top_only_walls, 0.3 * g.meanAndShare([&](std::size_t i) { return isTop(g, i); }).first)
      << "from above the walls get overspray only";
  EXPECT_GT(whole_share, g.meanAndShare([](std::size_t) { return true; }).second + 0.1);
}

// A standing cylinder's curved wall: its regions (each a sixth or so of the round, the slivers
// between them merged in) cover the side, and their bands, laid on the curved wall itself with
// the film the neighbouring regions' bands lay over it, give the side the top's film; every part
// of the side gets at least half the mean, nine tenths of the whole within ±15 % of it.
TEST(PlanRegions, AStandingCylindersWallIsPaintedAllRound) {
  const sp::SynthScan s = rigScanned("cylinder_up", 17);
  const sp::PartModel cylinder = sp::makePart("cylinder_up");
  const sp::PlanOptions o;
  const sp::PlanResult r = sp::plan(s.cloud, o);
  ASSERT_GE(r.parts.size(), 4u) << "the top and the round wall in several regions";
  double wall_area = 0;
  for (const sp::PartSummary& p : r.parts)
    if (p.region > 0) wall_area += p.area_mm2;
  const double side_area = std::numbers::pi * 250 * 200;
  EXPECT_NEAR(wall_area, side_area, 0.15 * side_area) << "the whole side (less its foot, which the belt hides)";
  if (const sp::Diagnostic* d = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::walls_not_planned)) {
    EXPECT_LT(d->figures.at("area_mm2"), 0.03 * side_area) << "slivers left over: at most 3 % of the side";
  }
  EXPECT_TRUE(r.path.safe.value_or(false));
  const TrueFilm f = filmOnTheSolid(s, cylinder, r, o);
  const double top_mean = f.meanAndShare([&](std::size_t i) { return isTop(f, i); }).first;
  const double side_mean = f.meanAndShare([&](std::size_t i) { return isWall(f, i); }).first;
  EXPECT_NEAR(side_mean, top_mean, 0.15 * top_mean) << "the side gets the top's film";
  double side = 0, thin = 0;
  for (std::size_t i = 0; i < f.um.size(); ++i)
    if (isWall(f, i)) side += f.area[i], thin += f.um[i] < 0.5 * side_mean ? f.area[i] : 0;
  EXPECT_LT(thin / side, 0.03) << "at most 3 % of the side under half the mean";
  EXPECT_GE(f.meanAndShare([](std::size_t) { return true; }).second, 0.9) << "the whole within ±15 % of its mean";
}

// With a robot, a wall it cannot spray (the bundled IRB 2400 on its bundled base beside the belt:
// the box's walls facing away from it, out of reach; of those facing it, one its upper arm would
// enter the box to spray, one it cannot make the approach to once that one is out) is named with
// its area and why, and left out, never silently: its passes are gone, the rest of the part keeps
// its own and the arm runs all of it with its links clear, the tool path says how much is left
// unpainted.
TEST(PlanRegions, AWallTheRobotCannotSprayIsLeftOutWithItsArea) {
  const sp::SynthScan s = rigScanned("box", 17);
  sp::PlanOptions o;
  o.robot = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  const sp::PlanResult r = sp::plan(s.cloud, o);
  ASSERT_NE(sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::region_unreachable), nullptr);
  double left_out = 0;
  std::size_t walls_kept = 0;
  for (const sp::PartSummary& p : r.parts) {
    if (p.region == 0) {
      EXPECT_FALSE(p.unreachable_by_robot) << "the top is the plan: never left out";
      continue;
    }
    const bool has_passes =
        std::any_of(r.path.passes.begin(), r.path.passes.end(), [&](const sp::Pass& q) { return q.region == p.region; });
    if (p.unreachable_by_robot) {
      left_out += p.area_mm2;
      EXPECT_FALSE(has_passes) << "wall " << p.region << " left out";
      const Eigen::Vector3d from_base = p.centroid - o.robot->base.translation();
      const auto said = std::find_if(r.diagnostics.begin(), r.diagnostics.end(), [&](const sp::Diagnostic& d) {
        return d.code == sp::DiagnosticCode::region_unreachable && d.figures.at("region") == static_cast<double>(p.region);
      });
      ASSERT_NE(said, r.diagnostics.end()) << "wall " << p.region;
      if (said->message.find("cannot spray it") != std::string::npos)
        EXPECT_GT(p.direction.dot(from_base), 0) << "a wall out of reach faces away from the robot";
      else  // one it faces, but sprays with a link in the box, or cannot make the moves to
        EXPECT_TRUE(said->message.find("would come") != std::string::npos ||
                    said->message.find("cannot make the moves") != std::string::npos)
            << said->message;
    } else {
      walls_kept += has_passes ? 1 : 0;
    }
  }
  EXPECT_GT(left_out, 0.6 * 300 * 120);
  EXPECT_EQ(r.unpainted_area_mm2, left_out);
  double said = 0;  // one diagnostic per wall left out
  for (const sp::Diagnostic& x : r.diagnostics)
    if (x.code == sp::DiagnosticCode::region_unreachable) said += x.figures.at("area_mm2");
  EXPECT_NEAR(said, left_out, 1e-6 * left_out);
  EXPECT_GE(walls_kept, 1u) << "the walls it reaches keep their passes";
  const auto by_links = std::count_if(r.diagnostics.begin(), r.diagnostics.end(), [](const sp::Diagnostic& d) {
    return d.code == sp::DiagnosticCode::region_unreachable && d.message.find("'s upper arm would come") != std::string::npos;
  });
  EXPECT_EQ(by_links, 1) << "the wall its upper arm would enter the box to spray";
  ASSERT_TRUE(r.links.has_value());
  EXPECT_TRUE(r.links->safe) << "the rest with every link clear";
  ASSERT_TRUE(r.robot.has_value());
  for (const sp::PassJoints& pj : r.robot->passes) EXPECT_TRUE(pj.feasible) << "pass " << pj.pass << ": the rest it reaches";
  expectRunAndTimed(r);
}

// Placed where it reaches the whole box with its links clear (0.3 m nearer the belt than its
// bundled base, on a 250 mm riser; 0.2 m nearer on the floor its upper arm would enter the box over
// two walls), the arm paints every wall: nothing left out, the program runs and is timed.
TEST(PlanRegions, AnArmPlacedWhereItReachesPaintsEveryWallOfTheBox) {
  const sp::SynthScan s = rigScanned("box", 17);
  sp::PlanOptions o;
  o.robot = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  o.robot->base.translation() += Eigen::Vector3d(300, 0, 250);
  const sp::PlanResult r = sp::plan(s.cloud, o);
  EXPECT_EQ(sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::region_unreachable), nullptr);
  EXPECT_EQ(r.unpainted_area_mm2, 0.0);
  std::size_t walls = 0;
  for (const sp::PartSummary& p : r.parts) walls += p.region > 0 && p.passes > 0 ? 1 : 0;
  EXPECT_EQ(walls, 4u) << "the box's four walls";
  expectRunAndTimed(r);
}

// A part without walls (a door: its 20 mm edges are rims, not regions) plans the same passes in
// either mode; nothing is said about walls.
TEST(PlanRegions, APartWithoutWallsPlansAsFromTheTop) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.air_outliers = 0.005;
  so.yaw_deg = 20;
  const sp::SynthScan s = sp::synthesize(sp::makePart("door"), so);
  sp::PlanOptions top_only;
  top_only.regions = sp::RegionMode::top;
  const sp::PlanResult a = sp::plan(s.cloud), t = sp::plan(s.cloud, top_only);
  ASSERT_EQ(a.parts.size(), 1u);
  ASSERT_EQ(a.path.passes.size(), t.path.passes.size());
  for (std::size_t k = 0; k < a.path.passes.size(); ++k) {
    ASSERT_EQ(a.path.passes[k].waypoints.size(), t.path.passes[k].waypoints.size());
    for (std::size_t i = 0; i < a.path.passes[k].waypoints.size(); ++i)
      EXPECT_EQ(a.path.passes[k].waypoints[i].position, t.path.passes[k].waypoints[i].position);
  }
  for (const auto& d : a.diagnostics) {
    EXPECT_NE(d.code, sp::DiagnosticCode::walls_not_planned);
    EXPECT_NE(d.code, sp::DiagnosticCode::wall_skipped);
  }
}

// By default (regions auto) a scan from one sensor above is planned from the top only, as ever:
// its view of walls is too oblique to plan them by; `all` asks for them anyway.
TEST(PlanRegions, OneSensorsScanIsPlannedFromTheTopByDefault) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.yaw_deg = 17;
  const sp::SynthScan s = sp::synthesize(sp::makePart("box"), so);
  const sp::PlanResult r = sp::plan(s.cloud);
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.parts.front().area_mm2, 0.0) << "not split";
  for (const sp::Pass& p : r.path.passes) EXPECT_EQ(p.region, 0u);
  EXPECT_EQ(sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::walls_not_planned), nullptr);
}

// A closed solid sampled all round (a CAD mesh of the box): its top and four walls are planned,
// its bottom, which no gun above the belt sees, is left out with its area.
TEST(PlanRegions, AClosedSolidsBottomIsLeftOutWithItsArea) {
  const sp::PartModel box = sp::makePart("box");
  const sp::MeshSampling m = sp::sampleMesh(box.solid->vertices, box.solid->faces, {.spacing_mm = 3});
  sp::PlanOptions o;
  o.regions = sp::RegionMode::all;  // one cloud without sensors: all asks for the walls
  const sp::PlanResult r = sp::plan(m.cloud, o);
  ASSERT_EQ(r.parts.size(), 5u);
  const sp::PartSummary* top = nullptr;
  for (const auto& s : r.parts)
    if (s.region == 0) top = &s;
  ASSERT_NE(top, nullptr);
  EXPECT_NEAR(top->unreachable_area_mm2, 400 * 300, 0.15 * 400 * 300);
  const sp::Diagnostic* d = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::surface_unreachable);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->figures.at("area_mm2"), top->unreachable_area_mm2);
  for (const sp::Pass& p : r.path.passes)
    for (const sp::Waypoint& w : p.waypoints) EXPECT_GT(w.position.z(), 0) << "no gun below the belt";
  EXPECT_TRUE(r.path.safe.value_or(false));
}
