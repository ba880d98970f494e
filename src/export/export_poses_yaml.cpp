// The poses as YAML writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

ExportResult writeYaml(const std::vector<Motion>& m, const ProgramJoints* joints, const ExportOptions& o) {
  const Eigen::Isometry3d w = o.work_frame.isometry();
  // Tracked: home in the robot base, the rest in the part's frame (frame_id part, moving with the belt).
  auto pose = [&](const Eigen::Isometry3d& t, bool tracked = false) {
    const Eigen::Isometry3d b = tracked ? t : w * t;
    const Eigen::Quaterniond q = quat(b);
    const Eigen::Vector3d p = b.translation() / 1000;
    return fmt::format("{{position: [{}, {}, {}], orientation: [{}, {}, {}, {}]", q9(p.x()), q9(p.y()), q9(p.z()), q9(q.x()),
                       q9(q.y()), q9(q.z()), q9(q.w()));
  };
  ExportResult r;
  std::string s =
      "# spraypath poses: metres, quaternions [x, y, z, w], robot base frame (work frame applied);\n"
      "# tool_frame is the gun tip in the flange frame; spray: gun on for the segment that starts at the pose;\n"
      "# joints (with a robot model): its joint values at the pose, rad\n";
  s += fmt::format("program: {}\nframe_id: {}\nunits: m\n", o.name, o.tracking ? "part" : "robot_base");
  if (o.tracking) {
    const ConveyorTracking& t = *o.tracking;
    const Eigen::Isometry3d at_sync = partFrameAtSync(t.conveyor, w);
    s += fmt::format("trigger: {{frame: {}, belt_mm: {}, counts: {}}}\nconveyor: {{sync_counts: {}, part_frame_at_sync: {}}}}}\n",
                     t.trigger.frame, mm(t.trigger.belt_mm), mm(t.trigger.belt_mm * t.conveyor.counts_per_mm),
                     mm((t.trigger.belt_mm + t.conveyor.sync_distance_mm) * t.conveyor.counts_per_mm),
                     pose(w.inverse() * at_sync));
  }
  s += "tool_frame: " + pose(w.inverse() * o.tool_frame.isometry()) + "}\n";
  s += "home: " + pose(m.front().pose) + "}\n";
  if (o.interlock)  // each pass entry a block: its count as it is done, the count of the other's it waits for
    s += fmt::format("interlock: {{progress_output: '{}', progress_input: '{}', blocks: {}}}\n", o.interlock->output,
                     o.interlock->input, o.interlock->block_ends.size());
  s += "passes:\n";
  const bool tr = o.tracking.has_value();
  std::size_t open = static_cast<std::size_t>(-1);  // the pass whose entry is open
  std::string back;                                 // travel after the last pass
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const bool before_pass = mo.role == Motion::Role::travel || mo.role == Motion::Role::approach;
    if (before_pass && mo.pass != open && mo.pass < m.back().pass) {
      open = mo.pass;
      s += fmt::format("  - index: {}\n", mo.pass);
      if (const std::size_t n = waitBefore(o, k)) s += fmt::format("    wait_for_other_blocks: {}\n", n);  // a cell's interlock
      if (mo.role == Motion::Role::travel) s += "    travel:\n";
    }
    if (mo.role == Motion::Role::travel && mo.pass < m.back().pass) s += "      - " + pose(mo.pose, tr) + "}\n";
    if (mo.role == Motion::Role::travel && mo.pass >= m.back().pass) back += "  - " + pose(mo.pose, tr) + "}\n";
    if (mo.role == Motion::Role::approach) s += fmt::format("    approach: {}}}\n    poses:\n", pose(mo.pose, tr));
    if (mo.role == Motion::Role::path) {
      const bool spray = k + 1 < m.size() && m[k + 1].role == Motion::Role::path && m[k + 1].gun;
      const double v = k + 1 < m.size() && m[k + 1].role == Motion::Role::path ? m[k + 1].speed_mm_s : 0;
      std::string j;  // with the robot: its joint values there, rad
      if (joints) {
        const Joints& a = joints->joints[k];
        j = fmt::format(", joints: [{}, {}, {}, {}, {}, {}]", q9(a[0]), q9(a[1]), q9(a[2]), q9(a[3]), q9(a[4]), q9(a[5]));
      }
      // With brushes: the brush of the segment that starts here.
      const std::string b = o.brushes && k + 1 < m.size() && m[k + 1].role == Motion::Role::path
                                ? fmt::format(", brush: {}", m[k + 1].brush)
                                : std::string();
      s += fmt::format("      - {}, spray: {}, speed: {}{}{}}}\n", pose(mo.pose, tr), spray ? "true" : "false", q9(v / 1000), j,
                       b);
    }
    if (mo.role == Motion::Role::retract) s += "    retract: " + pose(mo.pose, tr) + "}\n";
  }
  if (!back.empty()) s += "return:\n" + back;
  r.files.push_back({o.name + ".yaml", std::move(s)});
  return r;
}

}  // namespace spraypath::detail
