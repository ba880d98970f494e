#pragma once
// The clearance check's cache of checked motions, shared by the check (clearance.cpp) and the
// repair rounds (clearance_repair.cpp). Private to the motion module.

#include <array>
#include <limits>
#include <map>

#include "spraypath/clearance.hpp"

namespace spraypath::detail {

// A motion's clearance: the smallest distance along it and where.
struct Checked {
  double d = std::numeric_limits<double>::infinity();
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  std::size_t queries = 0;
};

// Motions already checked, by their geometry (kind and both ends, bit for bit): the repair rounds
// re-check a motion list in which most motions have not moved.
using CheckKey = std::array<double, 7>;
using CheckCache = std::map<CheckKey, Checked>;
CheckKey checkKey(const std::vector<Motion>& m, std::size_t k);

// checkMotions, with the motions `cache` holds taken from it and the others added to it.
ClearanceResult checkMotionsWith(const Obstacles& obs, const std::vector<Motion>& m, double min_mm, CheckCache* cache);

}  // namespace spraypath::detail
