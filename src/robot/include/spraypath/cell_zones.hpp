#pragma once
/// \file cell_zones.hpp
/// The stage "cell zones": where the two robots of a cell could meet, and the interlocks that keep
/// them apart. Each robot's program (its motions at the joint values checked and timed) is cut
/// into blocks: the start (home), each pass with the moves into it (travel, approach, path,
/// retract), and the end (the move home). Along each motion each link's capsule
/// (RobotModel::links) is taken at the joint samples link_clearance.hpp takes, its radius grown by
/// half the most an end moves between two samples (every capsule in between lies within that of
/// one of them) and 1 mm (the arc bulges less). Two blocks of the two robots conflict where a
/// capsule of one comes within `clearance_mm` of a capsule of the other (segment to segment):
/// conservative, since when each robot is there is not asked.
///
/// The interlock orders every conflicting pair (the block that starts first in the two programs
/// run side by side unhindered goes first, or the first robot's in every pair, or the second's:
/// whichever gives the shorter cycle), and the other robot waits before its block until the
/// first has finished (each robot counts its finished blocks on a progress output wired to the
/// other's progress input, and waits on the other's count). A robot never waits with the gun on
/// (it waits between blocks), two conflicting blocks never run at once, and the order (one timeline's, or
/// every pair one way) has no cycle (neither robot can wait for the other at once). With no conflict the
/// swept volumes stay apart and no robot waits.
///
/// The cell's cycle: both programs start together; each block starts when the one before it in its
/// program has finished and the other robot has finished every block it waits for. The cycle is
/// the later of the two finishes.

#include <array>
#include <cstddef>
#include <vector>

#include "spraypath/cycle_time.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// One robot's program in the cell, as checked and timed.
struct CellProgram {
  const RobotModel* robot = nullptr;
  const std::vector<Motion>* motions = nullptr;
  const ProgramJoints* joints = nullptr;   ///< one set per motion (programJoints)
  const CycleTimeResult* cycle = nullptr;  ///< its profile times the motions
};

/// Options of the stage.
struct CellZonesOptions {
  double clearance_mm = 50;       ///< the two arms' capsules keep at least this apart, mm, >= 0
  double max_joint_step_deg = 1;  ///< joint samples along a motion at most this apart, deg, > 0
  void validate() const;          ///< throws Error(usage)
};

/// A block of a robot's program in the cell.
struct CellBlock {
  std::size_t first_motion = 0, last_motion = 0;  ///< its motions (motion list indices)
  double start_s = 0, end_s = 0;                  ///< in the program's own time, s from its start (no waits)
  /// Before it the robot waits until the other has finished this many of its blocks (0: no wait).
  std::size_t after_other_blocks = 0;
  double wait_s = 0;  ///< what the robot waits there in the cell's cycle, s
};

/// One robot in the cell's cycle.
struct RobotInZones {
  std::vector<CellBlock> blocks;  ///< in program order
  double program_s = 0;           ///< its program alone, home to home (CycleTimeResult::total_s)
  double waits_s = 0;             ///< its waits in the cell's cycle
  double finish_s = 0;            ///< program_s + waits_s
};

/// The stage's result.
struct CellZonesResult {
  bool apart = true;  ///< no block of one robot comes within the clearance of one of the other's: no interlock
  /// The least distance between the two robots' capsules, mm (a lower bound, 0 where they overlap;
  /// looked at closely only below the clearance, else the distance of boxes round them).
  double closest_mm = 0;
  double clearance_mm = 0;  ///< CellZonesOptions::clearance_mm
  std::array<RobotInZones, 2> robots;
  double cycle_s = 0;                  ///< the cell's: the later finish
  std::size_t conflicting_blocks = 0;  ///< pairs of blocks (one of each robot) within the clearance
  std::vector<StageReport> stages;
};

/// The shared zone of `programs` and the cell's cycle with its interlocks. Throws Error(usage) for
/// bad options, a robot without links (the arms cannot be checked) or a program whose joint values
/// or profile are another's. O(motions × samples × links + conflicting block pairs × their motions²).
[[nodiscard]] CellZonesResult shareTheZone(const std::array<CellProgram, 2>& programs, const CellZonesOptions& options = {});

}  // namespace spraypath
