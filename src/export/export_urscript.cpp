// The Universal Robots URScript (.script) writer (export_writers.hpp).
#include "export_writers.hpp"

namespace spraypath::detail {

namespace {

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

}  // namespace

ExportResult writeUr(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o) {
  const std::string out = o.gun_output.empty() ? "0" : o.gun_output;
  const Eigen::Isometry3d w = o.work_frame.isometry();
  ExportResult r;
  Eigen::Vector3d rv = Eigen::Vector3d::Zero(), tool_rv = Eigen::Vector3d::Zero();
  std::string s = fmt::format("def {}():\n", o.name);
  s += fmt::format(
      "  # spraypath robot program: {} motions; poses in the robot base frame ({}), m and\n"
      "  # rotation vectors; gun on digital output {}; blend radii at most 45 % of the adjacent moves\n",
      m.size(), o.tracking ? "the part's at the sync point, tracked along the belt" : "work frame applied", out);
  s += fmt::format("  set_tcp({})\n  set_digital_out({}, False)\n", urPose(o.tool_frame.isometry(), tool_rv), out);
  // Tracked: the poses of the part at the sync point, in the robot base, shifted by how far past it
  // the part was when tracking started (URScript tracks from where the part is at that moment).
  const ConveyorTracking* track = o.tracking ? &*o.tracking : nullptr;
  const Eigen::Isometry3d at_sync = track ? partFrameAtSync(track->conveyor, w) : w;
  bool on = false;
  int brush = 0;
  const std::string reg = o.brush_output.empty() ? "0" : o.brush_output;
  const std::pair<std::string, std::string> progress = progressSignals(o, "1", "1");
  if (o.interlock)
    s += fmt::format(
        "  # cell interlock: output integer register {} counts the blocks (home, each pass with its moves) done,\n"
        "  # input integer register {} is the other robot's count, waited on before a block that follows one of its\n"
        "  write_output_integer_register({}, 0)\n",
        progress.first, progress.second, progress.first);
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Motion& mo = m[k];
    if (const std::size_t n = waitBefore(o, k))
      s += fmt::format("  while read_input_integer_register({}) < {}:\n    sync()\n  end\n", progress.second, n);
    const bool tracked = track && mo.role != Motion::Role::home;
    const Eigen::Isometry3d t = (tracked ? at_sync : w) * mo.pose;
    if (track && k + 1 == m.size()) s += "  stop_conveyor_tracking()\n";
    if (track && k == 1) {
      const ConveyorOptions& c = track->conveyor;
      const Eigen::Vector3d d = travelDirection(w);
      const double sync = (track->trigger.belt_mm + c.sync_distance_mm) * c.counts_per_mm;
      s += fmt::format(
          "  # conveyor tracking (conveyor_pulse_decode set up in the installation): the part's first profile was taken at\n"
          "  # belt position {} mm (frame {}); the poses below are the part's at the sync point, {} counts\n"
          "  sync_ticks = {}\n  while get_conveyor_tick_count() < {}:\n    sync()\n  end\n"
          "  start_ticks = get_conveyor_tick_count()\n  track_conveyor_linear(p[{},{},{},0,0,0], {})\n"
          "  past_m = (start_ticks - sync_ticks) / {}\n  shift = p[{} * past_m, {} * past_m, {} * past_m, 0, 0, 0]\n",
          mm(track->trigger.belt_mm), track->trigger.frame, mm(sync), mm(sync), mm(sync + c.window_start_mm * c.counts_per_mm),
          q9(d.x()), q9(d.y()), q9(d.z()), mm(c.counts_per_mm * 1000), mm(c.counts_per_mm * 1000), q9(d.x()), q9(d.y()),
          q9(d.z()));
    }
    if (const int b = brushSwitch(mo, brush))  // the brush number, for the paint controller
      s += fmt::format("  write_output_integer_register({}, {})\n", reg, b);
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
    // The joint values checked: the controller takes their configuration (on the moving belt they
    // hold at one instant only: a tracked joint move goes to the pose, solved as the part moves).
    if (mo.kind == Motion::Kind::joint && q && !tracked) {
      const Joints& j = q->joints[k];
      s += fmt::format("  movej([{},{},{},{},{},{}], a=1.4, v=1.05)\n", q9(j[0]), q9(j[1]), q9(j[2]), q9(j[3]), q9(j[4]),
                       q9(j[5]));
      urPose(t, rv);  // keeps the rotation vectors after it continuous
    } else {
      const std::string pose = tracked ? "pose_add(shift, " + urPose(t, rv) + ")" : urPose(t, rv);
      if (mo.kind == Motion::Kind::joint)
        s += fmt::format("  movej({}, a=1.4, v=1.05)\n", pose);
      else
        s += fmt::format("  movel({}, a=1.2, v={}, r={})\n", pose, q9(mo.speed_mm_s / 1000), q9(blend / 1000));
    }
    if (const std::size_t n = countAfter(o, k)) s += fmt::format("  write_output_integer_register({}, {})\n", progress.first, n);
  }
  s += fmt::format("  set_digital_out({}, False)\nend\n{}()\n", out, o.name);
  r.files.push_back({o.name + ".script", std::move(s)});
  return r;
}

}  // namespace spraypath::detail
