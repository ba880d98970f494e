// The top-view heat map: geometry of the picture, colours from the thickness, the colour bar, the
// path drawn over it, and a PNG that libpng reads back unchanged.
#include <gtest/gtest.h>

#include "support/raster_truth.hpp"
#include "spraypath/error.hpp"
#include "spraypath/heatmap.hpp"

namespace sp = spraypath;

namespace {
int red(std::uint32_t c) { return static_cast<int>(c >> 16); }
int blue(std::uint32_t c) { return static_cast<int>(c & 0xff); }
}  // namespace

TEST(Heatmap, ColoursFollowTheThickness) {
  // A 300 × 100 mm plate at 1 mm whose thickness rises from 0 at x = 0 to 30 µm at x = 300.
  const sp::PointCloud c = raster_truth::planeGrid(0, 300, 0, 100, 1);
  std::vector<float> t;
  for (const auto& p : c.points) t.push_back(p.x() / 10);
  sp::HeatmapOptions o;
  o.max_um = 30;
  o.reference_um = 20;
  o.draw_path = false;
  o.min_pixels = 0;
  const sp::RgbImage img = sp::renderHeatmap(c, t, sp::ToolPath{}, o);
  // One pixel a millimetre: 301 × 101 map, 16 px padding, 24 px title band.
  ASSERT_GE(img.width, 301 + 16);
  const int y = 16 + 24 + 50;
  // Each column shows the thickness at its x (pixels are ~0.99 mm: the mean spacing), ±2 % of the bar.
  auto close = [](std::uint32_t a, std::uint32_t b) {
    for (int shift : {0, 8, 16})
      if (std::abs(static_cast<int>((a >> shift) & 0xff) - static_cast<int>((b >> shift) & 0xff)) > 12) return false;
    return true;
  };
  for (int k = 5; k < 295; k += 10) EXPECT_TRUE(close(img.at(16 + k, y), sp::heatColour(k / 10.0, 0, 30))) << k;
  EXPECT_GT(blue(img.at(16 + 10, y)), red(img.at(16 + 10, y)));    // thin: blue
  EXPECT_GT(red(img.at(16 + 290, y)), blue(img.at(16 + 290, y)));  // thick: red
  EXPECT_EQ(img.at(4, 4), 0x282828u);                              // background
  // The colour bar runs from the top colour to the bottom colour.
  const int bx = 16 + 301 + 24 + 5;
  EXPECT_EQ(img.at(bx, 16 + 24), sp::heatColour(30 - 30 * 0.5 / 160, 0, 30));
  EXPECT_EQ(img.at(bx, 16 + 24 + 159), sp::heatColour(30 * 0.5 / 160, 0, 30));
}

TEST(Heatmap, PathIsDrawnOverTheMap) {
  const sp::PointCloud c = raster_truth::planeGrid(0, 300, 0, 200, 1);
  const std::vector<float> t(c.size(), 10.f);
  sp::ToolPath path;
  path.passes.push_back(raster_truth::straightPass(0, 300, 100, 110));
  sp::Pass edge = raster_truth::straightPass(0, 300, 150, 110);
  edge.kind = sp::PassKind::edge;
  path.passes.push_back(edge);
  sp::Pass off = raster_truth::straightPass(0, 300, 50, 110);
  for (auto& w : off.waypoints) w.spray = false;
  path.passes.push_back(off);
  sp::HeatmapOptions o;
  o.min_pixels = 0;
  const sp::RgbImage img = sp::renderHeatmap(c, t, path, o);
  const int row100 = 16 + 24 + 100, row150 = 16 + 24 + 50, row50 = 16 + 24 + 150;
  int white = 0, magenta = 0, grey = 0;
  for (int x = 16; x < 16 + 300; ++x) {
    white += img.at(x, row100) == 0xffffffu;
    magenta += img.at(x, row150) == 0xff30ffu;
    grey += img.at(x, row50) == 0x909090u;
  }
  EXPECT_GT(white, 290);
  EXPECT_GT(magenta, 290);
  EXPECT_GT(grey, 100);  // dashed
  EXPECT_LT(grey, 200);
}

TEST(Heatmap, ASparseScanIsShownLargeEnoughToRead) {
  // A 600 × 500 mm door scanned every 2.5 mm: 241 map pixels across at the scan's spacing, shown
  // enlarged 4× (at least 800 px, at most 1200), the path drawn where it lies on the enlarged map.
  const sp::PointCloud c = raster_truth::planeGrid(0, 600, 0, 500, 2.5);
  const std::vector<float> t(c.size(), 10.f);
  sp::ToolPath path;
  path.passes.push_back(raster_truth::straightPass(0, 600, 250, 110));
  const sp::RgbImage img = sp::renderHeatmap(c, t, path);
  const int map_w = img.width - 16 - 24 - 22 - 110;
  EXPECT_GE(map_w, 800);
  EXPECT_LE(map_w, 1200);
  int white = 0;
  const int mid = 16 + 24 + (img.height - 16 - 24 - 16) / 2;
  for (int y = mid - 4; y <= mid + 4; ++y) white += img.at(16 + map_w / 2, y) == 0xffffffu;
  EXPECT_GE(white, 1) << "the pass at y = 250 mm is drawn across the middle of the map";
  EXPECT_EQ(img.at(16 + 10, mid - 100), sp::heatColour(10, 0, 15));  // the map itself, filled
  // An edge pass 60 mm outside the part is on the map (grown to hold it), not over the colour bar.
  sp::Pass edge = raster_truth::straightPass(-60, 660, -60, 110);
  edge.kind = sp::PassKind::edge;
  path.passes.push_back(edge);
  const sp::RgbImage with_edge = sp::renderHeatmap(c, t, path);
  const int bar_x = with_edge.width - 110 - 22;
  int on_map = 0, on_bar = 0;
  for (int y = 0; y < with_edge.height; ++y)
    for (int x = 0; x < with_edge.width; ++x)
      if (with_edge.at(x, y) == 0xff30ffu) ++(x < bar_x - 24 ? on_map : on_bar);
  EXPECT_GE(on_map, 800);
  EXPECT_EQ(on_bar, 0);
  sp::HeatmapOptions o;
  o.min_pixels = 1300;
  EXPECT_THROW((void)sp::renderHeatmap(c, t, path, o), sp::Error);  // more than max_pixels
}

TEST(Heatmap, PngRoundTrip) {
  const sp::PointCloud c = raster_truth::planeGrid(0, 120, 0, 80, 2);
  std::vector<float> t;
  for (const auto& p : c.points) t.push_back(p.y());
  const sp::RgbImage img = sp::renderHeatmap(c, t, sp::ToolPath{});
  const std::vector<std::uint8_t> png = sp::encodePng(img);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  const sp::RgbImage back = sp::decodePng(png);
  EXPECT_EQ(back.width, img.width);
  EXPECT_EQ(back.height, img.height);
  EXPECT_EQ(back.rgb, img.rgb);
  EXPECT_THROW((void)sp::decodePng({1, 2, 3}), sp::Error);
}

TEST(Heatmap, Errors) {
  const sp::PointCloud c = raster_truth::planeGrid(0, 10, 0, 10, 1);
  EXPECT_THROW((void)sp::renderHeatmap(c, {1.f}, sp::ToolPath{}), sp::Error);
  EXPECT_THROW((void)sp::renderHeatmap(sp::PointCloud{}, {}, sp::ToolPath{}), sp::Error);
  sp::HeatmapOptions o;
  o.max_um = -1;
  EXPECT_THROW((void)sp::renderHeatmap(c, std::vector<float>(c.size(), 1.f), sp::ToolPath{}, o), sp::Error);
}
