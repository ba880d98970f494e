// The KUKA KRL (.src + .dat) writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

namespace {

// A POS; with joint values, its Status and Turn (the configuration they are in).
std::string kukaPos(const Eigen::Isometry3d& t, const Joints* q = nullptr, const ExportOptions* o = nullptr) {
  const Frame6 f = Frame6::fromIsometry(t);
  std::string st;
  if (q) {
    const auto [status, turn] = kukaStatusTurn(*o->robot, *q);
    st = fmt::format(",S {},T {}", status, turn);
  }
  return fmt::format("{{X {},Y {},Z {},A {},B {},C {}{}}}", mm(f.x), mm(f.y), mm(f.z), mm(f.rz), mm(f.ry), mm(f.rx), st);
}

}  // namespace

ExportResult writeKrl(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o) {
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
  int brush = 0;
  const int first = o.brush_output.empty() ? 9 : std::stoi(o.brush_output);
  const std::string brush_signal =  // the brush number: 8 outputs from $OUT[first]
      o.brushes ? fmt::format("  SIGNAL GO_BRUSH $OUT[{}] TO $OUT[{}]\n", first, first + 7) : std::string();
  std::vector<ProgramFile> subs;
  std::string calls;
  const std::pair<std::string, std::string> progress = progressSignals(o, "20", "20");
  const int progress_out = o.interlock ? std::stoi(progress.first) : 0,
            progress_in = o.interlock ? std::stoi(progress.second) : 0;
  // The cell's interlock: the wait before motion k; the count as the robot passes motion k's
  // target (a trigger at its end: an assignment would run ahead with the advance run).
  auto wait = [&o](std::size_t k) {
    const std::size_t n = waitBefore(o, k);
    return n ? fmt::format("  WAIT FOR GI_OTHER>={}\n", n) : std::string();
  };
  auto count = [&o](std::size_t k) {
    const std::size_t n = countAfter(o, k);
    return n ? fmt::format("  TRIGGER WHEN DISTANCE=1 DELAY=0 DO GO_PROGRESS={}\n", n) : std::string();
  };
  const std::string progress_signals =
      o.interlock ? fmt::format("  SIGNAL GO_PROGRESS $OUT[{}] TO $OUT[{}]\n  SIGNAL GI_OTHER $IN[{}] TO $IN[{}]\n", progress_out,
                                progress_out + 7, progress_in, progress_in + 7)
                  : std::string();
  auto home = [&](std::size_t k) {
    const std::size_t n = countAfter(o, k);
    return wait(k) + "  PTP XHOME\n" + (n ? fmt::format("  WAIT SEC 0\n  GO_PROGRESS={}\n", n) : std::string());
  };
  for (std::size_t s = 0; s < parts.size(); ++s) {
    const std::string name = fmt::format("{}_{}", o.name, s + 1);
    std::string src = header("DEF", name + "()"), dat = header("DEFDAT", name + " PUBLIC");
    src += brush_signal, src += progress_signals;
    for (std::size_t k = parts[s].first; k < parts[s].second; ++k) {
      const Motion& mo = m[k];
      const std::string target = fmt::format("XP{}", k);
      dat += fmt::format("  DECL POS {}={}\n", target, kukaPos(mo.pose, q ? &q->joints[k] : nullptr, &o));
      if (std::abs(mo.speed_mm_s - vel) > 1e-9) {
        vel = mo.speed_mm_s;
        src += fmt::format("  $VEL.CP={:.9f}\n", vel / 1000);
      }
      if (const int b = brushSwitch(mo, brush))  // the brush number on the output group, at the motion's start
        src += fmt::format("  TRIGGER WHEN DISTANCE=0 DELAY=0 DO GO_BRUSH={}\n", b);
      if (mo.gun != on) {
        src += fmt::format("  TRIGGER WHEN DISTANCE=0 DELAY=0 DO $OUT[{}]={}\n", out, mo.gun ? "TRUE" : "FALSE");
        on = mo.gun;
      }
      const bool last = k + 1 == parts[s].second;
      src += wait(k) + count(k);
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
      "  ; spraypath robot program: {} motions in {} module(s); positions in $BASE = {},\n"
      "  ; mm and degrees (A, B, C = Z, Y', X''); gun output $OUT[{}] switched by TRIGGER at motion starts\n",
      m.size(), parts.size(), o.tracking ? "the part's frame (XHOME: spraypath's base frame)" : "spraypath's base frame", out);
  src += fmt::format("  $BASE={}\n  $TOOL={}\n", kukaPos(o.work_frame.isometry()), kukaPos(o.tool_frame.isometry()));
  src += fmt::format("  $APO.CDIS={}\n  $APO.CPTP=50\n  $VEL.CP={:.9f}\n  $OUT[{}]=FALSE\n", mm(o.zone_mm),
                     o.travel_speed_mm_s / 1000, out);
  if (o.interlock)
    src += fmt::format(
        "  ; cell interlock: GO_PROGRESS ($OUT[{}..{}]) counts the blocks (home, each pass with its moves) done,\n"
        "  ; GI_OTHER ($IN[{}..{}]) is the other robot's count, waited on before a block that follows one of its\n"
        "{}  GO_PROGRESS=0\n",
        progress_out, progress_out + 7, progress_in, progress_in + 7, progress_signals);
  if (o.tracking) {  // wait for the part, then follow it: the base linked to the conveyor's moving frame
    const ConveyorTracking& t = *o.tracking;
    const int mach = t.conveyor.unit + 1;  // MACHINE_DEF[1] is the robot
    src += fmt::format(
        "  ; conveyor tracking (KUKA.ConveyorTech, conveyor {0} = MACHINE_DEF[{1}]): the part's first profile was taken at\n"
        "  ; belt position {2} mm ({3} counts, frame {4}); it reaches the sync point at {5} counts. $IN[{6}] says it is\n"
        "  ; {7} mm past it; then $BASE follows it (EK: the conveyor's moving frame times the part's frame at sync)\n",
        t.conveyor.unit, mach, mm(t.trigger.belt_mm), mm(t.trigger.belt_mm * t.conveyor.counts_per_mm), t.trigger.frame,
        mm((t.trigger.belt_mm + t.conveyor.sync_distance_mm) * t.conveyor.counts_per_mm), t.conveyor.part_input,
        mm(t.conveyor.window_start_mm));
    src += fmt::format("{}  WAIT FOR $IN[{}]\n  $BASE=EK(MACHINE_DEF[{}].ROOT,MACHINE_DEF[{}].MECH_TYPE,{})\n", home(0),
                       t.conveyor.part_input, mach, mach, kukaPos(trackedUserFrame(t.conveyor, o.work_frame.isometry())));
    src += calls + fmt::format("  $BASE={}\n{}END\n", kukaPos(o.work_frame.isometry()), home(m.size() - 1));
  } else {
    src += home(0) + calls + home(m.size() - 1) + "END\n";
  }
  std::string dat = header("DEFDAT", o.name + " PUBLIC");
  dat += fmt::format("  DECL POS XHOME={}\nENDDAT\n", kukaPos(m.front().pose, q ? &q->joints.front() : nullptr, &o));
  r.files.push_back({o.name + ".src", std::move(src)});
  r.files.push_back({o.name + ".dat", std::move(dat)});
  for (auto& f : subs) r.files.push_back(std::move(f));
  return r;
}

}  // namespace spraypath::detail
