#include "spraypath/regions.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <numbers>
#include <unordered_map>

#include "spraypath/error.hpp"
#include "spraypath/normals.hpp"

namespace spraypath {

std::string_view toString(RegionMode mode) { return mode == RegionMode::top ? "top" : mode == RegionMode::all ? "all" : "auto"; }

std::optional<RegionMode> parseRegionMode(std::string_view name) {
  if (name == "top") return RegionMode::top;
  if (name == "all") return RegionMode::all;
  if (name == "auto") return RegionMode::automatic;
  return std::nullopt;
}

void RegionOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(wall_angle_deg > 0 && wall_angle_deg <= 90))
    bad(fmt::format("wall angle must be in (0, 90] degrees, got {}", wall_angle_deg));
  if (!(group_angle_deg > 0 && group_angle_deg <= 90))
    bad(fmt::format("region group angle must be in (0, 90] degrees, got {}", group_angle_deg));
  if (!(cell_spacings > 0) || !std::isfinite(cell_spacings))
    bad(fmt::format("region cells must be > 0 point spacings, got {}", cell_spacings));
  if (!(min_area_mm2 >= 0) || !std::isfinite(min_area_mm2))
    bad(fmt::format("least wall region area must be >= 0 mm², got {}", min_area_mm2));
}

namespace {

constexpr double kDeg = std::numbers::pi / 180;

// Integer cell coordinates, packed 21 bits each (offset so that negative cells fit).
std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t off = 1 << 20;
  return (static_cast<std::uint64_t>(z + off) << 42) | (static_cast<std::uint64_t>(y + off) << 21) |
         static_cast<std::uint64_t>(x + off);
}
std::array<std::int64_t, 3> cellOf(const Eigen::Vector3f& p, double size) {
  return {static_cast<std::int64_t>(std::floor(p.x() / size)), static_cast<std::int64_t>(std::floor(p.y() / size)),
          static_cast<std::int64_t>(std::floor(p.z() / size))};
}

// The points in cells of `size`: each cell's points (increasing), cells in key order.
struct Cells {
  std::vector<std::array<std::int64_t, 3>> at;
  std::vector<std::vector<std::uint32_t>> points;
  std::unordered_map<std::uint64_t, std::uint32_t> index;  // packed key → cell
};
Cells cellsOf(const PointCloud& cloud, double size) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(cloud.size());
  for (std::uint32_t i = 0; i < cloud.size(); ++i) {
    const auto c = cellOf(cloud.points[i], size);
    keyed[i] = {pack(c[0], c[1], c[2]), i};
  }
  std::sort(keyed.begin(), keyed.end());
  Cells out;
  for (const auto& [key, i] : keyed) {
    if (out.points.empty() || out.index.find(key) == out.index.end()) {
      out.index.emplace(key, static_cast<std::uint32_t>(out.points.size()));
      out.at.push_back(cellOf(cloud.points[i], size));
      out.points.emplace_back();
    }
    out.points.back().push_back(i);
  }
  return out;
}

// The space round a cloud, in voxels of two spacings: which side of a surface is free (the side a
// sensor saw it from, the outside of a closed mesh).
class FreeSpace {
  static constexpr double kMostVoxels = 1 << 28;  // 32 MiB of bits

 public:
  FreeSpace(const PointCloud& cloud, double spacing) : voxel_(2 * spacing) {
    const Aabb box = boundingBox(cloud.points);
    const Eigen::Vector3d e = box.extent().cast<double>() / voxel_ + Eigen::Vector3d::Constant(2);
    if (const double voxels = e.prod(); voxels > kMostVoxels) voxel_ *= std::cbrt(voxels / kMostVoxels);  // a huge part: coarser
    lo_ = cellOf(box.min, voxel_);
    const auto hi = cellOf(box.max, voxel_);
    for (std::size_t k = 0; k < 3; ++k) dims_[k] = hi[k] - lo_[k] + 1;
    occupied_.assign(static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]), false);
    for (const auto& p : cloud.points) occupied_[at(cellOf(p, voxel_))] = true;
    reach_ = 1.5 * static_cast<double>(box.extent().norm()) + 10 * voxel_;
  }

  // Marching out from `p` along +n and −n at once (from three voxels off, clear of the surface's
  // own noise), the side that meets no surface while the other does is free: +1 for +n, −1 for −n,
  // 0 where neither tells (both meet one at once, or none within reach).
  [[nodiscard]] int side(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const {
    for (double t = 3 * voxel_; t <= reach_; t += voxel_) {
      const bool plus = occupied(p + t * n), minus = occupied(p - t * n);
      if (plus != minus) return plus ? -1 : 1;
      if (plus) return 0;
    }
    return 0;
  }

 private:
  // The voxel's bit in the cloud's box (a dense grid: the march looks up hundreds per wall cell).
  [[nodiscard]] std::size_t at(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>(((c[2] - lo_[2]) * dims_[1] + (c[1] - lo_[1])) * dims_[0] + (c[0] - lo_[0]));
  }
  [[nodiscard]] bool occupied(const Eigen::Vector3d& q) const {
    const auto c = cellOf(q.cast<float>(), voxel_);
    for (std::size_t k = 0; k < 3; ++k)
      if (c[k] < lo_[k] || c[k] >= lo_[k] + dims_[k]) return false;
    return occupied_[at(c)];
  }
  double voxel_, reach_ = 0;
  std::array<std::int64_t, 3> lo_{}, dims_{};
  std::vector<bool> occupied_;  // per voxel of the box
};

// `n` turned to the free side of the surface at `p`; where the space does not tell, away from the
// middle of the part across `up`.
Eigen::Vector3d facingFreeSide(const FreeSpace& space, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                               const Eigen::Vector3d& up, const Eigen::Vector3d& middle) {
  int side = space.side(p, n);
  if (side == 0) {
    const Eigen::Vector3d away = p - middle;
    side = (away - up * up.dot(away)).dot(n) >= 0 ? 1 : -1;
  }
  return side < 0 ? Eigen::Vector3d(-n) : n;
}

// The area of surface a cell holds: a surface crosses a column of cells along its normal's largest
// axis k once, in one cell or in a few stacked (where it lies on a cell boundary, or slants); the
// lowest cell of the column's run in the same set holds the column's a² / |n_k|. So the area does
// not depend on how densely a sensor sampled the surface, nor on where the cells' boundaries fall.
double columnArea(const Cells& cells, const std::vector<SurfaceEstimate>& est, const std::vector<int>& set, double side,
                  std::size_t c) {
  const Eigen::Vector3d n = est[c].normal.cwiseAbs();
  int k = 0;
  n.maxCoeff(&k);
  std::array<std::int64_t, 3> below = cells.at[c];
  --below[static_cast<std::size_t>(k)];
  const auto it = cells.index.find(pack(below[0], below[1], below[2]));
  if (it != cells.index.end() && set[it->second] == set[c]) {
    int kb = 0;
    est[it->second].normal.cwiseAbs().maxCoeff(&kb);
    if (kb == k) return 0;
  }
  return side * side / n[k];
}

// Level surface under other surface more than two cells up its column (a closed solid's bottom,
// a hollow panel's underside) faces down, whichever way its normal was oriented: wall 2, the
// normal turned down. Columns run along the cell axis nearest `up` (none when up is slanted).
void markUndersides(const Cells& cells, const Eigen::Vector3d& up, std::vector<char>& wall, std::vector<SurfaceEstimate>& est) {
  int k = 0;
  up.cwiseAbs().maxCoeff(&k);
  if (std::abs(up[k]) < 0.9) return;
  const std::int64_t sign = up[k] > 0 ? 1 : -1;
  const auto ku = static_cast<std::size_t>(k);
  auto column = [&](const std::array<std::int64_t, 3>& a) {
    std::array<std::int64_t, 3> col = a;
    col[ku] = 0;
    return pack(col[0], col[1], col[2]);
  };
  std::unordered_map<std::uint64_t, std::int64_t> highest;  // per column, the highest level cell (times sign)
  for (std::size_t c = 0; c < cells.at.size(); ++c) {
    if (wall[c] != 0) continue;
    const std::int64_t h = sign * cells.at[c][ku];
    auto [it, fresh] = highest.emplace(column(cells.at[c]), h);
    if (!fresh) it->second = std::max(it->second, h);
  }
  for (std::size_t c = 0; c < cells.at.size(); ++c)
    if (wall[c] == 0 && highest.at(column(cells.at[c])) > sign * cells.at[c][ku] + 2) {
      wall[c] = 2;
      est[c].normal = -up;
    }
}

// The cells up to two cells off `c` (a wall seen at a slant is sparser than the top, its cells not
// always touching), each passed to `f`.
template <class F>
void forNeighbours(const Cells& cells, std::size_t c, F f) {
  const auto& a = cells.at[c];
  for (std::int64_t dz = -2; dz <= 2; ++dz)
    for (std::int64_t dy = -2; dy <= 2; ++dy)
      for (std::int64_t dx = -2; dx <= 2; ++dx)
        if (const auto it = cells.index.find(pack(a[0] + dx, a[1] + dy, a[2] + dz)); it != cells.index.end()) f(it->second);
}

// Wall cells (wall 1) grown into regions by direction: a cell joins its neighbour's region when
// its normal lies within the group angle of the neighbour's and of the region's first cell's.
// `region`: per cell its region (-1 none); returns each region's cells.
std::vector<std::vector<std::size_t>> growWalls(const Cells& cells, const std::vector<SurfaceEstimate>& est,
                                                const std::vector<char>& wall, double cos_group, std::vector<int>& region) {
  std::vector<std::vector<std::size_t>> members;
  for (std::size_t seed = 0; seed < cells.at.size(); ++seed) {
    if (wall[seed] != 1 || region[seed] >= 0) continue;
    const Eigen::Vector3d n0 = est[seed].normal;
    const int k = static_cast<int>(members.size());
    auto& m = members.emplace_back();
    std::deque<std::size_t> open{seed};
    region[seed] = k;
    while (!open.empty()) {
      const std::size_t c = open.front();
      open.pop_front();
      m.push_back(c);
      forNeighbours(cells, c, [&](std::size_t d) {
        if (wall[d] != 1 || region[d] >= 0 || est[d].normal.dot(est[c].normal) < cos_group || est[d].normal.dot(n0) < cos_group)
          return;
        region[d] = k;
        open.push_back(d);
      });
    }
  }
  return members;
}

// A wall region too small to be planned on its own (a sliver the growing left between two others
// on a curved wall, a box's rounded corner) joins the neighbouring region it touches most, where
// their directions lie within `cos_merge` of each other; smallest first, so that slivers join the
// large regions they lie beside. `members` and `region` are updated (a merged region left empty).
template <class Area>
void mergeSlivers(const Cells& cells, const std::vector<SurfaceEstimate>& est, std::vector<int>& region,
                  std::vector<std::vector<std::size_t>>& members, Area area, double min_area, double cos_merge) {
  std::vector<double> areas(members.size(), 0);
  std::vector<Eigen::Vector3d> sums(members.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < members.size(); ++k)
    for (const std::size_t c : members[k]) areas[k] += area(c), sums[k] += est[c].normal;
  std::vector<std::size_t> order(members.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return areas[a] < areas[b]; });
  for (const std::size_t k : order) {
    if (members[k].empty() || areas[k] >= min_area) continue;
    std::map<int, std::size_t> touching;  // neighbouring region → cells of k beside it
    for (const std::size_t c : members[k])
      forNeighbours(cells, c, [&](std::size_t d) {
        if (region[d] >= 0 && region[d] != static_cast<int>(k)) ++touching[region[d]];
      });
    int into = -1;
    std::size_t most = 0;
    for (const auto& [j, n] : touching)
      if (n > most && sums[static_cast<std::size_t>(j)].normalized().dot(sums[k].normalized()) >= cos_merge) into = j, most = n;
    if (into < 0) continue;
    const auto j = static_cast<std::size_t>(into);
    for (const std::size_t c : members[k]) region[c] = into;
    members[j].insert(members[j].end(), members[k].begin(), members[k].end());
    std::sort(members[j].begin(), members[j].end());
    areas[j] += areas[k], sums[j] += sums[k], members[k].clear();
  }
}

Eigen::Vector3d centroidOf(const PointCloud& cloud) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) centroid += p.cast<double>();
  return centroid / static_cast<double>(std::max<std::size_t>(1, cloud.size()));
}

}  // namespace

RegionResult sprayRegions(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up, double spacing,
                          const RegionOptions& o) {
  o.validate();
  if (!(spacing > 0)) throw Error(ErrorKind::usage, "spray regions need the point spacing (> 0)");
  RegionResult r;
  r.normals.assign(cloud.size(), up.cast<float>());
  if (cloud.empty()) return r;
  const Cells cells = cellsOf(cloud, o.cell_spacings * spacing);
  const std::size_t nc = cells.points.size();
  std::vector<Eigen::Vector3d> centres(nc, Eigen::Vector3d::Zero());
  for (std::size_t c = 0; c < nc; ++c) {
    for (auto i : cells.points[c]) centres[c] += cloud.points[i].cast<double>();
    centres[c] /= static_cast<double>(cells.points[c].size());
  }
  NormalOptions no;
  no.k = 30;
  no.radius_factor = 2 * o.cell_spacings;
  std::vector<SurfaceEstimate> est = estimateSurface(tree, centres, up, spacing, no);
  // A wall cell faces its free side (the top faces up, as estimateSurface oriented it).
  const double cos_wall = std::cos(o.wall_angle_deg * kDeg);
  std::vector<char> wall(nc, 0);  // 1 wall, 2 facing down (an underside no gun above the belt sees)
  const FreeSpace space(cloud, spacing);
  const Eigen::Vector3d middle = centroidOf(cloud);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t c = 0; c < nc; ++c) {  // each cell on its own: the march dominates the split
    if (est[c].normal.dot(up) >= cos_wall) continue;
    wall[c] = 1;
    est[c].normal = facingFreeSide(space, centres[c], est[c].normal, up, middle);
    if (est[c].normal.dot(up) < -cos_wall) wall[c] = 2;
  }
  markUndersides(cells, up, wall, est);
  for (std::size_t c = 0; c < nc; ++c)
    for (auto i : cells.points[c]) r.normals[i] = est[c].normal.cast<float>();
  // The top: every cell that is not wall. The walls: cells grown into regions by direction.
  const double cos_group = std::cos(o.group_angle_deg * kDeg), side = o.cell_spacings * spacing;
  std::vector<int> set(nc, 0);  // which set a cell is in, for the area: 0 the top, -1 facing down, k + 1 wall k
  for (std::size_t c = 0; c < nc; ++c) set[c] = wall[c] == 2 ? -1 : wall[c] == 1 ? -2 : 0;
  auto cellArea = [&](std::size_t c) { return columnArea(cells, est, set, side, c); };
  SprayRegion top;
  for (std::size_t c = 0; c < nc; ++c)
    if (wall[c] == 2)
      r.unreachable_points += cells.points[c].size(), r.unreachable_area_mm2 += cellArea(c);
    else if (!wall[c])
      top.points.insert(top.points.end(), cells.points[c].begin(), cells.points[c].end()), top.area_mm2 += cellArea(c);
  std::vector<int> region(nc, -1);
  std::vector<std::vector<std::size_t>> members = growWalls(cells, est, wall, cos_group, region);
  mergeSlivers(
      cells, est, region, members, [&](std::size_t c) { return columnArea(cells, est, set, side, c); }, o.min_area_mm2,
      std::cos(2 * o.group_angle_deg * kDeg));
  std::vector<SprayRegion> walls;
  for (std::size_t k = 0; k < members.size(); ++k) {
    if (members[k].empty()) continue;
    for (const std::size_t c : members[k]) set[c] = static_cast<int>(walls.size()) + 1;
    SprayRegion w;
    w.kind = SprayRegion::Kind::wall;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const std::size_t c : members[k]) {
      w.points.insert(w.points.end(), cells.points[c].begin(), cells.points[c].end());
      sum += est[c].normal * static_cast<double>(cells.points[c].size());
    }
    for (const std::size_t c : members[k]) w.area_mm2 += cellArea(c);
    std::sort(w.points.begin(), w.points.end());
    // Sprayed from its side or from above, never from below the belt: a wall that leans over is
    // sprayed level.
    w.direction = sum.normalized();
    if (w.direction.dot(up) < 0) w.direction = (w.direction - up * up.dot(w.direction)).normalized();
    walls.push_back(std::move(w));
  }
  std::stable_sort(walls.begin(), walls.end(),
                   [](const SprayRegion& a, const SprayRegion& b) { return a.area_mm2 > b.area_mm2; });
  if (!top.points.empty()) {
    std::sort(top.points.begin(), top.points.end());
    top.direction = up;
    r.regions.push_back(std::move(top));
  }
  for (auto& w : walls) {
    if (w.area_mm2 >= o.min_area_mm2)
      r.regions.push_back(std::move(w));
    else
      ++r.small_wall_regions, r.small_wall_points += w.points.size(), r.small_wall_area_mm2 += w.area_mm2;
  }
  return r;
}

void faceFreeSide(const PointCloud& cloud, const Eigen::Vector3d& up, double spacing, double wall_angle_deg,
                  std::vector<Eigen::Vector3f>& normals) {
  if (normals.size() != cloud.size() || !(spacing > 0))
    throw Error(ErrorKind::usage, "faceFreeSide needs a normal per point and the point spacing (> 0)");
  const float cos_wall = static_cast<float>(std::cos(wall_angle_deg * kDeg));
  const Eigen::Vector3f upf = up.cast<float>();
  // One test per cell of six spacings: the mean of its steep points' normals, each turned to it.
  const Cells cells = cellsOf(cloud, 6 * spacing);
  const FreeSpace space(cloud, spacing);
  const Eigen::Vector3d middle = centroidOf(cloud);
  for (const auto& members : cells.points) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), at = Eigen::Vector3d::Zero();
    std::size_t steep = 0;
    for (auto i : members) {
      const Eigen::Vector3f& n = normals[i];
      if (std::abs(n.dot(upf)) >= cos_wall) continue;
      const double sign = steep == 0 || n.cast<double>().dot(sum) >= 0 ? 1 : -1;
      sum += sign * n.cast<double>(), at += cloud.points[i].cast<double>(), ++steep;
    }
    if (steep == 0 || sum.norm() < 1e-9) continue;
    const Eigen::Vector3f free =
        facingFreeSide(space, at / static_cast<double>(steep), sum.normalized(), up, middle).cast<float>();
    for (auto i : members)
      if (std::abs(normals[i].dot(upf)) < cos_wall && normals[i].dot(free) < 0) normals[i] = -normals[i];
  }
}

}  // namespace spraypath
