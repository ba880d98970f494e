// The poses as CSV writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

ExportResult writeCsv(const std::vector<Motion>& m, const ProgramJoints* joints, const ExportOptions& o) {
  const Eigen::Isometry3d w = o.work_frame.isometry();
  ExportResult r;
  // With the robot: its joint values at every target, deg, and their configuration (branch).
  std::string s = "motion,kind,role,pass,waypoint,x_mm,y_mm,z_mm,qw,qx,qy,qz,a_deg,b_deg,c_deg,speed_mm_s,gun";
  s += joints ? ",j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg,configuration" : "";
  // Tracked: home in the robot base, the rest in the part's frame (it moves with the belt), and the trigger.
  s += o.tracking ? ",frame,trigger_belt_mm" : "";
  s += o.brushes ? ",brush" : "";  // the brush number the motion runs with
  // A cell's interlock: before the motion wait for the other's count to reach this; after it, this one's count.
  s += o.interlock ? ",wait_for_other_blocks,blocks_done\n" : "\n";
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const bool tracked = o.tracking && mo.role != Motion::Role::home;
    const Eigen::Isometry3d b = tracked ? mo.pose : w * mo.pose;
    const Eigen::Quaterniond q = quat(b);
    const Frame6 f = Frame6::fromIsometry(b);
    s += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", k, mo.kind == Motion::Kind::joint ? "joint" : "linear",
                     toString(mo.role), mo.pass, mo.waypoint, mm(f.x), mm(f.y), mm(f.z), q9(q.w()), q9(q.x()), q9(q.y()),
                     q9(q.z()), mm(f.rz), mm(f.ry), mm(f.rx), mm(mo.speed_mm_s), mo.gun ? 1 : 0);
    if (joints) {
      for (double v : joints->joints[k]) s += fmt::format(",{}", mm(v * 180 / std::numbers::pi));
      s += fmt::format(",{}", joints->branch[k]);
    }
    if (o.tracking) s += fmt::format(",{},{}", tracked ? "part" : "robot_base", mm(o.tracking->trigger.belt_mm));
    if (o.brushes) s += fmt::format(",{}", mo.brush);
    if (o.interlock) s += fmt::format(",{},{}", waitBefore(o, k), countAfter(o, k));
    s += "\n";
  }
  r.files.push_back({o.name + ".csv", std::move(s)});
  return r;
}

}  // namespace spraypath::detail
