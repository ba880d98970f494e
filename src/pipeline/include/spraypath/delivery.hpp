#pragma once
/// \file delivery.hpp
/// What a plan delivers, the same for `spraypath plan`, `spraypath export` and line mode: on a
/// line the part's trigger and start window (a program that cannot finish inside the window turns
/// the verdict to too_long_for_window), the tool path document with the verdict, and the robot
/// program only where the verdict lets the path run, with the joint values the plan checked.

#include <optional>
#include <string>

#include "spraypath/export.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

/// Where and how a plan is delivered.
struct DeliveryOptions {
  ToolPathSource source{};                    ///< the tool path's `source` block
  std::optional<PartTrigger> trigger{};       ///< the part on the line: its first profile's frame and belt position
  std::optional<ConveyorOptions> conveyor{};  ///< with the trigger: the start window (its belt speed given)
  /// The program's moves, timed for the window where no robot model times them (the plan's).
  MotionOptions motion{};
};

/// What was delivered.
struct Delivery {
  std::string toolpath_json;       ///< the spraypath.toolpath/1 document, verdict and window in it
  std::optional<PartOnLine> line;  ///< the trigger and, with the conveyor, the start window
};

/// Delivers `plan`'s tool path (planned with `options`): places it on the line (placeOnLine) and
/// writes its document. The program comes after (deliverProgram), once the tool path is out: on
/// the line the robot can be given the path first. Throws what toolPathToJson throws. Deterministic.
[[nodiscard]] Delivery deliver(PlanResult& plan, const PlanOptions& options, const DeliveryOptions& delivery);

/// The part on the line: its trigger and, with the conveyor, the start window for the program's
/// time (the robot's cycle time when the plan has one, else the moves by `motion` at their
/// speeds; none for a path without waypoints); where an ok plan's program cannot finish inside
/// the window its verdict becomes too_long_for_window, with the reason. With the robot on the
/// belt (PlanResult::belt) the program starts at the pickup its check chose.
[[nodiscard]] PartOnLine placeOnLine(PlanResult& plan, const PartTrigger& trigger, const std::optional<ConveyorOptions>& conveyor,
                                     const MotionOptions& motion);

/// The robot program of `plan` by `program`, nullopt unless the plan is usable. With the robot
/// its plan checked, the program carries exactly the joint values checked (PlanResult::program_joints).
[[nodiscard]] std::optional<ExportResult> deliverProgram(const PlanResult& plan, const ExportOptions& program);

/// The program for a tool path whose verdict is `verdict` (read back from its file, or checked
/// again), nullopt unless that verdict is ok: the gate every program passes.
[[nodiscard]] std::optional<ExportResult> gatedProgram(const ToolPath& path, double speed_mm_s, Verdict verdict,
                                                       const ExportOptions& program);

}  // namespace spraypath
