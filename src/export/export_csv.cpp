// The poses as CSV writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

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

}  // namespace spraypath::detail
