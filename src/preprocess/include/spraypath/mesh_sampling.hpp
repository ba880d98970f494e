#pragma once
/// \file mesh_sampling.hpp
/// Mesh sampling: a mesh input (PLY/STL/OBJ with faces) is a surface, not its vertices. A sparse
/// reconstruction (a few thousand vertices, triangles of 8-10 mm) planned on its vertices smears
/// normals and sinks surface points; sampled on its faces by area it plans like a dense scan.

#include <array>
#include <cstdint>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath {

struct MeshSamplingOptions {
  /// Wanted distance between samples, mm, >= 0 (0: plan the vertices as they are). 2 mm keeps
  /// every neighbourhood of the planner (slice band, normals, rims) well inside a footprint.
  double spacing_mm = 2.0;
  /// At most about this many samples, >= 1000: a larger mesh is sampled more coarsely (reported).
  std::size_t max_points = 500'000;
  void validate() const;  ///< throws Error(usage)
};

struct MeshSampling {
  PointCloud cloud;                  ///< the samples, mm (sensor_origin is the caller's to carry)
  double spacing_mm = 0;             ///< the spacing used (the wanted one, or coarser for max_points)
  double area_mm2 = 0;               ///< the mesh's surface area
  std::size_t faces = 0;             ///< faces sampled
  std::size_t degenerate_faces = 0;  ///< faces of zero area or with non-finite corners, skipped
};

/// Samples the faces of a triangle mesh by area: each face gets 4 × area / spacing² samples (the
/// fractions carried on to the next face), placed by a low-discrepancy sequence (Roberts' R2)
/// folded onto the triangle; then one point per occupied voxel of the spacing, at the centroid
/// of its samples (voxelDownsample): within the curvature's sagitta of the faces, deterministic.
/// Faces index into `vertices` (a triangle soup works as well as a welded mesh). O(samples).
/// Throws Error(bad_input) when no face has an area, Error(usage) for bad options.
[[nodiscard]] MeshSampling sampleMesh(const std::vector<Eigen::Vector3f>& vertices,
                                      const std::vector<std::array<std::uint32_t, 3>>& faces,
                                      const MeshSamplingOptions& options = {});

}  // namespace spraypath
