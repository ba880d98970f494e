#include "spraypath/mesh_sampling.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/preprocess.hpp"

namespace spraypath {

void MeshSamplingOptions::validate() const {
  if (!(spacing_mm >= 0) || !std::isfinite(spacing_mm))
    throw Error(ErrorKind::usage, fmt::format("mesh sampling spacing must be >= 0 mm (0: the vertices), got {}", spacing_mm));
  if (max_points < 1000) throw Error(ErrorKind::usage, fmt::format("mesh sampling needs max_points >= 1000, got {}", max_points));
}

namespace {
// Roberts' R2 sequence (the plastic number g: g³ = g + 1): a low-discrepancy sequence in the unit
// square, folded onto the triangle below its diagonal.
constexpr double kPlastic = 1.32471795724474602596;
constexpr double kR2a = 1 / kPlastic, kR2b = 1 / (kPlastic * kPlastic);
}  // namespace

MeshSampling sampleMesh(const std::vector<Eigen::Vector3f>& vertices, const std::vector<std::array<std::uint32_t, 3>>& faces,
                        const MeshSamplingOptions& options) {
  options.validate();
  MeshSampling r;
  std::vector<double> area(faces.size(), 0.0);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (const auto v : faces[f])
      if (v >= vertices.size())
        throw Error(ErrorKind::bad_input, fmt::format("face {} references vertex {} of {}", f, v, vertices.size()));
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>(), b = vertices[faces[f][1]].cast<double>(),
                          c = vertices[faces[f][2]].cast<double>();
    const double s = 0.5 * (b - a).cross(c - a).norm();
    if (std::isfinite(s) && s > 0)
      area[f] = s, r.area_mm2 += s;
    else
      ++r.degenerate_faces;
  }
  r.faces = faces.size() - r.degenerate_faces;
  if (!(r.area_mm2 > 0))
    throw Error(ErrorKind::bad_input, fmt::format("the mesh's {} faces have no area: nothing to sample", faces.size()));
  r.spacing_mm = std::max(options.spacing_mm, std::sqrt(r.area_mm2 / static_cast<double>(options.max_points)));
  // Four samples per cell of the spacing, then one per occupied voxel: a near-regular set like a
  // voxel-filtered scan (independent sequences per face leave gaps that boundary detection reads
  // as rims).
  const double per_sample = r.spacing_mm * r.spacing_mm / 4;
  r.cloud.points.reserve(static_cast<std::size_t>(r.area_mm2 / per_sample) + 1);
  double carry = 0;  // the fraction of a sample not yet given (error diffusion keeps the total exact)
  std::uint64_t n = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (area[f] == 0) continue;
    const double want = area[f] / per_sample + carry;
    const auto count = static_cast<std::uint64_t>(std::floor(want));
    carry = want - static_cast<double>(count);
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>(), ab = vertices[faces[f][1]].cast<double>() - a,
                          ac = vertices[faces[f][2]].cast<double>() - a;
    for (std::uint64_t k = 0; k < count; ++k, ++n) {
      double u = std::fmod(0.5 + kR2a * static_cast<double>(n), 1.0), v = std::fmod(0.5 + kR2b * static_cast<double>(n), 1.0);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      r.cloud.points.push_back((a + u * ab + v * ac).cast<float>());
    }
  }
  r.cloud = voxelDownsample(r.cloud, r.spacing_mm).cloud;
  return r;
}

}  // namespace spraypath
