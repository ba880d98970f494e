#pragma once
// The robot-program writers, one file a language (export_<language>.cpp), over one motion list
// (motion.hpp); export.cpp picks one. Shared number formats and the module split. Not installed.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "spraypath/error.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/export.hpp"

namespace spraypath::detail {

// Numbers: mm and degrees with 6 decimals, quaternions with 9, metres with 9 (sub-µm round trips).
inline std::string mm(double v) { return fmt::format("{:.6f}", v); }
inline std::string q9(double v) { return fmt::format("{:.9f}", v); }

inline Eigen::Quaterniond quat(const Eigen::Isometry3d& t) { return Eigen::Quaterniond(t.linear()).normalized(); }

// Module split: groups of consecutive non-home motions with at most `max` of them, cut at pass
// boundaries when a pass fits.
inline std::vector<std::pair<std::size_t, std::size_t>> modules(const std::vector<Motion>& m, std::size_t max) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const std::size_t first = 1, last = m.size() - 1;  // between the two home motions
  std::size_t at = first;
  while (at < last) {
    std::size_t end = std::min(last, at + max);
    if (end < last) {  // back up to a pass start if there is one in range
      std::size_t cut = end;
      while (cut > at + 1 && m[cut].role != Motion::Role::approach) --cut;
      if (m[cut].role == Motion::Role::approach && cut > at) end = cut;
    }
    out.emplace_back(at, end);
    at = end;
  }
  return out;
}

// The brush motion k switches to (0: none; ExportOptions::brushes): where it differs from the
// brush in effect, which `now` keeps.
inline int brushSwitch(const Motion& m, int& now) {
  if (m.brush == 0 || m.brush == now) return 0;
  now = m.brush;
  return now;
}

// The cell's interlock (ExportOptions::interlock): the other's count the program waits for before
// motion k (0: none), and its own count once motion k is passed (0: motion k ends no block).
inline std::size_t waitBefore(const ExportOptions& o, std::size_t k) {
  if (!o.interlock) return 0;
  const auto& w = o.interlock->waits;
  const auto it = std::find_if(w.begin(), w.end(), [k](const std::pair<std::size_t, std::size_t>& x) { return x.first == k; });
  return it == w.end() ? 0 : it->second;
}
inline std::size_t countAfter(const ExportOptions& o, std::size_t k) {
  if (!o.interlock) return 0;
  const auto& e = o.interlock->block_ends;
  const auto it = std::find(e.begin(), e.end(), k);
  return it == e.end() ? 0 : static_cast<std::size_t>(it - e.begin()) + 1;
}
// The progress output and input of ExportOptions::interlock, or the language's defaults.
inline std::pair<std::string, std::string> progressSignals(const ExportOptions& o, const char* out, const char* in) {
  if (!o.interlock) return {out, in};
  return {o.interlock->output.empty() ? out : o.interlock->output, o.interlock->input.empty() ? in : o.interlock->input};
}

// The writers' `q`: the joint values of every motion on the robot (ExportOptions::robot), or null.

// The quarter turn a joint value lies in (ABB's cf1, cf4, cf6): 0 for [0°, 90°), −1 for [−90°, 0°), …
inline int quadrant(double rad) { return static_cast<int>(std::floor(rad / (std::numbers::pi / 2))); }
// The turn number of a joint value (FANUC): 0 for (−180°, 180°], 1 for (180°, 540°], …
inline int turnNumber(double rad) { return static_cast<int>(std::ceil((rad - std::numbers::pi) / (2 * std::numbers::pi))); }

// ABB confdata [cf1, cf4, cf6, cfx] of joint values q (cfx: 4 behind axis 1 + 2 elbow down + 1
// axis 5 negative, ABB's table for its six-axis arms).
inline std::string rapidConf(const RobotModel& r, const Joints& q) {
  const ArmPosture a = armPosture(r.arm, q);
  return fmt::format("[{},{},{},{}]", quadrant(q[0]), quadrant(q[3]), quadrant(q[5]),
                     4 * a.behind_axis1 + 2 * a.elbow_down + a.wrist_negative);
}

// KUKA Status and Turn of joint values q: Status bit 0 the overhead area (wrist centre behind
// axis 1), bit 1 A3 past the stretched arm (the elbow up), bit 2 A5 <= 0; Turn bit i set where
// axis i+1 is below 0.
inline std::pair<int, int> kukaStatusTurn(const RobotModel& r, const Joints& q) {
  const ArmPosture a = armPosture(r.arm, q);
  int turn = 0;
  for (int i = 0; i < 6; ++i) turn |= (q[i] < 0) << i;
  return {a.behind_axis1 | (!a.elbow_down) << 1 | (q[4] <= 0) << 2, turn};
}

// FANUC CONFIG of joint values q: wrist N (J5 >= 0) or F, elbow U or D, arm T (front) or B, and
// the turn numbers of J1, J4 and J6.
inline std::string fanucConfig(const RobotModel& r, const Joints& q) {
  const ArmPosture a = armPosture(r.arm, q);
  return fmt::format("{} {} {}, {}, {}, {}", a.wrist_negative ? 'F' : 'N', a.elbow_down ? 'D' : 'U', a.behind_axis1 ? 'B' : 'T',
                     turnNumber(q[0]), turnNumber(q[3]), turnNumber(q[5]));
}

ExportResult writeRapid(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);  ///< export_rapid.cpp
ExportResult writeKrl(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);    ///< export_krl.cpp
ExportResult writeFanuc(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);  ///< export_fanuc.cpp
ExportResult writeUr(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);     ///< export_urscript.cpp
ExportResult writeYaml(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);   ///< export_poses_yaml.cpp
ExportResult writeCsv(const std::vector<Motion>& m, const ProgramJoints* q, const ExportOptions& o);    ///< export_csv.cpp

}  // namespace spraypath::detail
