// The FANUC TP (.ls) writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

ExportResult writeFanuc(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o) {
  const std::string out = o.gun_output.empty() ? "1" : o.gun_output;
  const std::size_t max = o.max_targets ? o.max_targets : 1000;
  ExportResult r;
  const auto parts = modules(m, max);
  r.modules = parts.size();
  const std::string term = o.zone_mm > 0 ? "CNT100" : "FINE";
  // Tracked: the passes are line-tracking programs with their positions in the nominal tracking
  // frame (the conveyor base frame at sync): the part's frame there times the target.
  const ConveyorTracking* track = o.tracking ? &*o.tracking : nullptr;
  const Eigen::Isometry3d u = track ? trackedUserFrame(track->conveyor, o.work_frame.isometry()) : Eigen::Isometry3d::Identity();
  auto pos = [&](std::size_t n, std::size_t k) {  // position n of the program, motion k's target
    const bool tracked = track && m[k].role != Motion::Role::home;
    const Frame6 f = Frame6::fromIsometry(tracked ? u * m[k].pose : m[k].pose);
    return fmt::format(
        "P[{}]{{\n   GP1:\n\tUF : {}, UT : 1,\t\tCONFIG : '{}',\n"
        "\tX = {} mm,\tY = {} mm,\tZ = {} mm,\n\tW = {} deg,\tP = {} deg,\tR = {} deg\n}};\n",
        n, tracked ? 0 : 1, q ? fanucConfig(*o.robot, q->joints[k]) : "N U T, 0, 0, 0", mm(f.x), mm(f.y), mm(f.z), mm(f.rx),
        mm(f.ry), mm(f.rz));
  };
  auto program = [&](const std::string& name, const std::vector<std::string>& lines, const std::string& positions,
                     const std::string& comment, bool tracked) {
    std::string t = fmt::format(
        "/PROG  {}\n/ATTR\nOWNER\t\t= MNEDITOR;\nCOMMENT\t\t= \"{}\";\nPROG_SIZE\t= 0;\n"
        "FILE_NAME\t= ;\nVERSION\t\t= 0;\nLINE_COUNT\t= {};\nMEMORY_SIZE\t= 0;\n"
        "PROTECT\t\t= READ_WRITE;\nTCD:  STACK_SIZE\t= 0,\n      TASK_PRIORITY\t= 50,\n"
        "      TIME_SLICE\t= 0,\n      BUSY_LAMP_OFF\t= 0,\n      ABORT_REQUEST\t= 0,\n"
        "      PAUSE_REQUEST\t= 0;\nDEFAULT_GROUP\t= 1,*,*,*,*;\nCONTROL_CODE\t= 00000000 00000000;\n",
        name, comment, lines.size());
    if (tracked)  // a line-tracking program on the conveyor's schedule (option Line Tracking)
      t += fmt::format(
          "/APPL\n  LINE_TRACK ;\n    LINE_TRACK_SCHEDULE_NUMBER      : {} ;\n    LINE_TRACK_BOUNDARY_NUMBER      : 0 ;\n"
          "    CONTINUE_TRACK_AT_PROG_END      : TRUE ;\n",
          track->conveyor.unit);
    t += "/MN\n";
    for (std::size_t i = 0; i < lines.size(); ++i) t += fmt::format("{:>4}:{}\n", i + 1, lines[i]);
    t += "/POS\n" + positions + "/END\n";
    return t;
  };
  bool on = false;
  int brush = 0;
  const std::string go = o.brush_output.empty() ? "1" : o.brush_output;
  const std::pair<std::string, std::string> progress = progressSignals(o, "2", "2");
  // The cell's interlock: the wait before motion k, the count after it.
  auto wait = [&](std::vector<std::string>& lines, std::size_t k) {
    if (const std::size_t n = waitBefore(o, k)) lines.push_back(fmt::format("  WAIT GI[{}]>={} ;", progress.second, n));
  };
  auto count = [&](std::vector<std::string>& lines, std::size_t k) {
    if (const std::size_t n = countAfter(o, k)) lines.push_back(fmt::format("  GO[{}]={} ;", progress.first, n));
  };
  // Home at motion k (the first or the last).
  auto home = [&](std::vector<std::string>& lines, std::size_t k) {
    wait(lines, k);
    lines.emplace_back("J P[1] 100% FINE    ;");
    count(lines, k);
  };
  std::vector<std::string> main_lines{"  UFRAME_NUM=1 ;", "  UTOOL_NUM=1 ;", fmt::format("  DO[{}]=OFF ;", out)};
  if (o.interlock) main_lines.push_back(fmt::format("  GO[{}]=0 ;", progress.first));
  home(main_lines, 0);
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
      positions += pos(n, k);
      if (const int b = brushSwitch(mo, brush)) lines.push_back(fmt::format("  GO[{}]={} ;", go, b));  // the brush number
      if (mo.gun != on) {
        lines.push_back(fmt::format("  DO[{}]={} ;", out, mo.gun ? "ON" : "OFF"));
        on = mo.gun;
      }
      const bool last = k + 1 == parts[s].second;
      wait(lines, k);
      if (mo.kind == Motion::Kind::joint)
        lines.push_back(fmt::format("J P[{}] 100% {}    ;", n, last ? "FINE" : term));
      else
        lines.push_back(
            fmt::format("L P[{}] {:.0f}mm/sec {}    ;", n, std::max(1.0, std::round(mo.speed_mm_s)), last ? "FINE" : term));
      count(lines, k);
    }
    subs.push_back({name + ".ls", program(name, lines, positions, "spraypath part " + std::to_string(s + 1), track != nullptr)});
    main_lines.push_back(fmt::format("  CALL {} ;", name));
  }
  if (track) {  // the part at the pickup position: the tracking programs follow it from there
    main_lines.insert(
        std::find(main_lines.begin(), main_lines.end(), "J P[1] 100% FINE    ;") + 1,  // after the first home
        {fmt::format("  ! part: belt {} mm, sync at {} counts ;", mm(track->trigger.belt_mm),
                     mm((track->trigger.belt_mm + track->conveyor.sync_distance_mm) * track->conveyor.counts_per_mm)),
         fmt::format("  WAIT DI[{}]=ON ;", track->conveyor.part_input)});
  }
  home(main_lines, m.size() - 1);
  r.files.push_back({base + ".ls", program(base, main_lines, pos(1, 0), "spraypath", false)});
  for (auto& f : subs) r.files.push_back(std::move(f));
  return r;
}

// UR: metres and rotation vectors, kept continuous (θ·u and (θ − 2π)·u are the same rotation).

}  // namespace spraypath::detail
