// XYZ/CSV/TXT, STL (ascii and binary) and OBJ readers and writers.
#include <fmt/format.h>

#include <algorithm>
#include <unordered_map>

#include <Eigen/Geometry>

#include "io_internal.hpp"

namespace spraypath::detail {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view separatorsOf(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return ",";
  if (line.find(';') != std::string_view::npos) return ";";
  return " \t";
}

bool isComment(std::string_view line) { return line.empty() || line.front() == '#' || line.substr(0, 2) == "//"; }

// Collects unique vertices (exact bit equality) for formats that repeat them per face.
class VertexPool {
 public:
  std::uint32_t add(const Eigen::Vector3f& p) {
    Key k;
    std::memcpy(k.data(), p.data(), sizeof(float) * 3);
    auto [it, inserted] = index_.try_emplace(k, static_cast<std::uint32_t>(points.size()));
    if (inserted) points.push_back(p);
    return it->second;
  }
  std::vector<Eigen::Vector3f> points;

 private:
  using Key = std::array<std::uint32_t, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const noexcept {
      std::size_t h = 1469598103934665603ull;
      for (auto v : k) h = (h ^ v) * 1099511628211ull;
      return h;
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> index_;
};

}  // namespace

ReadResult readXyz(std::string_view bytes, std::string_view name) {
  ReadResult r;
  r.format = FileFormat::xyz;
  LineReader lines(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  int ix = 0, iy = 1, iz = 2, inx = -1, iny = -1, inz = -1, ilabel = -1;
  bool first = true;
  std::string_view seps;
  double v[3], nv[3];
  while (lines.next(line)) {
    line = trim(line);
    if (isComment(line)) continue;
    if (first) {
      seps = separatorsOf(line);
      splitTokens(line, tok, seps);
      double d;
      const bool numeric = tok.size() >= 3 && parseDouble(tok[0], d) && parseDouble(tok[1], d) && parseDouble(tok[2], d);
      first = false;
      if (!numeric) {
        // A header line naming the columns.
        ix = iy = iz = -1;
        for (std::size_t i = 0; i < tok.size(); ++i) {
          const std::string t = lower(tok[i]);
          const int c = static_cast<int>(i);
          if (t == "x" || t == "//x")
            ix = c;
          else if (t == "y")
            iy = c;
          else if (t == "z")
            iz = c;
          else if (t == "nx" || t == "normal_x")
            inx = c;
          else if (t == "ny" || t == "normal_y")
            iny = c;
          else if (t == "nz" || t == "normal_z")
            inz = c;
          else if (t == "label")
            ilabel = c;
        }
        if (ix < 0 || iy < 0 || iz < 0) {
          if (tok.size() >= 3) {  // an unnamed header line: take the first three columns
            ix = 0, iy = 1, iz = 2;
          } else {
            badInput(name, fmt::format("line {}: expected x y z numbers or a header naming x, y and z, found '{}'", lines.line(),
                                       line.substr(0, 60)));
          }
        }
        continue;
      }
    }
    splitTokens(line, tok, seps);
    const int need = std::max({ix, iy, iz, inx, iny, inz, ilabel}) + 1;
    if (static_cast<int>(tok.size()) < need)
      badInput(name, fmt::format("line {}: expected at least {} columns, found {}", lines.line(), need, tok.size()));
    const int cols[3] = {ix, iy, iz};
    for (int k = 0; k < 3; ++k)
      if (!parseDouble(tok[static_cast<std::size_t>(cols[k])], v[k]))
        badInput(name,
                 fmt::format("line {}: expected a number, found '{}'", lines.line(), tok[static_cast<std::size_t>(cols[k])]));
    r.cloud.points.emplace_back(Eigen::Vector3d(v[0], v[1], v[2]).cast<float>());
    if (inx >= 0 && iny >= 0 && inz >= 0) {
      const int nc[3] = {inx, iny, inz};
      for (int k = 0; k < 3; ++k)
        if (!parseDouble(tok[static_cast<std::size_t>(nc[k])], nv[k]))
          badInput(name,
                   fmt::format("line {}: expected a number, found '{}'", lines.line(), tok[static_cast<std::size_t>(nc[k])]));
      r.cloud.normals.emplace_back(Eigen::Vector3d(nv[0], nv[1], nv[2]).cast<float>());
    }
    if (ilabel >= 0) {
      int l = 0;
      parseInt(tok[static_cast<std::size_t>(ilabel)], l);
      r.cloud.labels.push_back(static_cast<std::uint8_t>(l));
    }
  }
  r.declared_points = r.cloud.points.size();
  return r;
}

std::string writeXyz(const PointCloud& cloud, float scale) {
  std::string out;
  out.reserve(cloud.size() * 32);
  out += cloud.hasNormals() ? "x y z nx ny nz" : "x y z";
  if (cloud.hasLabels()) out += " label";
  for (const auto& f : cloud.scalars) out += " " + f.name;
  out += '\n';
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      appendNumber(out, cloud.points[i][k] * scale);
    }
    if (cloud.hasNormals())
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        appendNumber(out, cloud.normals[i][k]);
      }
    if (cloud.hasLabels()) out += fmt::format(" {}", cloud.labels[i]);
    for (const auto& f : cloud.scalars) {
      out += ' ';
      appendNumber(out, f.values[i]);
    }
    out += '\n';
  }
  return out;
}

ReadResult readStl(std::string_view bytes, std::string_view name) {
  ReadResult r;
  r.format = FileFormat::stl;
  VertexPool pool;
  if (bytes.size() >= 84) {
    const auto n = load<std::uint32_t>(bytes.data() + 80, !kHostLittle);
    if (84 + 50ull * n == bytes.size() && n > 0) {
      r.encoding = Encoding::binary;
      r.faces.reserve(n);
      for (std::uint32_t t = 0; t < n; ++t) {
        const char* rec = bytes.data() + 84 + 50ull * t + 12;
        std::array<std::uint32_t, 3> f{};
        for (int k = 0; k < 3; ++k)
          f[static_cast<std::size_t>(k)] =
              pool.add({load<float>(rec + 12 * k, !kHostLittle), load<float>(rec + 12 * k + 4, !kHostLittle),
                        load<float>(rec + 12 * k + 8, !kHostLittle)});
        r.faces.push_back(f);
      }
      r.cloud.points = std::move(pool.points);
      r.declared_points = r.cloud.points.size();
      return r;
    }
  }
  r.encoding = Encoding::ascii;
  LineReader lines(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::uint32_t> loop;
  bool ended = false;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    if (tok[0] == "vertex") {
      double v[3];
      if (tok.size() != 4 || !parseDouble(tok[1], v[0]) || !parseDouble(tok[2], v[1]) || !parseDouble(tok[3], v[2]))
        badInput(name, fmt::format("line {}: expected 'vertex X Y Z'", lines.line()));
      loop.push_back(pool.add(Eigen::Vector3d(v[0], v[1], v[2]).cast<float>()));
    } else if (tok[0] == "outer") {
      loop.clear();
    } else if (tok[0] == "endloop") {
      if (loop.size() < 3)
        badInput(name, fmt::format("line {}: a facet loop has {} vertices, expected 3", lines.line(), loop.size()));
      for (std::size_t k = 2; k < loop.size(); ++k) r.faces.push_back({loop[0], loop[k - 1], loop[k]});
      loop.clear();
    } else if (tok[0] == "endsolid") {
      ended = true;
    } else if (tok[0] != "solid" && tok[0] != "facet" && tok[0] != "endfacet") {
      badInput(name, fmt::format("line {}: unexpected '{}' in an ascii STL file", lines.line(), tok[0]));
    }
  }
  if (!ended) badInput(name, "truncated: ascii STL without 'endsolid'");
  r.cloud.points = std::move(pool.points);
  r.declared_points = r.cloud.points.size();
  return r;
}

std::string writeStl(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, Encoding encoding,
                     float scale) {
  auto normal = [&](const std::array<std::uint32_t, 3>& f) {
    const Eigen::Vector3f n = (cloud.points[f[1]] - cloud.points[f[0]]).cross(cloud.points[f[2]] - cloud.points[f[0]]);
    const float len = n.norm();
    return len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
  };
  std::string out;
  if (encoding == Encoding::ascii) {
    out = "solid spraypath\n";
    for (const auto& f : faces) {
      const Eigen::Vector3f n = normal(f);
      out += fmt::format("facet normal {} {} {}\nouter loop\n", n.x(), n.y(), n.z());
      for (auto v : f) {
        const Eigen::Vector3f p = cloud.points[v] * scale;
        out += "vertex ";
        appendNumber(out, p.x());
        out += ' ';
        appendNumber(out, p.y());
        out += ' ';
        appendNumber(out, p.z());
        out += '\n';
      }
      out += "endloop\nendfacet\n";
    }
    out += "endsolid spraypath\n";
    return out;
  }
  out.assign(80, '\0');
  std::memcpy(out.data(), "binary STL written by spraypath", 31);
  store<std::uint32_t>(out, static_cast<std::uint32_t>(faces.size()), !kHostLittle);
  for (const auto& f : faces) {
    const Eigen::Vector3f n = normal(f);
    for (int k = 0; k < 3; ++k) store<float>(out, n[k], !kHostLittle);
    for (auto v : f)
      for (int k = 0; k < 3; ++k) store<float>(out, cloud.points[v][k] * scale, !kHostLittle);
    store<std::uint16_t>(out, 0, false);
  }
  return out;
}

ReadResult readObj(std::string_view bytes, std::string_view name) {
  ReadResult r;
  r.format = FileFormat::obj;
  LineReader lines(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::uint32_t> poly;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty() || tok[0].front() == '#') continue;
    if (tok[0] == "v") {
      double v[3];
      if (tok.size() < 4 || !parseDouble(tok[1], v[0]) || !parseDouble(tok[2], v[1]) || !parseDouble(tok[3], v[2]))
        badInput(name, fmt::format("line {}: expected 'v X Y Z'", lines.line()));
      r.cloud.points.emplace_back(Eigen::Vector3d(v[0], v[1], v[2]).cast<float>());
    } else if (tok[0] == "f") {
      poly.clear();
      for (std::size_t i = 1; i < tok.size(); ++i) {
        const std::string_view ref = tok[i].substr(0, tok[i].find('/'));
        long long idx = 0;
        if (!parseInt(ref, idx) || idx == 0)
          badInput(name, fmt::format("line {}: invalid face vertex '{}'", lines.line(), tok[i]));
        const long long n = static_cast<long long>(r.cloud.points.size());
        const long long abs = idx > 0 ? idx - 1 : n + idx;
        if (abs < 0 || abs >= n)
          badInput(name, fmt::format("line {}: face vertex {} does not exist (only {} so far)", lines.line(), idx, n));
        poly.push_back(static_cast<std::uint32_t>(abs));
      }
      if (poly.size() < 3) badInput(name, fmt::format("line {}: a face needs at least 3 vertices", lines.line()));
      for (std::size_t k = 2; k < poly.size(); ++k) r.faces.push_back({poly[0], poly[k - 1], poly[k]});
    }
    // vn, vt, o, g, s, usemtl, mtllib, l, p: not needed for the scanner; ignored.
  }
  r.declared_points = r.cloud.points.size();
  return r;
}

std::string writeObj(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, float scale) {
  std::string out = "# written by spraypath\n";
  for (const auto& p : cloud.points) {
    out += "v ";
    appendNumber(out, p.x() * scale);
    out += ' ';
    appendNumber(out, p.y() * scale);
    out += ' ';
    appendNumber(out, p.z() * scale);
    out += '\n';
  }
  for (const auto& f : faces) out += fmt::format("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
  return out;
}

}  // namespace spraypath::detail
