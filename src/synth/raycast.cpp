#include "raycast.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "spraypath/error.hpp"

namespace spraypath::detail {

namespace {
constexpr std::uint32_t kLeaf = 6;  // faces in a leaf at most
}  // namespace

RayCaster::RayCaster(const Mesh& mesh) {
  if (mesh.faces.empty()) throw Error(ErrorKind::bad_input, "the mesh has no faces to cast rays at");
  const std::size_t n = mesh.faces.size();
  a_.reserve(n), e1_.reserve(n), e2_.reserve(n), centre_.reserve(n);
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices.at(f[0]).cast<double>(), b = mesh.vertices.at(f[1]).cast<double>(),
                          c = mesh.vertices.at(f[2]).cast<double>();
    a_.push_back(a), e1_.push_back(b - a), e2_.push_back(c - a), centre_.push_back((a + b + c) / 3);
  }
  order_.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) order_[i] = i;
  nodes_.reserve(2 * n / kLeaf + 2);
  build(0, static_cast<std::uint32_t>(n));
}

// The node over order_[first, first + count): a leaf, or split at the median of the face centres
// along the longest axis of their bounds.
std::uint32_t RayCaster::build(std::uint32_t first, std::uint32_t count) {
  const auto id = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (std::uint32_t k = first; k < first + count; ++k) {
    const std::uint32_t f = order_[k];
    box.extend(a_[f]), box.extend(a_[f] + e1_[f]), box.extend(a_[f] + e2_[f]);
    centres.extend(centre_[f]);
  }
  nodes_[id].box = box;
  if (count <= kLeaf) {
    nodes_[id].first = first, nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  centres.sizes().maxCoeff(&axis);
  const auto mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](std::uint32_t x, std::uint32_t y) { return centre_[x][axis] < centre_[y][axis]; });
  const std::uint32_t left = build(first, mid - first);
  const std::uint32_t right = build(mid, first + count - mid);
  nodes_[id].left = left, nodes_[id].right = right;
  return id;
}

namespace {

// Where the ray enters the box, or +inf when it misses it within [0, t_max].
double entry(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& o, const Eigen::Vector3d& inv, double t_max) {
  double lo = 0, hi = t_max;
  for (int k = 0; k < 3; ++k) {
    double t0 = (box.min()[k] - o[k]) * inv[k], t1 = (box.max()[k] - o[k]) * inv[k];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0), hi = std::min(hi, t1);
    if (lo > hi) return std::numeric_limits<double>::infinity();
  }
  return lo;
}

}  // namespace

std::optional<RayCaster::Hit> RayCaster::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) const {
  const Eigen::Vector3d inv(1 / d.x(), 1 / d.y(), 1 / d.z());  // ±inf for an axis-parallel ray: the slab test holds
  double best = t_max;
  std::optional<std::uint32_t> hit;
  std::array<std::uint32_t, 64> stack{};
  std::size_t top = 0;
  if (entry(nodes_[0].box, o, inv, best) <= best) stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.count > 0) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {  // Möller–Trumbore
        const std::uint32_t f = order_[k];
        const Eigen::Vector3d p = d.cross(e2_[f]);
        const double det = e1_[f].dot(p);
        if (std::abs(det) < 1e-12) continue;
        const Eigen::Vector3d s = o - a_[f];
        const double u = s.dot(p) / det;
        if (u < 0 || u > 1) continue;
        const Eigen::Vector3d q = s.cross(e1_[f]);
        const double v = d.dot(q) / det;
        if (v < 0 || u + v > 1) continue;
        const double t = e2_[f].dot(q) / det;
        if (t > 1e-9 && t < best) best = t, hit = f;
      }
      continue;
    }
    const double tl = entry(nodes_[node.left].box, o, inv, best), tr = entry(nodes_[node.right].box, o, inv, best);
    const bool left_first = tl <= tr;  // the nearer child is searched first (pushed last)
    const std::uint32_t near = left_first ? node.left : node.right, far = left_first ? node.right : node.left;
    const double t_near = std::min(tl, tr), t_far = std::max(tl, tr);
    if (t_far <= best && top < stack.size()) stack[top++] = far;
    if (t_near <= best && top < stack.size()) stack[top++] = near;
  }
  if (!hit) return std::nullopt;
  Eigen::Vector3d n = e1_[*hit].cross(e2_[*hit]).normalized();
  if (n.dot(d) > 0) n = -n;
  return Hit{best, n};
}

}  // namespace spraypath::detail
