#pragma once
/// \file export.hpp
/// Robot programs from a tool path: ABB RAPID, KUKA KRL (.src/.dat), Universal Robots URScript,
/// FANUC LS, ROS-style pose YAML and a pose CSV. Every writer runs the same motion list
/// (motion.hpp), the gun switched where the tool path's `spray` flag changes.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/brush.hpp"
#include "spraypath/conveyor.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/link_clearance.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/path.hpp"

namespace spraypath {

/// Program languages.
enum class ProgramFormat { rapid, krl, urscript, fanuc_ls, poses_yaml, csv };

/// "rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv".
[[nodiscard]] std::string_view toString(ProgramFormat format);
/// Parses a name of toString(); nullopt for anything else.
[[nodiscard]] std::optional<ProgramFormat> parseProgramFormat(std::string_view text);

/// A rigid frame as X, Y, Z (mm) and RX, RY, RZ (degrees) with R = Rz(RZ)·Ry(RY)·Rx(RX): KUKA's
/// A, B, C = RZ, RY, RX and FANUC's W, P, R = RX, RY, RZ describe the same rotation.
struct Frame6 {
  double x = 0, y = 0, z = 0;     ///< mm
  double rx = 0, ry = 0, rz = 0;  ///< degrees
  [[nodiscard]] Eigen::Isometry3d isometry() const;
  /// The X, Y, Z, RX, RY, RZ of `pose` (RY in [−90°, 90°]; at ±90° RX is 0).
  [[nodiscard]] static Frame6 fromIsometry(const Eigen::Isometry3d& pose);
};

/// Options of program export.
struct ExportOptions {
  ProgramFormat format = ProgramFormat::rapid;
  Frame6 work_frame;               ///< spraypath's base frame in the robot's base frame (RAPID wobj, KRL $BASE, FANUC UFRAME)
  Frame6 tool_frame;               ///< the gun tip (tool frame, z = spray) in the robot's flange frame (TCP)
  double speed_mm_s = 0;           ///< spray speed, mm/s, >= 0 (0: each waypoint's speed, else the tool path's gun speed)
  double travel_speed_mm_s = 500;  ///< approach, retract and moves between passes, mm/s, > 0
  double zone_mm = 5;          ///< blending (RAPID zone, KRL C_DIS, UR blend radius; FANUC CNT100 when > 0, FINE at 0), mm, >= 0
  std::string gun_output;      ///< gun signal: empty = doGun (RAPID), 1 ($OUT, DO[]), 0 (UR digital out)
  double clearance_mm = 100;   ///< approach and retract distance (motion.hpp: back along the spray axis, or up), mm, >= 0
  std::optional<Frame6> home;  ///< home pose in the work frame; default: clearance + 300 mm above the path's centre, gun down
  std::string name = "spraypath";  ///< program / module name ([A-Za-z][A-Za-z0-9_]*)
  std::size_t max_targets = 0;     ///< targets per module (KRL, FANUC) before splitting; 0: the format's limit
  /// The robot that runs the program: its base and tool give the work and tool frames (the two
  /// above are ignored), and every target carries the configuration its checked joint values
  /// are in (RAPID robconf with ConfL\On, KRL Status and Turn, FANUC CONFIG, URScript joint
  /// values for the joint moves; see README "Robot models"). The path must be one the robot runs
  /// with its own orientations (a plan with that robot turned them): else Error(unsafe).
  std::optional<RobotModel> robot;
  /// With the robot: the joint values a plan with it checked (the tool path's `robot.program`, or
  /// PlanResult::program_joints). Written as they are where they are this robot's (fingerprint)
  /// for these motions (whyNotTheseJoints); else, and where unset, found and checked here.
  std::optional<CheckedJoints> joints;
  /// With the robot and no `joints`: the check of a gun-off move made a joint move (see
  /// programJoints; `spraypath export` checks it against the scan).
  JointMoveCheck joint_move_check;
  /// With the robot and joint values found here: the robot file's links are checked along the
  /// program against these (link_clearance.hpp; `spraypath export` gives the scan's); a link too
  /// close is Error(unsafe). None: the links are not checked (the plan checked its own robot's).
  const Obstacles* link_obstacles = nullptr;
  /// Conveyor tracking (README "Conveyor tracking"): the program follows the part on the moving
  /// belt in its vendor's construct (RAPID conveyor work object with WaitWObj/DropWObj, KRL base
  /// linked to the conveyor, FANUC line-tracking programs, URScript track_conveyor_linear); every
  /// target but home is in the part's frame (conveyor.hpp). Unset: static, the part held in the
  /// work frame. Not with `robot` (its reach along a moving belt is not checked).
  std::optional<ConveyorTracking> tracking;
  /// Brushes (brush.hpp): every motion's brush, switched where it changes, as a number on the
  /// brush output: RAPID group output (TriggL/TriggJ with TriggIO \GOp), KRL 8-bit output group
  /// GO_BRUSH from $OUT[brush_output], FANUC GO[brush_output], URScript output integer register
  /// brush_output; CSV and YAML a brush column. Unset: no brush statements.
  std::optional<BrushTable> brushes;
  std::string brush_output;  ///< empty: goBrush (RAPID), 9 (KRL: $OUT[9..16]), 1 (FANUC GO), 0 (UR register)
  /// A two-robot cell's interlock (cell_zones.hpp): the program counts its finished blocks on a
  /// progress output (a group output or integer register, wired to the other robot's progress
  /// input), set to 0 at its start and one more as it passes each block's last target; before a
  /// block that must wait, it waits until the other robot's count reaches the number given. CSV
  /// and YAML carry both numbers. Unset: no interlock.
  struct Interlock {
    std::vector<std::size_t> block_ends;                     ///< the last motion of each block, in order
    std::vector<std::pair<std::size_t, std::size_t>> waits;  ///< (motion, n): before it, wait for the other's count >= n
    /// Empty: goProgress/giProgress (RAPID), 20 (KRL: $OUT[20..27], $IN[20..27]), 2 (FANUC GO/GI), 1 (UR integer registers).
    std::string output, input;
  };
  std::optional<Interlock> interlock;
  void validate() const;  ///< throws Error(usage)
  /// The motion options these stand for (approach = clearance_mm, speeds, home).
  [[nodiscard]] MotionOptions motion() const;
};

/// Whether `name` is a program name every controller accepts: 1-24 letters, digits or _, a letter
/// first (ExportOptions::name).
[[nodiscard]] bool validProgramName(std::string_view name);

/// The motion list with these options (motion.hpp): the same motions every writer writes.
[[nodiscard]] std::vector<Motion> motionList(const ToolPath& path, double default_speed_mm_s, const ExportOptions& options);

/// A written file: its name (the program name plus the format's extension) and its text.
struct ProgramFile {
  std::string name;
  std::string text;
};

/// What export wrote.
struct ExportResult {
  std::vector<ProgramFile> files;  ///< main file first (KRL: .src then .dat; split modules after)
  std::size_t motions = 0;         ///< motions in the program
  std::size_t gun_switches = 0;    ///< gun on/off statements
  std::size_t brush_switches = 0;  ///< brush changes (ExportOptions::brushes)
  std::size_t modules = 1;         ///< modules / sub-programs after splitting
  bool configured = false;         ///< the targets carry the robot's configuration (ExportOptions::robot)
  bool joints_as_checked = false;  ///< configured with ExportOptions::joints as given (what the plan checked)
  /// Configured with joint values found here: why not the ones given ("no joint values given
  /// with the path", or whyNotTheseJoints' answer).
  std::string checked_afresh_because;
  /// Those joint values' links (ExportOptions::link_obstacles given and the robot has links).
  std::optional<LinkClearanceResult> links_checked;
};

/// Writes the program for `path` (default_speed_mm_s: the tool path's gun speed). Throws
/// Error(usage) for bad options, Error(bad_input) for a path without waypoints. Deterministic.
[[nodiscard]] ExportResult exportProgram(const ToolPath& path, double default_speed_mm_s, const ExportOptions& options = {});

}  // namespace spraypath
