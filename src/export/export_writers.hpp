#pragma once
// The robot-program writers, one file a language (export_<language>.cpp), over one motion list
// (motion.hpp); export.cpp picks one. Shared number formats and the module split. Not installed.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "spraypath/error.hpp"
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

ExportResult writeRapid(const std::vector<Motion>& m, const ExportOptions& o);  ///< export_rapid.cpp
ExportResult writeKrl(const std::vector<Motion>& m, const ExportOptions& o);    ///< export_krl.cpp
ExportResult writeFanuc(const std::vector<Motion>& m, const ExportOptions& o);  ///< export_fanuc.cpp
ExportResult writeUr(const std::vector<Motion>& m, const ExportOptions& o);     ///< export_urscript.cpp
ExportResult writeYaml(const std::vector<Motion>& m, const ExportOptions& o);   ///< export_poses_yaml.cpp
ExportResult writeCsv(const std::vector<Motion>& m, const ExportOptions& o);    ///< export_csv.cpp

}  // namespace spraypath::detail
