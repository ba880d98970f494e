#pragma once
/// \file heatmap.hpp
/// A top-view picture of the simulated film (base x to the right, base y up): each pixel the mean
/// thickness of the points below it, a colour bar with the range in µm and the reference marked,
/// the tool path drawn over it. Encoded as PNG with libpng.

#include <cstdint>
#include <string_view>
#include <vector>

#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// An 8-bit RGB picture, rows top to bottom.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< width × height × 3 bytes
  /// The pixel at (x, y) as 0xRRGGBB.
  [[nodiscard]] std::uint32_t at(int x, int y) const;
};

/// Options of the heat map.
struct HeatmapOptions {
  int max_pixels = 1200;  ///< the map's longer side at most this many pixels, [64, 8000]
  /// A coarser map (pixels of the scan's spacing) is shown enlarged by a whole factor until its
  /// longer side has at least this many screen pixels, [0, max_pixels] (a 600 mm door at 2 mm: 936 px).
  int min_pixels = 800;
  double min_um = 0;        ///< thickness at the bottom of the colour bar, µm
  double max_um = 0;        ///< thickness at the top, µm (0: 1.5 × the reference)
  double reference_um = 0;  ///< marked on the bar (the target; 0: the area-free mean of the values)
  bool draw_path = true;    ///< draw the passes over the map
  void validate() const;    ///< throws Error(usage)
};

/// The colour of thickness `t` on a bar from `lo` to `hi` (0xRRGGBB): dark blue through cyan,
/// green and yellow to dark red; values outside are clamped.
[[nodiscard]] std::uint32_t heatColour(double t, double lo, double hi);

/// Renders the map of `thickness_um` (one per point of `cloud`) with the colour bar and, when
/// asked, `path` (surface passes white, edge passes magenta, gun-off moves grey). Pixel size:
/// the larger of (longer side / max_pixels) and the mean point spacing, so the scan leaves no holes;
/// then enlarged by a whole factor to at least min_pixels.
/// Throws Error(usage) when the sizes disagree or the cloud is empty. O(n + pixels).
[[nodiscard]] RgbImage renderHeatmap(const PointCloud& cloud, const std::vector<float>& thickness_um, const ToolPath& path,
                                     const HeatmapOptions& options = {});

/// PNG file bytes of `image` (libpng). Throws Error(output) when libpng fails.
[[nodiscard]] std::vector<std::uint8_t> encodePng(const RgbImage& image);

/// Decodes PNG bytes to RGB (libpng; used by tests and reports). Throws Error(bad_input) naming `name`.
[[nodiscard]] RgbImage decodePng(const std::vector<std::uint8_t>& bytes, std::string_view name = "PNG data");

}  // namespace spraypath
