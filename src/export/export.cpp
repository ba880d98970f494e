#include "spraypath/export.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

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
  if (name.empty() || name.size() > 24 || !std::isalpha(static_cast<unsigned char>(name[0])) ||
      !std::all_of(name.begin(), name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
    bad(fmt::format("program name '{}' must be 1-24 letters, digits or _ and start with a letter (every controller accepts that)",
                    name));
  if (!gun_output.empty() && !std::all_of(gun_output.begin(), gun_output.end(),
                                          [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
    bad(fmt::format("gun output '{}' must be a signal name or number", gun_output));
  if (format != ProgramFormat::rapid && !gun_output.empty() &&
      !std::all_of(gun_output.begin(), gun_output.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    bad(fmt::format("gun output for {} must be an output number, got '{}'", toString(format), gun_output));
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

// Numbers: mm and degrees with 6 decimals, quaternions with 9, metres with 9 (sub-µm round trips).
std::string mm(double v) { return fmt::format("{:.6f}", v); }
std::string q9(double v) { return fmt::format("{:.9f}", v); }

Eigen::Quaterniond quat(const Eigen::Isometry3d& t) { return Eigen::Quaterniond(t.linear()).normalized(); }

// Module split: groups of consecutive non-home motions with at most `max` of them, cut at pass
// boundaries when a pass fits.
std::vector<std::pair<std::size_t, std::size_t>> modules(const std::vector<Motion>& m, std::size_t max) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const std::size_t first = 1, last = m.size() - 1;  // between the two home motions
  std::size_t at = first;
  while (at < last) {
    std::size_t end = std::min(last, at + max);
    if (end < last) {  // back up to a pass start if there is one in range
      std::size_t cut = end;
      while (cut > at + 1 && m[cut].role != Motion::Role::approach) --cut;
      if (m[cut].role == Motion::Role::approach && cut > at) end = cut;
    }
    out.emplace_back(at, end);
    at = end;
  }
  return out;
}

ExportResult writeRapid(const std::vector<Motion>& m, const ExportOptions& o) {
  const std::string gun = o.gun_output.empty() ? "doGun" : o.gun_output;
  std::string decl, body;
  const Eigen::Quaterniond wq = quat(o.work_frame.isometry()), tq = quat(o.tool_frame.isometry());
  auto posq = [](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    return fmt::format("[{},{},{}],[{},{},{},{}]", mm(p.x()), mm(p.y()), mm(p.z()), q9(q.w()), q9(q.x()), q9(q.y()), q9(q.z()));
  };
  decl += fmt::format("  PERS tooldata tSpray:=[TRUE,[{}],[1,[0,0,100],[1,0,0,0],0,0,0]];\n",
                      posq(o.tool_frame.isometry().translation(), tq));
  decl += fmt::format("  TASK PERS wobjdata wobjSpray:=[FALSE,TRUE,\"\",[{}],[[0,0,0],[1,0,0,0]]];\n",
                      posq(o.work_frame.isometry().translation(), wq));
  const std::string zone = o.zone_mm > 0 ? "zSpray" : "fine";
  if (o.zone_mm > 0)
    decl += fmt::format("  CONST zonedata zSpray:=[FALSE,{0},{1},{1},{2},{1},{2}];\n", mm(o.zone_mm), mm(1.5 * o.zone_mm),
                        mm(0.15 * o.zone_mm));
  std::vector<double> speeds;
  auto speedName = [&](double v) {
    auto it = std::find_if(speeds.begin(), speeds.end(), [&](double s) { return std::abs(s - v) < 1e-9; });
    if (it == speeds.end()) {
      speeds.push_back(v);
      decl += fmt::format("  CONST speeddata vSpray{}:=[{},500,5000,1000];\n", speeds.size(), mm(v));
      return fmt::format("vSpray{}", speeds.size());
    }
    return fmt::format("vSpray{}", it - speeds.begin() + 1);
  };
  ExportResult r;
  bool on = false;
  std::size_t pass = static_cast<std::size_t>(-1);
  std::string procs, calls;
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    std::string target;
    switch (mo.role) {
      case Motion::Role::home:
        target = "pHome";
        break;
      case Motion::Role::approach:
        target = fmt::format("pA{}", mo.pass + 1);
        break;
      case Motion::Role::retract:
        target = fmt::format("pR{}", mo.pass + 1);
        break;
      case Motion::Role::path:
        target = fmt::format("p{}_{}", mo.pass + 1, mo.waypoint);
        break;
      case Motion::Role::travel:
        target = fmt::format("pT{}", k);
        break;
    }
    if (!(mo.role == Motion::Role::home && k > 0))
      decl += fmt::format("  CONST robtarget {}:=[{},[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];\n", target,
                          posq(mo.pose.translation(), quat(mo.pose)));
    const std::string v = speedName(mo.speed_mm_s);
    if (mo.role == Motion::Role::home) {
      calls += fmt::format("    MoveJ pHome,{},z50,tSpray\\WObj:=wobjSpray;\n", v);
      continue;
    }
    if (mo.pass != pass) {
      if (pass != static_cast<std::size_t>(-1)) procs += "  ENDPROC\n";
      pass = mo.pass;
      procs += fmt::format("  PROC pass{}()\n", pass + 1);
      calls += fmt::format("    pass{};\n", pass + 1);
    }
    const std::string move = mo.kind == Motion::Kind::joint ? "MoveJ" : "MoveL";
    if (mo.gun != on) {
      procs += fmt::format("    TriggL {},{},{},{},tSpray\\WObj:=wobjSpray;\n", target, v, mo.gun ? "tgGunOn" : "tgGunOff", zone);
      on = mo.gun;
    } else {
      procs += fmt::format("    {} {},{},{},tSpray\\WObj:=wobjSpray;\n", move, target, v, zone);
    }
  }
  if (pass != static_cast<std::size_t>(-1)) procs += "  ENDPROC\n";
  std::string text = fmt::format("MODULE {}\n", o.name);
  text += fmt::format(
      "  ! spraypath robot program: {} motions; targets in wobjSpray = spraypath's base frame, mm;\n"
      "  ! gun signal {} switched by TriggL at the start of the move that begins a spraying segment.\n",
      m.size(), gun);
  text += decl;
  text += "  VAR triggdata tgGunOn;\n  VAR triggdata tgGunOff;\n";
  text += "  PROC main()\n    ConfL\\Off;\n    ConfJ\\Off;\n";
  text += fmt::format("    TriggIO tgGunOn,0\\Start\\DOp:={},1;\n    TriggIO tgGunOff,0\\Start\\DOp:={},0;\n", gun, gun);
  text += fmt::format("    SetDO {},0;\n", gun);
  text += calls + "  ENDPROC\n" + procs + "ENDMODULE\n";
  r.files.push_back({o.name + ".mod", std::move(text)});
  return r;
}

std::string kukaPos(const Eigen::Isometry3d& t) {
  const Frame6 f = Frame6::fromIsometry(t);
  return fmt::format("{{X {},Y {},Z {},A {},B {},C {}}}", mm(f.x), mm(f.y), mm(f.z), mm(f.rz), mm(f.ry), mm(f.rx));
}

ExportResult writeKrl(const std::vector<Motion>& m, const ExportOptions& o) {
  const std::string out = o.gun_output.empty() ? "1" : o.gun_output;
  const std::size_t max = o.max_targets ? o.max_targets : 2000;
  ExportResult r;
  const auto parts = modules(m, max);
  r.modules = parts.size();
  auto header = [](const std::string& kind, const std::string& name) {
    return fmt::format("&ACCESS RVP\n&REL 1\n{} {}\n", kind, name);
  };
  bool on = false;
  double vel = -1;
  std::vector<ProgramFile> subs;
  std::string calls;
  for (std::size_t s = 0; s < parts.size(); ++s) {
    const std::string name = fmt::format("{}_{}", o.name, s + 1);
    std::string src = header("DEF", name + "()"), dat = header("DEFDAT", name + " PUBLIC");
    for (std::size_t k = parts[s].first; k < parts[s].second; ++k) {
      const Motion& mo = m[k];
      const std::string target = fmt::format("XP{}", k);
      dat += fmt::format("  DECL POS {}={}\n", target, kukaPos(mo.pose));
      if (std::abs(mo.speed_mm_s - vel) > 1e-9) {
        vel = mo.speed_mm_s;
        src += fmt::format("  $VEL.CP={:.9f}\n", vel / 1000);
      }
      if (mo.gun != on) {
        src += fmt::format("  TRIGGER WHEN DISTANCE=0 DELAY=0 DO $OUT[{}]={}\n", out, mo.gun ? "TRUE" : "FALSE");
        on = mo.gun;
      }
      const bool last = k + 1 == parts[s].second;
      src += fmt::format("  {} {}{}\n", mo.kind == Motion::Kind::joint ? "PTP" : "LIN", target,
                         o.zone_mm > 0 && !last ? (mo.kind == Motion::Kind::joint ? " C_PTP" : " C_DIS") : "");
    }
    src += "END\n";
    dat += "ENDDAT\n";
    subs.push_back({name + ".src", std::move(src)});
    subs.push_back({name + ".dat", std::move(dat)});
    calls += fmt::format("  {}()\n", name);
  }
  std::string src = header("DEF", o.name + "()");
  src += fmt::format(
      "  ; spraypath robot program: {} motions in {} module(s); positions in $BASE = spraypath's base frame,\n"
      "  ; mm and degrees (A, B, C = Z, Y', X''); gun output $OUT[{}] switched by TRIGGER at motion starts\n",
      m.size(), parts.size(), out);
  src += fmt::format("  $BASE={}\n  $TOOL={}\n", kukaPos(o.work_frame.isometry()), kukaPos(o.tool_frame.isometry()));
  src += fmt::format("  $APO.CDIS={}\n  $APO.CPTP=50\n  $VEL.CP={:.9f}\n  $OUT[{}]=FALSE\n", mm(o.zone_mm),
                     o.travel_speed_mm_s / 1000, out);
  src += "  PTP XHOME\n" + calls + "  PTP XHOME\nEND\n";
  std::string dat = header("DEFDAT", o.name + " PUBLIC");
  dat += fmt::format("  DECL POS XHOME={}\nENDDAT\n", kukaPos(m.front().pose));
  r.files.push_back({o.name + ".src", std::move(src)});
  r.files.push_back({o.name + ".dat", std::move(dat)});
  for (auto& f : subs) r.files.push_back(std::move(f));
  return r;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

ExportResult writeFanuc(const std::vector<Motion>& m, const ExportOptions& o) {
  const std::string out = o.gun_output.empty() ? "1" : o.gun_output;
  const std::size_t max = o.max_targets ? o.max_targets : 1000;
  ExportResult r;
  const auto parts = modules(m, max);
  r.modules = parts.size();
  const std::string term = o.zone_mm > 0 ? "CNT100" : "FINE";
  auto pos = [](std::size_t n, const Eigen::Isometry3d& t) {
    const Frame6 f = Frame6::fromIsometry(t);
    return fmt::format(
        "P[{}]{{\n   GP1:\n\tUF : 1, UT : 1,\t\tCONFIG : 'N U T, 0, 0, 0',\n"
        "\tX = {} mm,\tY = {} mm,\tZ = {} mm,\n\tW = {} deg,\tP = {} deg,\tR = {} deg\n}};\n",
        n, mm(f.x), mm(f.y), mm(f.z), mm(f.rx), mm(f.ry), mm(f.rz));
  };
  auto program = [&](const std::string& name, const std::vector<std::string>& lines, const std::string& positions,
                     const std::string& comment) {
    std::string t = fmt::format(
        "/PROG  {}\n/ATTR\nOWNER\t\t= MNEDITOR;\nCOMMENT\t\t= \"{}\";\nPROG_SIZE\t= 0;\n"
        "FILE_NAME\t= ;\nVERSION\t\t= 0;\nLINE_COUNT\t= {};\nMEMORY_SIZE\t= 0;\n"
        "PROTECT\t\t= READ_WRITE;\nTCD:  STACK_SIZE\t= 0,\n      TASK_PRIORITY\t= 50,\n"
        "      TIME_SLICE\t= 0,\n      BUSY_LAMP_OFF\t= 0,\n      ABORT_REQUEST\t= 0,\n"
        "      PAUSE_REQUEST\t= 0;\nDEFAULT_GROUP\t= 1,*,*,*,*;\nCONTROL_CODE\t= 00000000 00000000;\n/MN\n",
        name, comment, lines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) t += fmt::format("{:>4}:{}\n", i + 1, lines[i]);
    t += "/POS\n" + positions + "/END\n";
    return t;
  };
  bool on = false;
  std::vector<std::string> main_lines{"  UFRAME_NUM=1 ;", "  UTOOL_NUM=1 ;", fmt::format("  DO[{}]=OFF ;", out),
                                      "J P[1] 100% FINE    ;"};
  std::vector<ProgramFile> subs;
  const std::string base = upper(o.name);
  for (std::size_t s = 0; s < parts.size(); ++s) {
    const std::string name = fmt::format("{}_{}", base, s + 1);
    std::vector<std::string> lines;
    std::string positions;
    std::size_t n = 0;
    for (std::size_t k = parts[s].first; k < parts[s].second; ++k) {
      const Motion& mo = m[k];
      ++n;
      positions += pos(n, mo.pose);
      if (mo.gun != on) {
        lines.push_back(fmt::format("  DO[{}]={} ;", out, mo.gun ? "ON" : "OFF"));
        on = mo.gun;
      }
      const bool last = k + 1 == parts[s].second;
      if (mo.kind == Motion::Kind::joint)
        lines.push_back(fmt::format("J P[{}] 100% {}    ;", n, last ? "FINE" : term));
      else
        lines.push_back(
            fmt::format("L P[{}] {:.0f}mm/sec {}    ;", n, std::max(1.0, std::round(mo.speed_mm_s)), last ? "FINE" : term));
    }
    subs.push_back({name + ".ls", program(name, lines, positions, "spraypath part " + std::to_string(s + 1))});
    main_lines.push_back(fmt::format("  CALL {} ;", name));
  }
  main_lines.push_back("J P[1] 100% FINE    ;");
  r.files.push_back({base + ".ls", program(base, main_lines, pos(1, m.front().pose), "spraypath")});
  for (auto& f : subs) r.files.push_back(std::move(f));
  return r;
}

// UR: metres and rotation vectors, kept continuous (θ·u and (θ − 2π)·u are the same rotation).
std::string urPose(const Eigen::Isometry3d& t, Eigen::Vector3d& prev_rv) {
  Eigen::AngleAxisd aa(t.linear());
  Eigen::Vector3d rv = aa.axis() * aa.angle();
  if (aa.angle() > 1e-9 && rv.dot(prev_rv) < 0) {
    const Eigen::Vector3d alt = aa.axis() * (aa.angle() - 2 * std::numbers::pi);
    if ((alt - prev_rv).norm() < (rv - prev_rv).norm()) rv = alt;
  }
  prev_rv = rv;
  const Eigen::Vector3d p = t.translation() / 1000;
  return fmt::format("p[{},{},{},{},{},{}]", q9(p.x()), q9(p.y()), q9(p.z()), q9(rv.x()), q9(rv.y()), q9(rv.z()));
}

ExportResult writeUr(const std::vector<Motion>& m, const ExportOptions& o) {
  const std::string out = o.gun_output.empty() ? "0" : o.gun_output;
  const Eigen::Isometry3d w = o.work_frame.isometry();
  ExportResult r;
  Eigen::Vector3d rv = Eigen::Vector3d::Zero(), tool_rv = Eigen::Vector3d::Zero();
  std::string s = fmt::format("def {}():\n", o.name);
  s += fmt::format(
      "  # spraypath robot program: {} motions; poses in the robot base frame (work frame applied), m and\n"
      "  # rotation vectors; gun on digital output {}; blend radii at most 45 % of the adjacent moves\n",
      m.size(), out);
  s += fmt::format("  set_tcp({})\n  set_digital_out({}, False)\n", urPose(o.tool_frame.isometry(), tool_rv), out);
  bool on = false;
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const Eigen::Isometry3d t = w * mo.pose;
    if (mo.gun != on) {
      s += fmt::format("  set_digital_out({}, {})\n", out, mo.gun ? "True" : "False");
      on = mo.gun;
    }
    double blend = 0;
    if (k + 1 < m.size() && k > 0 && o.zone_mm > 0 && mo.kind == Motion::Kind::linear && m[k + 1].kind == Motion::Kind::linear &&
        m[k + 1].gun == mo.gun) {
      const double before = (mo.pose.translation() - m[k - 1].pose.translation()).norm();
      const double after = (m[k + 1].pose.translation() - mo.pose.translation()).norm();
      blend = std::min(o.zone_mm, 0.45 * std::min(before, after));
    }
    if (mo.kind == Motion::Kind::joint)
      s += fmt::format("  movej({}, a=1.4, v=1.05)\n", urPose(t, rv));
    else
      s += fmt::format("  movel({}, a=1.2, v={}, r={})\n", urPose(t, rv), q9(mo.speed_mm_s / 1000), q9(blend / 1000));
  }
  s += fmt::format("  set_digital_out({}, False)\nend\n{}()\n", out, o.name);
  r.files.push_back({o.name + ".script", std::move(s)});
  return r;
}

ExportResult writeYaml(const std::vector<Motion>& m, const ExportOptions& o) {
  const Eigen::Isometry3d w = o.work_frame.isometry();
  auto pose = [&](const Eigen::Isometry3d& t) {
    const Eigen::Isometry3d b = w * t;
    const Eigen::Quaterniond q = quat(b);
    const Eigen::Vector3d p = b.translation() / 1000;
    return fmt::format("{{position: [{}, {}, {}], orientation: [{}, {}, {}, {}]", q9(p.x()), q9(p.y()), q9(p.z()), q9(q.x()),
                       q9(q.y()), q9(q.z()), q9(q.w()));
  };
  ExportResult r;
  std::string s =
      "# spraypath poses: metres, quaternions [x, y, z, w], robot base frame (work frame applied);\n"
      "# tool_frame is the gun tip in the flange frame; spray: gun on for the segment that starts at the pose\n";
  s += fmt::format("program: {}\nframe_id: robot_base\nunits: m\n", o.name);
  s += "tool_frame: " + pose(w.inverse() * o.tool_frame.isometry()) + "}\n";
  s += "home: " + pose(m.front().pose) + "}\npasses:\n";
  std::size_t open = static_cast<std::size_t>(-1);  // the pass whose entry is open
  std::string back;                                 // travel after the last pass
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const bool before_pass = mo.role == Motion::Role::travel || mo.role == Motion::Role::approach;
    if (before_pass && mo.pass != open && mo.pass < m.back().pass) {
      open = mo.pass;
      s += fmt::format("  - index: {}\n", mo.pass);
      if (mo.role == Motion::Role::travel) s += "    travel:\n";
    }
    if (mo.role == Motion::Role::travel && mo.pass < m.back().pass) s += "      - " + pose(mo.pose) + "}\n";
    if (mo.role == Motion::Role::travel && mo.pass >= m.back().pass) back += "  - " + pose(mo.pose) + "}\n";
    if (mo.role == Motion::Role::approach) s += fmt::format("    approach: {}}}\n    poses:\n", pose(mo.pose));
    if (mo.role == Motion::Role::path) {
      const bool spray = k + 1 < m.size() && m[k + 1].role == Motion::Role::path && m[k + 1].gun;
      const double v = k + 1 < m.size() && m[k + 1].role == Motion::Role::path ? m[k + 1].speed_mm_s : 0;
      s += fmt::format("      - {}, spray: {}, speed: {}}}\n", pose(mo.pose), spray ? "true" : "false", q9(v / 1000));
    }
    if (mo.role == Motion::Role::retract) s += "    retract: " + pose(mo.pose) + "}\n";
  }
  if (!back.empty()) s += "return:\n" + back;
  r.files.push_back({o.name + ".yaml", std::move(s)});
  return r;
}

ExportResult writeCsv(const std::vector<Motion>& m, const ExportOptions& o) {
  const Eigen::Isometry3d w = o.work_frame.isometry();
  ExportResult r;
  std::string s = "motion,kind,role,pass,waypoint,x_mm,y_mm,z_mm,qw,qx,qy,qz,a_deg,b_deg,c_deg,speed_mm_s,gun\n";
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const Eigen::Isometry3d b = w * mo.pose;
    const Eigen::Quaterniond q = quat(b);
    const Frame6 f = Frame6::fromIsometry(b);
    s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", k,
                     mo.kind == Motion::Kind::joint ? "joint" : "linear", toString(mo.role), mo.pass, mo.waypoint, mm(f.x),
                     mm(f.y), mm(f.z), q9(q.w()), q9(q.x()), q9(q.y()), q9(q.z()), mm(f.rz), mm(f.ry), mm(f.rx),
                     mm(mo.speed_mm_s), mo.gun ? 1 : 0);
  }
  r.files.push_back({o.name + ".csv", std::move(s)});
  return r;
}

}  // namespace

ExportResult exportProgram(const ToolPath& path, double default_speed, const ExportOptions& o) {
  if (path.safe && !*path.safe)
    throw Error(ErrorKind::unsafe,
                "the tool path failed its clearance check (\"safe\": false): no robot program is written for it");
  const std::vector<Motion> m = motionList(path, default_speed, o);
  ExportResult r;
  switch (o.format) {
    case ProgramFormat::rapid:
      r = writeRapid(m, o);
      break;
    case ProgramFormat::krl:
      r = writeKrl(m, o);
      break;
    case ProgramFormat::urscript:
      r = writeUr(m, o);
      break;
    case ProgramFormat::fanuc_ls:
      r = writeFanuc(m, o);
      break;
    case ProgramFormat::poses_yaml:
      r = writeYaml(m, o);
      break;
    case ProgramFormat::csv:
      r = writeCsv(m, o);
      break;
  }
  r.motions = m.size();
  for (std::size_t k = 1; k < m.size(); ++k) r.gun_switches += m[k].gun != m[k - 1].gun;
  return r;
}

}  // namespace spraypath
