// The ABB RAPID (.mod) writer (export_writers.hpp).
#include <set>

#include "export_writers.hpp"

namespace spraypath::detail {

namespace {

std::string posq(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return fmt::format("[{},{},{}],[{},{},{},{}]", mm(p.x()), mm(p.y()), mm(p.z()), q9(q.w()), q9(q.x()), q9(q.y()), q9(q.z()));
}

// The tool, the work objects and the zone. Static: every target in the work frame. Tracked: home
// in the fixed work frame, the rest in the conveyor work object, whose user frame is the part's
// frame relative to the conveyor at sync.
std::string frames(const ExportOptions& o, const ConveyorTracking* track, const std::string& home_wobj) {
  const Eigen::Quaterniond wq = quat(o.work_frame.isometry()), tq = quat(o.tool_frame.isometry());
  std::string decl = fmt::format("  PERS tooldata tSpray:=[TRUE,[{}],[1,[0,0,100],[1,0,0,0],0,0,0]];\n",
                                 posq(o.tool_frame.isometry().translation(), tq));
  decl += fmt::format("  TASK PERS wobjdata {}:=[FALSE,TRUE,\"\",[{}],[[0,0,0],[1,0,0,0]]];\n", home_wobj,
                      posq(o.work_frame.isometry().translation(), wq));
  if (track) {
    const Eigen::Isometry3d u = trackedUserFrame(track->conveyor, o.work_frame.isometry());
    decl += fmt::format("  TASK PERS wobjdata wobjSpray:=[FALSE,FALSE,\"CNV{}\",[{}],[[0,0,0],[1,0,0,0]]];\n",
                        track->conveyor.unit, posq(u.translation(), quat(u)));
  }
  if (o.zone_mm > 0)
    decl += fmt::format("  CONST zonedata zSpray:=[FALSE,{0},{1},{1},{2},{1},{2}];\n", mm(o.zone_mm), mm(1.5 * o.zone_mm),
                        mm(0.15 * o.zone_mm));
  return decl;
}

std::string targetName(const Motion& mo, std::size_t k) {
  switch (mo.role) {
    case Motion::Role::home:
      return "pHome";
    case Motion::Role::approach:
      return fmt::format("pA{}", mo.pass + 1);
    case Motion::Role::retract:
      return fmt::format("pR{}", mo.pass + 1);
    case Motion::Role::path:
      return fmt::format("p{}_{}", mo.pass + 1, mo.waypoint);
    case Motion::Role::travel:
      break;
  }
  return fmt::format("pT{}", k);
}

// The motions: a robtarget each (declared in `decl`, with the speeds), main's calls (home and a
// procedure per pass) and the procedures, the gun and the brushes switched by TriggL/TriggJ.
struct Moves {
  std::string decl, calls, procs;
  std::set<int> brushes_used;
};
Moves moves(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o, const ConveyorTracking* track,
            const std::string& home_wobj) {
  Moves out;
  const std::string zone = o.zone_mm > 0 ? "zSpray" : "fine";
  std::vector<double> speeds;
  auto speedName = [&](double v) {
    auto it = std::find_if(speeds.begin(), speeds.end(), [&](double s) { return std::abs(s - v) < 1e-9; });
    if (it == speeds.end()) {
      speeds.push_back(v);
      out.decl += fmt::format("  CONST speeddata vSpray{}:=[{},500,5000,1000];\n", speeds.size(), mm(v));
      return fmt::format("vSpray{}", speeds.size());
    }
    return fmt::format("vSpray{}", it - speeds.begin() + 1);
  };
  bool on = false;
  int brush = 0;
  std::size_t pass = static_cast<std::size_t>(-1);
  const std::pair<std::string, std::string> progress = progressSignals(o, "goProgress", "giProgress");
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const std::string target = targetName(mo, k);
    // The cell's interlock: the wait in main before the home move or the pass's call (a block
    // starts at one); the count in main after the pass's call, or after the home move.
    const bool opens = mo.role == Motion::Role::home || mo.pass != pass;
    if (const std::size_t n = waitBefore(o, k))
      (opens ? out.calls : out.procs) += fmt::format("    WaitUntil GInput({})>={};\n", progress.second, n);
    const bool closes = k + 1 == m.size() || m[k + 1].role == Motion::Role::home || m[k + 1].pass != mo.pass;
    const std::size_t count = countAfter(o, k);
    const std::string counted = count ? fmt::format("    SetGO {},{};\n", progress.first, count) : std::string();
    if (!(mo.role == Motion::Role::home && k > 0))
      out.decl += fmt::format("  CONST robtarget {}:=[{},{},[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];\n", target,
                              posq(mo.pose.translation(), quat(mo.pose)), q ? rapidConf(*o.robot, q->joints[k]) : "[0,0,0,0]");
    const std::string v = speedName(mo.speed_mm_s);
    if (mo.role == Motion::Role::home) {
      if (track && k > 0) out.calls += "    DropWObj wobjSpray;\n";  // the part goes on without the robot
      out.calls += fmt::format("    MoveJ pHome,{},{},tSpray\\WObj:={};\n", v, track ? "fine" : "z50", home_wobj);
      if (track && k == 0)  // waits for the part on the conveyor to reach the pickup position
        out.calls += fmt::format("    WaitWObj wobjSpray\\RelDist:={};\n", mm(track->conveyor.window_start_mm));
      out.calls += counted;
      continue;
    }
    if (mo.pass != pass) {
      if (pass != static_cast<std::size_t>(-1)) out.procs += "  ENDPROC\n";
      pass = mo.pass;
      out.procs += fmt::format("  PROC pass{}()\n", pass + 1);
      out.calls += fmt::format("    pass{};\n", pass + 1);
    }
    const std::string move = mo.kind == Motion::Kind::joint ? "MoveJ" : "MoveL";
    // Tracked: the robot stops on the part before DropWObj lets it go.
    const std::string z = track && k + 2 == m.size() ? "fine" : zone;
    const int b = brushSwitch(mo, brush);  // a brush change fires with the gun's at the move's start
    if (b) out.brushes_used.insert(b);
    const std::string tb = b ? fmt::format("tgBrush{}", b) : "";
    if (mo.gun != on) {
      out.procs += fmt::format("    TriggL {},{},{}{},{},tSpray\\WObj:=wobjSpray;\n", target, v, mo.gun ? "tgGunOn" : "tgGunOff",
                               b ? "\\T2:=" + tb : "", z);
      on = mo.gun;
    } else if (b) {
      out.procs += fmt::format("    {} {},{},{},{},tSpray\\WObj:=wobjSpray;\n",
                               mo.kind == Motion::Kind::joint ? "TriggJ" : "TriggL", target, v, tb, z);
    } else {
      out.procs += fmt::format("    {} {},{},{},tSpray\\WObj:=wobjSpray;\n", move, target, v, z);
    }
    (closes ? out.calls : out.procs) += counted;  // as it passes the block's last target
  }
  if (pass != static_cast<std::size_t>(-1)) out.procs += "  ENDPROC\n";
  return out;
}

// The module's opening comments.
std::string header(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o, const ConveyorTracking* track,
                   const std::string& gun) {
  std::string text = fmt::format("MODULE {}\n", o.name);
  text += fmt::format(
      "  ! spraypath robot program: {} motions; targets in wobjSpray = {}, mm;\n"
      "  ! gun signal {} switched by TriggL at the start of the move that begins a spraying segment.\n{}",
      m.size(), track ? "the part's frame (pHome: wobjHome, spraypath's base frame)" : "spraypath's base frame", gun,
      q ? fmt::format("  ! robconf: the configuration of the joint values checked on {}.\n", o.robot->name) : std::string());
  if (o.interlock) {
    const auto progress = progressSignals(o, "goProgress", "giProgress");
    text += fmt::format(
        "  ! cell interlock: {} counts the blocks (home, each pass with the moves into it) this robot has\n"
        "  ! done; {} is the other robot's count, waited on before a block that must follow one of its.\n",
        progress.first, progress.second);
  }
  if (track)
    text += fmt::format(
        "  ! conveyor tracking (option Conveyor tracking, unit CNV{0}): the part's first profile was taken at belt position\n"
        "  ! {1} mm ({2} counts, frame {3}); it reaches the sync point at {4} counts. Targets but pHome are in the part's\n"
        "  ! frame, carried by CNV{0} in wobjSpray; WaitWObj connects the part {5} mm past the sync point.\n",
        track->conveyor.unit, mm(track->trigger.belt_mm), mm(track->trigger.belt_mm * track->conveyor.counts_per_mm),
        track->trigger.frame, mm((track->trigger.belt_mm + track->conveyor.sync_distance_mm) * track->conveyor.counts_per_mm),
        mm(track->conveyor.window_start_mm));
  return text;
}

}  // namespace

ExportResult writeRapid(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o) {
  const std::string gun = o.gun_output.empty() ? "doGun" : o.gun_output;
  const std::string go = o.brush_output.empty() ? "goBrush" : o.brush_output;
  const ConveyorTracking* track = o.tracking ? &*o.tracking : nullptr;
  const std::string home_wobj = track ? "wobjHome" : "wobjSpray";
  const std::string decl = frames(o, track, home_wobj);
  const Moves mv = moves(m, q, o, track, home_wobj);
  std::string text = header(m, q, o, track, gun) + decl + mv.decl;
  text += "  VAR triggdata tgGunOn;\n  VAR triggdata tgGunOff;\n";
  for (int b : mv.brushes_used) text += fmt::format("  VAR triggdata tgBrush{};\n", b);
  // With the robot's configuration in every target the controller holds it (and stops where it
  // cannot); without, it takes the nearest.
  text += q ? "  PROC main()\n    ConfL\\On;\n    ConfJ\\On;\n" : "  PROC main()\n    ConfL\\Off;\n    ConfJ\\Off;\n";
  text += fmt::format("    TriggIO tgGunOn,0\\Start\\DOp:={},1;\n    TriggIO tgGunOff,0\\Start\\DOp:={},0;\n", gun, gun);
  for (int b : mv.brushes_used) text += fmt::format("    TriggIO tgBrush{0},0\\Start\\GOp:={1},{0};\n", b, go);
  text += fmt::format("    SetDO {},0;\n", gun);
  if (o.interlock) text += fmt::format("    SetGO {},0;\n", progressSignals(o, "goProgress", "giProgress").first);
  text += mv.calls + "  ENDPROC\n" + mv.procs + "ENDMODULE\n";
  ExportResult r;
  r.files.push_back({o.name + ".mod", std::move(text)});
  return r;
}

}  // namespace spraypath::detail
