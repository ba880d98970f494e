#include "spraypath/report.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/heatmap.hpp"
#include "spraypath/preprocess.hpp"

namespace spraypath {

namespace detail {
std::string_view reportPage();
std::string_view threeJs();
std::string_view threeVersion();
}  // namespace detail

std::string_view bundledThreeJs() { return detail::threeJs(); }

void ReportOptions::validate() const {
  if (max_points < 1000 || max_points > 5000000)
    throw Error(ErrorKind::usage, fmt::format("report point budget must be in [1000, 5000000], got {}", max_points));
  if (!(clearance_mm >= 0) || !std::isfinite(clearance_mm))
    throw Error(ErrorKind::usage, fmt::format("report clearance must be >= 0 mm, got {}", clearance_mm));
}

namespace {

using json = nlohmann::json;

std::string base64(const void* data, std::size_t n) {
  static constexpr char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v =
        (std::uint32_t{b[i]} << 16) | (i + 1 < n ? std::uint32_t{b[i + 1]} << 8 : 0u) | (i + 2 < n ? b[i + 2] : 0u);
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < n ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < n ? abc[v & 63] : '=';
  }
  return out;
}

void replaceOnce(std::string& s, std::string_view key, std::string_view value) {
  const auto at = s.find(key);
  if (at == std::string::npos) throw Error(ErrorKind::output, fmt::format("report template has no {}", key));
  s.replace(at, key.size(), value);
}

std::string escapeHtml(std::string_view t) {
  std::string out;
  for (char c : t) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string reportHtml(const PointCloud& cloud, const std::vector<float>& thickness, const ToolPath& path,
                       const ReportTables& tables, const ReportOptions& o) {
  o.validate();
  if (cloud.empty()) throw Error(ErrorKind::usage, "a report needs a non-empty cloud");
  if (!thickness.empty() && thickness.size() != cloud.size())
    throw Error(ErrorKind::usage,
                fmt::format("a report needs one thickness per point ({} for {} points)", thickness.size(), cloud.size()));
  // Decimate by a voxel grid until the budget holds; each kept point carries its voxel's first point's thickness.
  const Aabb box = boundingBox(cloud.points);
  const Eigen::Vector3f ext = box.max - box.min;
  const Eigen::Vector3d centre = ((box.min + box.max) / 2).cast<double>();
  std::vector<Eigen::Vector3f> pts = cloud.points;
  std::vector<std::uint32_t> source(cloud.size());
  for (std::size_t i = 0; i < source.size(); ++i) source[i] = static_cast<std::uint32_t>(i);
  double voxel = std::sqrt(std::max(1e-6, static_cast<double>(ext.x()) * ext.y()) / static_cast<double>(o.max_points));
  for (int round = 0; pts.size() > o.max_points && round < 12; ++round, voxel *= 1.25) {
    const VoxelResult v = voxelDownsample(cloud, voxel);
    pts = v.cloud.points;
    source = v.source;
  }
  std::vector<float> xyz;
  xyz.reserve(pts.size() * 3);
  for (const auto& p : pts)
    for (int k = 0; k < 3; ++k) xyz.push_back(static_cast<float>(p[k] - centre[k]));
  // Colours: film thickness on the heat-map scale, else grey by height.
  std::vector<std::uint8_t> rgb;
  rgb.reserve(pts.size() * 3);
  json film = nullptr;
  json coating = tables.coating_json.empty() ? json(nullptr) : json::parse(tables.coating_json);
  if (!thickness.empty()) {
    double ref = 0;
    if (coating.is_object() && coating.contains("surface")) ref = coating["surface"].value("reference_um", 0.0);
    if (!(ref > 0)) {
      for (float t : thickness) ref += t;
      ref /= static_cast<double>(thickness.size());
    }
    const double hi = std::max(1e-9, 1.5 * ref);
    for (auto s : source) {
      const std::uint32_t c = heatColour(thickness[s], 0, hi);
      rgb.push_back(static_cast<std::uint8_t>(c >> 16)), rgb.push_back(static_cast<std::uint8_t>(c >> 8)),
          rgb.push_back(static_cast<std::uint8_t>(c));
    }
    json stops = json::array();
    for (int k = 0; k <= 10; ++k) stops.push_back({k / 10.0, fmt::format("#{:06x}", heatColour(k / 10.0, 0, 1))});
    film = {{"lo", 0.0}, {"hi", hi}, {"reference", ref}, {"stops", std::move(stops)}};
  } else {
    for (const auto& p : pts) {
      const double u = ext.z() > 0 ? (p.z() - box.min.z()) / ext.z() : 0.5;
      const auto g = static_cast<std::uint8_t>(110 + 110 * u);
      rgb.push_back(g), rgb.push_back(g), rgb.push_back(g);
    }
  }
  // Passes (gun positions, spray flags, directions) and the moves between them.
  json passes = json::array();
  double standoff = 0;
  std::size_t count = 0;
  for (const Pass& p : path.passes) {
    json pos = json::array(), dir = json::array(), spray = json::array();
    for (const Waypoint& w : p.waypoints) {
      const Eigen::Vector3d q = w.position - centre, d = w.sprayDirection();
      for (int k = 0; k < 3; ++k) pos.push_back(std::round(q[k] * 1000) / 1000), dir.push_back(std::round(d[k] * 10000) / 10000);
      spray.push_back(w.spray);
      standoff += (w.surface_point - w.position).norm(), ++count;
    }
    passes.push_back({{"kind", p.kind == PassKind::edge ? "edge"
                               : p.region > 0           ? "wall"
                                                        : "surface"},
                      {"positions", std::move(pos)},
                      {"directions", std::move(dir)},
                      {"spray", std::move(spray)}});
  }
  json travel = json::array();
  if (count) {
    ExportOptions eo;
    eo.clearance_mm = o.clearance_mm;
    const std::vector<Motion> m = motionList(path, 300, eo);  // only the poses are drawn: any speed will do
    for (std::size_t k = 1; k < m.size(); ++k) {
      if (m[k].role == Motion::Role::path && m[k - 1].role == Motion::Role::path) continue;
      for (const auto* t : {&m[k - 1], &m[k]})
        for (int c = 0; c < 3; ++c) travel.push_back(std::round((t->pose.translation()[c] - centre[c]) * 1000) / 1000);
    }
  }
  json stages = json::array();
  for (const auto& s : path.stages) stages.push_back({{"name", s.name()}, {"ms", s.ms}, {"in", s.in}, {"out", s.out}});
  const double radius = std::max(1.0, 0.5 * static_cast<double>(ext.norm()));
  json data = {{"title", o.title},
               {"source", tables.source},
               {"points", base64(xyz.data(), xyz.size() * sizeof(float))},
               {"colors", base64(rgb.data(), rgb.size())},
               {"point_count", pts.size()},
               {"point_size", std::max(0.5, 1.5 * voxel)},
               {"radius", radius},
               {"gun_arrow", count ? 0.5 * standoff / static_cast<double>(count) : 50.0},
               {"passes", std::move(passes)},
               {"travel", std::move(travel)},
               {"stages", std::move(stages)},
               {"diagnostics", tables.diagnostics_json.empty() ? json::array() : json::parse(tables.diagnostics_json)},
               {"parameters", tables.parameters_json.empty() ? json::object() : json::parse(tables.parameters_json)},
               {"coating", std::move(coating)},
               {"robot", tables.robot_json.empty() ? json(nullptr) : json::parse(tables.robot_json)},
               {"brushes", tables.brushes_json.empty() ? json(nullptr) : json::parse(tables.brushes_json)},
               {"parts", tables.parts_json.empty() ? json::array() : json::parse(tables.parts_json)},
               {"film", std::move(film)}};
  std::string payload = data.dump();
  for (std::size_t at = 0; (at = payload.find("</", at)) != std::string::npos; at += 3) payload.replace(at, 2, "<\\/");
  // The library first: the placeholders before it are found in the template, never in inserted text.
  std::string html(detail::reportPage());
  replaceOnce(html, "%%THREE%%", detail::threeJs());
  replaceOnce(html, "%%TITLE%%", escapeHtml(o.title));
  replaceOnce(html, "%%THREE_VERSION%%", detail::threeVersion());
  replaceOnce(html, "%%DATA%%", payload);
  return html;
}

}  // namespace spraypath
