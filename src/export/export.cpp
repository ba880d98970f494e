#include "spraypath/export.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "export_writers.hpp"
#include "spraypath/belt_reach.hpp"
#include "spraypath/error.hpp"

namespace spraypath {

namespace {
constexpr double kDeg = std::numbers::pi / 180;
constexpr std::array<std::pair<ProgramFormat, std::string_view>, 6> kNames{{{ProgramFormat::rapid, "rapid"},
                                                                            {ProgramFormat::krl, "krl"},
                                                                            {ProgramFormat::urscript, "urscript"},
                                                                            {ProgramFormat::fanuc_ls, "fanuc-ls"},
                                                                            {ProgramFormat::poses_yaml, "poses-yaml"},
                                                                            {ProgramFormat::csv, "csv"}}};
}  // namespace

std::string_view toString(ProgramFormat f) {
  for (const auto& [k, n] : kNames)
    if (k == f) return n;
  return "rapid";
}

std::optional<ProgramFormat> parseProgramFormat(std::string_view text) {
  for (const auto& [k, n] : kNames)
    if (n == text) return k;
  return std::nullopt;
}

Eigen::Isometry3d Frame6::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  t.linear() = (Eigen::AngleAxisd(rz * kDeg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Frame6 Frame6::fromIsometry(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  Frame6 f;
  f.x = pose.translation().x(), f.y = pose.translation().y(), f.z = pose.translation().z();
  const double c = std::hypot(r(0, 0), r(1, 0));
  f.ry = std::atan2(-r(2, 0), c) / kDeg;
  if (c > 1e-12) {
    f.rz = std::atan2(r(1, 0), r(0, 0)) / kDeg;
    f.rx = std::atan2(r(2, 1), r(2, 2)) / kDeg;
  } else {  // gimbal lock: RX folded into RZ
    f.rx = 0;
    f.rz = std::atan2(-r(0, 1), r(1, 1)) / kDeg;
  }
  return f;
}

bool validProgramName(std::string_view name) {
  return !name.empty() && name.size() <= 24 && std::isalpha(static_cast<unsigned char>(name[0])) &&
         std::all_of(name.begin(), name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

void ExportOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  for (const Frame6* f : {&work_frame, &tool_frame})
    for (double v : {f->x, f->y, f->z, f->rx, f->ry, f->rz})
      if (!std::isfinite(v)) bad("work and tool frames must be finite numbers X,Y,Z (mm),RX,RY,RZ (degrees)");
  if (!(speed_mm_s >= 0) || !std::isfinite(speed_mm_s)) bad(fmt::format("export speed must be >= 0 mm/s, got {}", speed_mm_s));
  if (!(travel_speed_mm_s > 0) || !std::isfinite(travel_speed_mm_s))
    bad(fmt::format("travel speed must be > 0 mm/s, got {}", travel_speed_mm_s));
  if (!(zone_mm >= 0 && zone_mm <= 200)) bad(fmt::format("zone must be in [0, 200] mm, got {}", zone_mm));
  if (!(clearance_mm >= 0) || !std::isfinite(clearance_mm)) bad(fmt::format("clearance must be >= 0 mm, got {}", clearance_mm));
  if (!validProgramName(name))
    bad(fmt::format("program name '{}' must be 1-24 letters, digits or _ and start with a letter (every controller accepts that)",
                    name));
  if (!gun_output.empty() && !std::all_of(gun_output.begin(), gun_output.end(),
                                          [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
    bad(fmt::format("gun output '{}' must be a signal name or number", gun_output));
  if (format != ProgramFormat::rapid && !gun_output.empty() &&
      !std::all_of(gun_output.begin(), gun_output.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    bad(fmt::format("gun output for {} must be an output number, got '{}'", toString(format), gun_output));
  if (brushes) brushes->validate();
  if (interlock) {
    if (!std::is_sorted(interlock->block_ends.begin(), interlock->block_ends.end()) ||
        !std::is_sorted(interlock->waits.begin(), interlock->waits.end()))
      bad("interlock: block ends and waits must be in program order");
    for (const std::string* x : {&interlock->output, &interlock->input})
      if (!std::all_of(x->begin(), x->end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }) ||
          ((format == ProgramFormat::krl || format == ProgramFormat::fanuc_ls || format == ProgramFormat::urscript) &&
           !std::all_of(x->begin(), x->end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })))
        bad(fmt::format("interlock: progress signal '{}' must be a signal name (RAPID) or an I/O number", *x));
  }
  if (!brush_output.empty() && !std::all_of(brush_output.begin(), brush_output.end(), [&](char c) {
        return format == ProgramFormat::rapid ? std::isalnum(static_cast<unsigned char>(c)) || c == '_'
                                              : std::isdigit(static_cast<unsigned char>(c)) != 0;
      }))
    bad(fmt::format("brush output for {} must be {}, got '{}'", toString(format),
                    format == ProgramFormat::rapid ? "a signal name" : "an output number", brush_output));
  if (tracking) {
    tracking->conveyor.validate();
    if (robot && !(tracking->conveyor.speed_mm_s > 0))
      bad("conveyor tracking with a robot model follows the part in time: give the belt's speed (conveyor speed_mm_s > 0)");
    if (!std::isfinite(tracking->trigger.belt_mm)) bad("the part's trigger (belt position) must be a finite number");
  }
}

MotionOptions ExportOptions::motion() const {
  MotionOptions m;
  m.approach_mm = clearance_mm;
  m.travel_speed_mm_s = travel_speed_mm_s;
  m.spray_speed_mm_s = speed_mm_s;
  if (home) m.home = home->isometry();
  return m;
}

std::vector<Motion> motionList(const ToolPath& path, double default_speed, const ExportOptions& o) {
  o.validate();
  return motionList(path, default_speed, o.motion());
}

namespace {

// Why the joint values checked with the path are not the program's: another robot or other
// motions (whyNotTheseJoints), or checked on another belt (static against tracked, another trigger
// or belt speed); empty where they are.
std::string whyNotTheChecked(const std::vector<Motion>& m, const ExportOptions& o) {
  if (!o.joints) return "no joint values given with the path";
  const std::optional<BeltTiming>& belt = o.joints->belt;
  if (belt && !o.tracking) return "they were checked on the moving belt (conveyor tracking); this program is static";
  if (!belt && o.tracking) return "they were checked with the part standing still; this program follows it on the belt";
  if (belt && (std::abs(belt->trigger_mm - o.tracking->trigger.belt_mm) > 1e-6 ||
               std::abs(belt->speed_mm_s - o.tracking->conveyor.speed_mm_s) > 1e-6))
    return fmt::format(
        "they were checked for the trigger at {:.3f} mm and a belt at {:.1f} mm/s, this program's are {:.3f} mm "
        "and {:.1f} mm/s",
        belt->trigger_mm, belt->speed_mm_s, o.tracking->trigger.belt_mm, o.tracking->conveyor.speed_mm_s);
  return whyNotTheseJoints(m, *o.joints, *o.robot);
}

[[noreturn]] void cannotRunPass(const FeasibilityResult& f, const ExportOptions& o, const std::string& why, const char* where) {
  const auto bad = std::find_if(f.passes.begin(), f.passes.end(), [](const PassJoints& p) { return !p.feasible; });
  throw Error(ErrorKind::unsafe,
              fmt::format("{} cannot run pass {} of this tool path with its orientations{} ({}): plan it with --robot for "
                          "this robot{}; no program written{}",
                          o.robot->name, bad == f.passes.end() ? 0 : bad->pass + 1, where,
                          bad == f.passes.end() ? "" : bad->reason, o.tracking ? " and --tracking conveyor" : "",
                          o.joints ? fmt::format(" (the joint values its plan checked do not apply: {})", why) : ""));
}

// The joint values of the program's motions checked afresh on the robot (the path's orientations
// kept): standing still, or on the moving belt at the pickup the belt check chooses.
CheckedJoints checkAfresh(const ToolPath& path, double default_speed, const std::vector<Motion>& m, const ExportOptions& o,
                          const std::string& why) {
  FeasibilityOptions own;
  own.keep_orientations = true;
  if (o.tracking) {
    BeltReachOptions bo;
    bo.feasibility = own;
    BeltReach b =
        reachOnTheBelt(path, default_speed, o.motion(), *o.robot, o.tracking->conveyor, o.tracking->trigger.belt_mm, bo);
    if (!b.reached && !b.feasibility.feasible) cannotRunPass(b.feasibility, o, why, " on the moving belt");
    if (!b.reached)
      throw Error(ErrorKind::unsafe,
                  fmt::format("{} cannot follow the part on the belt: {}; no program written", o.robot->name, b.problem));
    return {o.robot->name, robotFingerprint(*o.robot), std::move(*b.joints), std::move(b.timing)};
  }
  const FeasibilityResult f = checkFeasibility(path, *o.robot, own);
  if (!f.feasible) cannotRunPass(f, o, why, "");
  return {o.robot->name, robotFingerprint(*o.robot), programJoints(m, f, *o.robot, o.joint_move_check), std::nullopt};
}

// The links of joint values checked afresh along the program `m`; Error(unsafe) where one comes
// too close.
LinkClearanceResult linksClear(const std::vector<Motion>& m, const CheckedJoints& checked, const RobotModel& robot,
                               const Obstacles& obstacles) {
  LinkClearanceResult l = checkLinkClearance(m, checked.joints, robot, obstacles, checked.belt);
  if (!l.safe)
    throw Error(ErrorKind::unsafe, fmt::format("{}'s links come closer than {:.1f} mm to the part or the belt on {} motions "
                                               "(first: {}); no program written",
                                               robot.name, l.required_mm, l.unsafe_motions.size(), l.problems.front()));
  return l;
}

// On the moving belt with the robot model: the work frame that puts the part, at the sync
// point, where the robot file's base says (W = base⁻¹ moved by the sync distance along the part's
// y), home where the check had it (over the part at the pickup: moved back by sync + trigger +
// pickup along the belt, W carries it forward again), and the program's pickup the checked one.
void onTheBeltAsChecked(const BeltTiming& t, const RobotModel& robot, ExportOptions& opt, std::vector<Motion>& m) {
  const double sync = opt.tracking->conveyor.sync_distance_mm;
  Eigen::Isometry3d w = robot.base.inverse();
  w.translate(Eigen::Vector3d(0, sync, 0));
  opt.work_frame = Frame6::fromIsometry(w);
  for (Motion& mo : m)
    if (mo.role == Motion::Role::home) mo.pose.pretranslate(Eigen::Vector3d(0, -(sync + t.trigger_mm + t.pickup_mm), 0));
  opt.tracking->conveyor.window_start_mm = t.pickup_mm;
}

}  // namespace

ExportResult exportProgram(const ToolPath& path, double default_speed, const ExportOptions& o) {
  if (path.safe && !*path.safe)
    throw Error(ErrorKind::unsafe,
                "the tool path failed its clearance check (\"safe\": false): no robot program is written for it");
  ExportOptions opt = o;
  std::optional<ProgramJoints> joints;
  std::optional<LinkClearanceResult> links;
  std::string checked_afresh;
  std::vector<Motion> m = motionList(path, default_speed, o);
  if (o.interlock && ((!o.interlock->block_ends.empty() && o.interlock->block_ends.back() >= m.size()) ||
                      (!o.interlock->waits.empty() && o.interlock->waits.back().first >= m.size())))
    throw Error(ErrorKind::usage, fmt::format("interlock: its blocks or waits reach past the program's {} motions", m.size()));
  if (o.robot) {  // the joint values every target is checked at: the configuration the program carries
    opt.work_frame = Frame6::fromIsometry(o.robot->base.inverse());
    opt.tool_frame = Frame6::fromIsometry(o.robot->tool);
    checked_afresh = whyNotTheChecked(m, o);
    if (o.interlock && !checked_afresh.empty())  // the shared zone was found for the motions the cell's plan timed
      throw Error(ErrorKind::unsafe, fmt::format("the cell's interlock was found for the joint values its plan checked, and "
                                                 "these are not them ({}): plan the cell again; no program written",
                                                 checked_afresh));
    const CheckedJoints checked = checked_afresh.empty() ? *o.joints : checkAfresh(path, default_speed, m, o, checked_afresh);
    joints = checked.joints;
    if (!joints->complete)
      throw Error(ErrorKind::unsafe,
                  fmt::format("{} cannot run the program's moves: {}; no program written", o.robot->name, joints->problem));
    if (!checked_afresh.empty() && o.link_obstacles && !o.robot->links.empty())
      links = linksClear(m, checked, *o.robot, *o.link_obstacles);
    for (std::size_t k : joints->joint_moves) m[k].kind = Motion::Kind::joint;  // as the robot was checked to run them
    if (checked.belt) onTheBeltAsChecked(*checked.belt, *o.robot, opt, m);
  }
  if (o.brushes) {  // every motion's brush, by its kind of segment
    const std::vector<int> b = motionBrushes(m, path, *o.brushes);
    for (std::size_t k = 0; k < m.size(); ++k) m[k].brush = b[k];
  }
  if (o.tracking) {  // every target but home in the part's frame, which the controller carries along the belt
    (void)conveyorFrame(o.tracking->conveyor, opt.work_frame.isometry());  // refuses a conveyor frame off the belt's line
    const Eigen::Isometry3d to_part = toPartFrame(o.tracking->trigger);
    for (Motion& mo : m)
      if (mo.role != Motion::Role::home) mo.pose = to_part * mo.pose;
  }
  const ProgramJoints* q = joints ? &*joints : nullptr;
  ExportResult r;
  switch (o.format) {
    case ProgramFormat::rapid:
      r = detail::writeRapid(m, q, opt);
      break;
    case ProgramFormat::krl:
      r = detail::writeKrl(m, q, opt);
      break;
    case ProgramFormat::urscript:
      r = detail::writeUr(m, q, opt);
      break;
    case ProgramFormat::fanuc_ls:
      r = detail::writeFanuc(m, q, opt);
      break;
    case ProgramFormat::poses_yaml:
      r = detail::writeYaml(m, q, opt);
      break;
    case ProgramFormat::csv:
      r = detail::writeCsv(m, q, opt);
      break;
  }
  r.configured = q != nullptr;
  r.joints_as_checked = q != nullptr && checked_afresh.empty();
  r.checked_afresh_because = checked_afresh;
  r.links_checked = std::move(links);
  r.motions = m.size();
  int brush = 0;
  for (std::size_t k = 1; k < m.size(); ++k) {
    r.gun_switches += m[k].gun != m[k - 1].gun;
    r.brush_switches += detail::brushSwitch(m[k], brush) != 0;
  }
  return r;
}

}  // namespace spraypath
