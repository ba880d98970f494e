#include "spraypath/heatmap.hpp"

#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "spraypath/error.hpp"

namespace spraypath {

std::uint32_t RgbImage::at(int x, int y) const {
  const auto i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  return (std::uint32_t{rgb[i]} << 16) | (std::uint32_t{rgb[i + 1]} << 8) | rgb[i + 2];
}

void HeatmapOptions::validate() const {
  if (max_pixels < 64 || max_pixels > 8000)
    throw Error(ErrorKind::usage, fmt::format("heat map size must be in [64, 8000] pixels, got {}", max_pixels));
  if (min_pixels < 0 || min_pixels > max_pixels)
    throw Error(ErrorKind::usage, fmt::format("heat map least size must be in [0, {}] pixels, got {}", max_pixels, min_pixels));
  if (!std::isfinite(min_um) || !std::isfinite(max_um) || !std::isfinite(reference_um) || reference_um < 0)
    throw Error(ErrorKind::usage, "heat map range and reference must be finite (reference >= 0)");
  if (max_um != 0 && !(max_um > min_um))
    throw Error(ErrorKind::usage, fmt::format("heat map range is empty: max {} <= min {} µm", max_um, min_um));
}

std::uint32_t heatColour(double t, double lo, double hi) {
  static constexpr std::array<std::array<double, 4>, 6> stops{{{0.0, 20, 20, 120},
                                                               {0.2, 20, 90, 220},
                                                               {0.4, 30, 210, 220},
                                                               {0.6, 120, 220, 60},
                                                               {0.8, 250, 210, 30},
                                                               {1.0, 170, 20, 20}}};
  double u = hi > lo ? (t - lo) / (hi - lo) : 0;
  u = std::clamp(u, 0.0, 1.0);
  std::size_t k = 1;
  while (k + 1 < stops.size() && stops[k][0] < u) ++k;
  const auto& a = stops[k - 1];
  const auto& b = stops[k];
  const double f = (u - a[0]) / (b[0] - a[0]);
  auto ch = [&](int c) { return static_cast<std::uint32_t>(std::lround(a[c] + f * (b[c] - a[c]))); };
  return (ch(1) << 16) | (ch(2) << 8) | ch(3);
}

namespace {

constexpr std::uint32_t kBackground = 0x282828, kSurface = 0xffffff, kEdge = 0xff30ff, kOff = 0x909090, kText = 0xf0f0f0;

// 5 × 7 glyphs, one byte per row (low 5 bits, most significant bit on the left).
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};
constexpr std::array<Glyph, 14> kFont{{{'0', {14, 17, 19, 21, 25, 17, 14}},
                                       {'1', {4, 12, 4, 4, 4, 4, 14}},
                                       {'2', {14, 17, 1, 2, 4, 8, 31}},
                                       {'3', {31, 2, 4, 2, 1, 17, 14}},
                                       {'4', {2, 6, 10, 18, 31, 2, 2}},
                                       {'5', {31, 16, 30, 1, 1, 17, 14}},
                                       {'6', {6, 8, 16, 30, 17, 17, 14}},
                                       {'7', {31, 1, 2, 4, 8, 8, 8}},
                                       {'8', {14, 17, 17, 14, 17, 17, 14}},
                                       {'9', {14, 17, 17, 15, 1, 2, 12}},
                                       {'.', {0, 0, 0, 0, 0, 12, 12}},
                                       {'-', {0, 0, 0, 31, 0, 0, 0}},
                                       {'u', {0, 0, 17, 17, 17, 19, 13}},
                                       {'m', {0, 0, 26, 21, 21, 17, 17}}}};

class Canvas {
 public:
  Canvas(int w, int h) {
    img_.width = w, img_.height = h;
    img_.rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
    fill(0, 0, w, h, kBackground);
  }
  void set(int x, int y, std::uint32_t c) {
    if (x < 0 || y < 0 || x >= img_.width || y >= img_.height) return;
    const auto i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(img_.width) + static_cast<std::size_t>(x)) * 3;
    img_.rgb[i] = static_cast<std::uint8_t>(c >> 16), img_.rgb[i + 1] = static_cast<std::uint8_t>(c >> 8),
    img_.rgb[i + 2] = static_cast<std::uint8_t>(c);
  }
  void fill(int x0, int y0, int w, int h, std::uint32_t c) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) set(x, y, c);
  }
  // A line two pixels wide; dashed lines skip every other 4 pixels of `run`, the length drawn so far.
  void line(double x0, double y0, double x1, double y1, std::uint32_t c, bool dashed, double& run) {
    const double len = std::hypot(x1 - x0, y1 - y0);
    const int n = std::max(1, static_cast<int>(std::ceil(len)));
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / n;
      if (dashed && static_cast<long>((run + t * len) / 4) % 2) continue;
      const int x = static_cast<int>(std::floor(x0 + t * (x1 - x0))), y = static_cast<int>(std::floor(y0 + t * (y1 - y0)));
      set(x, y, c), set(x + 1, y, c), set(x, y + 1, c), set(x + 1, y + 1, c);
    }
    run += len;
  }
  // Text at scale 2 (10 × 14 pixels a glyph, 12 apart).
  void text(int x, int y, std::string_view s, std::uint32_t c) {
    for (char ch : s) {
      for (const Glyph& g : kFont)
        if (g.c == ch)
          for (int r = 0; r < 7; ++r)
            for (int b = 0; b < 5; ++b)
              if (g.rows[static_cast<std::size_t>(r)] & (16 >> b)) fill(x + 2 * b, y + 2 * r, 2, 2, c);
      x += 12;
    }
  }
  RgbImage take() { return std::move(img_); }

 private:
  RgbImage img_;
};

}  // namespace

RgbImage renderHeatmap(const PointCloud& cloud, const std::vector<float>& t, const ToolPath& path, const HeatmapOptions& o) {
  o.validate();
  if (cloud.empty()) throw Error(ErrorKind::usage, "a heat map needs a non-empty cloud");
  if (t.size() != cloud.size())
    throw Error(ErrorKind::usage,
                fmt::format("a heat map needs one thickness per point ({} values for {} points)", t.size(), cloud.size()));
  // The map spans the part and, when it is drawn, the whole path (margins and outward edge passes).
  const Aabb part = boundingBox(cloud.points);
  Aabb box = part;
  if (o.draw_path)
    for (const Pass& p : path.passes)
      for (const Waypoint& wp : p.waypoints) {
        const Eigen::Vector3f q = wp.surface_point.cast<float>();
        box.min = box.min.cwiseMin(q), box.max = box.max.cwiseMax(q);
      }
  const double ex = std::max(1e-6, static_cast<double>(box.max.x() - box.min.x()));
  const double ey = std::max(1e-6, static_cast<double>(box.max.y() - box.min.y()));
  const double spacing = std::sqrt(std::max(1e-6, static_cast<double>(part.extent().x())) *
                                   std::max(1e-6, static_cast<double>(part.extent().y())) / static_cast<double>(cloud.size()));
  const double px = std::max(std::max(ex, ey) / o.max_pixels, spacing);
  const int w = static_cast<int>(std::ceil(ex / px)) + 1, h = static_cast<int>(std::ceil(ey / px)) + 1;

  double mean = 0;
  for (float v : t) mean += v;
  mean /= static_cast<double>(t.size());
  const double ref = o.reference_um > 0 ? o.reference_um : mean;
  const double lo = o.min_um, hi = o.max_um != 0 ? o.max_um : std::max(lo + 1e-9, 1.5 * ref);

  // Mean thickness per pixel; empty pixels next to at least three filled ones take their mean (no holes).
  std::vector<double> sum(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  std::vector<std::uint32_t> cnt(sum.size(), 0);
  auto cell = [&](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  auto col = [&](double x) { return (x - box.min.x()) / px; };
  auto row = [&](double y) { return (box.max.y() - y) / px; };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int x = std::clamp(static_cast<int>(col(cloud.points[i].x())), 0, w - 1);
    const int y = std::clamp(static_cast<int>(row(cloud.points[i].y())), 0, h - 1);
    sum[cell(x, y)] += t[i], ++cnt[cell(x, y)];
  }
  std::vector<double> value(sum.size(), -1);
  for (std::size_t c = 0; c < sum.size(); ++c)
    if (cnt[c]) value[c] = sum[c] / cnt[c];
  std::vector<double> filled = value;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (value[cell(x, y)] >= 0) continue;
      double s = 0;
      int k = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h || value[cell(xx, yy)] < 0) continue;
          s += value[cell(xx, yy)], ++k;
        }
      if (k >= 3) filled[cell(x, y)] = s / k;
    }

  // Shown k screen pixels per map pixel, so that a sparse scan's map is still large enough to read.
  const int longer = std::max(w, h), k = std::max(1, std::min((o.min_pixels + longer - 1) / longer, o.max_pixels / longer));
  const int sw = w * k, sh = h * k;
  const int pad = 16, bar_w = 22, bar_h = std::max(sh, 160), label_w = 110;
  const int canvas_h = pad + 24 + std::max(sh, bar_h) + pad;
  Canvas cv(pad + sw + 24 + bar_w + label_w, canvas_h);
  const int top = pad + 24;
  for (int y = 0; y < sh; ++y)
    for (int x = 0; x < sw; ++x)
      if (filled[cell(x / k, y / k)] >= 0) cv.set(pad + x, top + y, heatColour(filled[cell(x / k, y / k)], lo, hi));
  auto scol = [&](double x) { return k * col(x); };
  auto srow = [&](double y) { return k * row(y); };

  if (o.draw_path)
    for (const Pass& p : path.passes) {
      double run = 0;
      for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
        const Waypoint& a = p.waypoints[i];
        const Waypoint& b = p.waypoints[i + 1];
        const std::uint32_t c = !a.spray ? kOff : p.kind == PassKind::edge ? kEdge : kSurface;
        cv.line(pad + scol(a.surface_point.x()), top + srow(a.surface_point.y()), pad + scol(b.surface_point.x()),
                top + srow(b.surface_point.y()), c, !a.spray, run);
      }
    }

  // Colour bar (hi at the top) with ticks at both ends, the reference and half of it.
  const int bx = pad + sw + 24;
  for (int y = 0; y < bar_h; ++y) cv.fill(bx, top + y, bar_w, 1, heatColour(hi - (hi - lo) * (y + 0.5) / bar_h, lo, hi));
  cv.text(bx, pad, "um", kText);
  for (double v : {lo, 0.5 * ref, ref, hi}) {
    if (v < lo || v > hi) continue;
    const int y = top + static_cast<int>(std::lround((hi - v) / (hi - lo) * (bar_h - 1)));
    cv.fill(bx + bar_w, y, 6, 2, kText);
    cv.text(bx + bar_w + 10, std::clamp(y - 7, 0, canvas_h - 14), fmt::format("{:.1f}", v), kText);
  }
  return cv.take();
}

std::vector<std::uint8_t> encodePng(const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3)
    throw Error(ErrorKind::usage, "encodePng: the image has no pixels or the wrong number of bytes");
  png_image p{};
  p.version = PNG_IMAGE_VERSION;
  p.width = static_cast<png_uint_32>(img.width);
  p.height = static_cast<png_uint_32>(img.height);
  p.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&p, nullptr, &size, 0, img.rgb.data(), 0, nullptr))
    throw Error(ErrorKind::output, fmt::format("PNG encoding failed: {}", p.message));
  std::vector<std::uint8_t> out(size);
  if (!png_image_write_to_memory(&p, out.data(), &size, 0, img.rgb.data(), 0, nullptr))
    throw Error(ErrorKind::output, fmt::format("PNG encoding failed: {}", p.message));
  out.resize(size);
  return out;
}

RgbImage decodePng(const std::vector<std::uint8_t>& bytes, std::string_view name) {
  png_image p{};
  p.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&p, bytes.data(), bytes.size()))
    throw Error(ErrorKind::bad_input, fmt::format("{}: not a PNG image ({})", name, p.message));
  p.format = PNG_FORMAT_RGB;
  RgbImage img;
  img.width = static_cast<int>(p.width), img.height = static_cast<int>(p.height);
  img.rgb.resize(PNG_IMAGE_SIZE(p));
  if (!png_image_finish_read(&p, nullptr, img.rgb.data(), 0, nullptr)) {
    png_image_free(&p);
    throw Error(ErrorKind::bad_input, fmt::format("{}: damaged PNG image ({})", name, p.message));
  }
  return img;
}

}  // namespace spraypath
