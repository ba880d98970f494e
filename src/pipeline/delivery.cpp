#include "spraypath/delivery.hpp"

#include <fmt/format.h>

namespace spraypath {

PartOnLine placeOnLine(PlanResult& plan, const PartTrigger& trigger, const std::optional<ConveyorOptions>& conveyor,
                       const MotionOptions& motion) {
  PartOnLine line{.trigger = trigger, .conveyor = conveyor};
  if (!conveyor || plan.path.waypointCount() == 0) return line;  // no program (every waypoint cut): no window
  // The robot's cycle time (a cell's: its robots' later finish), else the program's moves at their speeds.
  const bool cell = plan.cell && plan.cell->zones;
  line.program_time_from = cell ? "cell cycle time" : plan.cycle ? "robot cycle time" : "path at its speeds";
  const double program_s = cell         ? plan.cell->zones->cycle_s
                           : plan.cycle ? plan.cycle->total_s
                                        : motionTime(motionList(plan.path, plan.gun_speed_mm_s, motion));
  ConveyorOptions at = *conveyor;  // with the robot on the belt: the program starts at the pickup its check chose
  if (plan.belt && plan.belt->reached) at.window_start_mm = plan.belt->pickup_mm;
  line.window = startWindow(at, trigger, program_s);
  const StartWindow& w = *line.window;
  if (!w.fits && plan.usable()) {
    plan.verdict = Verdict::too_long_for_window;
    plan.verdict_message = fmt::format(
        "the program takes {:.1f} s ({}): picked up at belt position {:.0f} mm, the part would be at {:.0f} mm when "
        "it ends, {:.0f} mm past the window's end at {:.0f} mm [part_too_long_for_window]",
        w.program_s, line.program_time_from, w.pickup_belt_mm, w.finish_belt_mm, -w.slack_mm, w.end_belt_mm);
  }
  return line;
}

std::optional<ExportResult> gatedProgram(const ToolPath& path, double speed_mm_s, Verdict verdict, const ExportOptions& program) {
  if (verdict != Verdict::ok) return std::nullopt;
  return exportProgram(path, speed_mm_s, program);
}

std::optional<ExportResult> deliverProgram(const PlanResult& plan, const ExportOptions& program) {
  ExportOptions o = program;
  if (o.robot) o.joints = plan.program_joints;  // the joint values the plan checked, moves and all
  return gatedProgram(plan.path, plan.gun_speed_mm_s, plan.verdict, o);
}

Delivery deliver(PlanResult& plan, const PlanOptions& options, const DeliveryOptions& d) {
  Delivery out;
  if (d.trigger) out.line = placeOnLine(plan, *d.trigger, d.conveyor, d.motion);
  out.toolpath_json = toolPathToJson(plan, options, d.source, out.line);
  return out;
}

}  // namespace spraypath
