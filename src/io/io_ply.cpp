// PLY reader and writer: ascii, binary_little_endian, binary_big_endian.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <optional>

#include "io_internal.hpp"

namespace spraypath::detail {
namespace {

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };

std::optional<Type> parseType(std::string_view s) {
  if (s == "char" || s == "int8") return Type::i8;
  if (s == "uchar" || s == "uint8") return Type::u8;
  if (s == "short" || s == "int16") return Type::i16;
  if (s == "ushort" || s == "uint16") return Type::u16;
  if (s == "int" || s == "int32") return Type::i32;
  if (s == "uint" || s == "uint32") return Type::u32;
  if (s == "float" || s == "float32") return Type::f32;
  if (s == "double" || s == "float64") return Type::f64;
  return std::nullopt;
}

std::size_t sizeOf(Type t) {
  switch (t) {
    case Type::i8:
    case Type::u8:
      return 1;
    case Type::i16:
    case Type::u16:
      return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32:
      return 4;
    case Type::f64:
      return 8;
  }
  return 0;
}

double loadAs(const char* p, Type t, bool swap) {
  switch (t) {
    case Type::i8:
      return load<std::int8_t>(p, false);
    case Type::u8:
      return load<std::uint8_t>(p, false);
    case Type::i16:
      return load<std::int16_t>(p, swap);
    case Type::u16:
      return load<std::uint16_t>(p, swap);
    case Type::i32:
      return load<std::int32_t>(p, swap);
    case Type::u32:
      return load<std::uint32_t>(p, swap);
    case Type::f32:
      return load<float>(p, swap);
    case Type::f64:
      return load<double>(p, swap);
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::f32;
  bool is_list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
  [[nodiscard]] int find(std::string_view n) const {
    for (std::size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == n) return static_cast<int>(i);
    return -1;
  }
  [[nodiscard]] bool fixedSize() const {
    for (const auto& p : properties)
      if (p.is_list) return false;
    return true;
  }
};

// Reads values one at a time from the body, ascii or binary, with bounds checks.
class Cursor {
 public:
  Cursor(std::string_view data, std::size_t pos, Encoding enc, std::string_view name)
      : data_(data), pos_(pos), enc_(enc), name_(name), swap_((enc == Encoding::binary_big_endian) == kHostLittle) {}

  double value(Type t, const char* what) {
    if (enc_ == Encoding::ascii) {
      const std::string_view tok = token(what);
      double v;
      if (!parseDouble(tok, v)) badInput(name_, fmt::format("line {}: expected a number for {}, found '{}'", line_, what, tok));
      return v;
    }
    const std::size_t n = sizeOf(t);
    if (pos_ + n > data_.size())
      badInput(name_, fmt::format("truncated: {} ends past the end of the file (byte offset {}, file size {})", what, pos_,
                                  data_.size()));
    const double v = loadAs(data_.data() + pos_, t, swap_);
    pos_ += n;
    return v;
  }

  void skip(std::size_t bytes, const char* what) {
    if (pos_ + bytes > data_.size())
      badInput(name_, fmt::format("truncated: {} ends past the end of the file (byte offset {}, file size {})", what, pos_,
                                  data_.size()));
    pos_ += bytes;
  }

  // Anything left after the last element other than whitespace is an inconsistency.
  void expectEnd() {
    if (enc_ == Encoding::ascii) {
      skipSpace();
      if (pos_ < data_.size()) badInput(name_, fmt::format("line {}: more data than the header declares", line_));
    } else if (pos_ < data_.size()) {
      // Some writers end binary files with a newline; tolerate trailing whitespace only.
      for (std::size_t i = pos_; i < data_.size(); ++i)
        if (!isSpace(data_[i]))
          badInput(name_,
                   fmt::format("{} bytes after the last element: more data than the header declares", data_.size() - pos_));
    }
  }

  [[nodiscard]] std::size_t pos() const { return pos_; }
  [[nodiscard]] bool swap() const { return swap_; }
  [[nodiscard]] const char* at() const { return data_.data() + pos_; }
  [[nodiscard]] std::size_t remaining() const { return data_.size() - pos_; }
  void advance(std::size_t n) { pos_ += n; }
  void setLine(std::size_t line) { line_ = line; }

 private:
  void skipSpace() {
    while (pos_ < data_.size() && isSpace(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view token(const char* what) {
    skipSpace();
    if (pos_ >= data_.size()) badInput(name_, fmt::format("truncated: the file ends (line {}) before {}", line_, what));
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !isSpace(data_[pos_])) ++pos_;
    return data_.substr(start, pos_ - start);
  }

  std::string_view data_;
  std::size_t pos_;
  Encoding enc_;
  std::string_view name_;
  bool swap_;
  std::size_t line_ = 1;
};

}  // namespace

namespace {

// The header: the encoding and the elements with their properties, in file order.
struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::size_t offset = 0, line = 0;  // where the data start
};

// One header line (not end_header) into `h`; `encoding` once a format line was read.
void headerLine(const std::vector<std::string_view>& tok, const std::string& where, std::string_view name, Header& h,
                std::optional<Encoding>& encoding) {
  if (tok[0] == "comment" || tok[0] == "obj_info") return;
  if (tok[0] == "format") {
    if (tok.size() < 2) badInput(name, where + ": 'format' needs an encoding");
    if (tok[1] == "ascii")
      encoding = Encoding::ascii;
    else if (tok[1] == "binary_little_endian")
      encoding = Encoding::binary_little_endian;
    else if (tok[1] == "binary_big_endian")
      encoding = Encoding::binary_big_endian;
    else
      badInput(name,
               fmt::format("{}: unknown format '{}': expected ascii, binary_little_endian or binary_big_endian", where, tok[1]));
  } else if (tok[0] == "element") {
    Element e;
    if (tok.size() != 3 || !parseInt(tok[2], e.count)) badInput(name, where + ": expected 'element NAME COUNT'");
    e.name = std::string(tok[1]);
    h.elements.push_back(std::move(e));
  } else if (tok[0] == "property") {
    if (h.elements.empty()) badInput(name, where + ": 'property' before any 'element'");
    Property p;
    if (tok.size() == 5 && tok[1] == "list") {
      const auto ct = parseType(tok[2]);
      const auto it = parseType(tok[3]);
      if (!ct || !it) badInput(name, fmt::format("{}: unknown list types '{} {}'", where, tok[2], tok[3]));
      if (*ct == Type::f32 || *ct == Type::f64) badInput(name, where + ": a list count must be an integer type");
      p.is_list = true;
      p.count_type = *ct;
      p.type = *it;
      p.name = std::string(tok[4]);
    } else if (tok.size() == 3) {
      const auto t = parseType(tok[1]);
      if (!t) badInput(name, fmt::format("{}: unknown property type '{}'", where, tok[1]));
      p.type = *t;
      p.name = std::string(tok[2]);
    } else {
      badInput(name, where + ": expected 'property TYPE NAME' or 'property list CTYPE TYPE NAME'");
    }
    h.elements.back().properties.push_back(std::move(p));
  } else {
    badInput(name, fmt::format("{}: unknown header keyword '{}'", where, tok[0]));
  }
}

Header readHeader(std::string_view bytes, std::string_view name) {
  LineReader lines(bytes);
  std::string_view line;
  lines.next(line);  // "ply", checked by detectFormat
  Header h;
  std::optional<Encoding> encoding;
  std::vector<std::string_view> tok;
  bool ended = false;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    const std::string where = fmt::format("header line {}", lines.line());
    if (tok[0] == "end_header") {
      if (tok.size() != 1) badInput(name, where + ": unexpected text after 'end_header'");
      ended = true;
      break;
    }
    headerLine(tok, where, name, h, encoding);
  }
  if (!ended) badInput(name, "truncated header: no 'end_header' line");
  if (!encoding) badInput(name, "the header has no 'format' line");
  h.encoding = *encoding;
  h.offset = lines.offset(), h.line = lines.line() + 1;
  return h;
}

// Where the vertex element's properties are.
struct VertexLayout {
  int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ilabel = -1;
  bool normals = false;
  std::vector<std::pair<int, std::size_t>> extra;  // property index, scalar field
};

// Sizes the cloud for the vertex element and finds its properties. Every other scalar property
// (a simulated thickness, an intensity) is kept as a scalar field; colour channels are not (they
// are no measurement and would come back as floats).
VertexLayout vertexLayout(const Element& e, std::string_view bytes, std::string_view name, ReadResult& r) {
  VertexLayout l;
  l.ix = e.find("x"), l.iy = e.find("y"), l.iz = e.find("z");
  if (l.ix < 0 || l.iy < 0 || l.iz < 0) badInput(name, "the vertex element has no x, y and z properties");
  l.inx = e.find("nx"), l.iny = e.find("ny"), l.inz = e.find("nz");
  l.normals = l.inx >= 0 && l.iny >= 0 && l.inz >= 0;
  l.ilabel = e.find("label");
  r.declared_points = e.count;
  const std::size_t max_points = bytes.size();  // a point takes at least one byte
  if (e.count > max_points)
    badInput(name, fmt::format("the header declares {} vertices but the file has only {} bytes", e.count, bytes.size()));
  r.cloud.points.resize(e.count);
  if (l.normals) r.cloud.normals.resize(e.count);
  if (l.ilabel >= 0) r.cloud.labels.resize(e.count);
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const Property& p = e.properties[i];
    static constexpr std::array<std::string_view, 11> known{"x",     "y",   "z",     "nx",   "ny",   "nz",
                                                            "label", "red", "green", "blue", "alpha"};
    if (p.is_list || std::find(known.begin(), known.end(), p.name) != known.end()) continue;
    l.extra.emplace_back(static_cast<int>(i), r.cloud.scalars.size());
    r.cloud.scalars.push_back({p.name, std::vector<float>(e.count)});
  }
  return l;
}

// The vertices of fixed-size binary records (the fast path).
void readVertexRecords(const Element& e, const VertexLayout& l, Cursor& cur, std::string_view name, ReadResult& r) {
  const int ix = l.ix, iy = l.iy, iz = l.iz, inx = l.inx, iny = l.iny, inz = l.inz, ilabel = l.ilabel;
  const bool normals = l.normals;
  const auto& extra = l.extra;
  std::vector<std::size_t> offset(e.properties.size());
  std::size_t record = 0;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    offset[i] = record;
    record += sizeOf(e.properties[i].type);
  }
  if (cur.remaining() / record < e.count)
    badInput(name, fmt::format("truncated: the header declares {} vertices of {} bytes but only {} bytes "
                               "follow the header (byte offset {})",
                               e.count, record, cur.remaining(), cur.pos()));
  const bool swap = cur.swap();
  const auto& P = e.properties;
  const bool all_f32 = P[ix].type == Type::f32 && P[iy].type == Type::f32 && P[iz].type == Type::f32;
  const char* base = cur.at();
  for (std::size_t v = 0; v < e.count; ++v) {
    const char* rec = base + v * record;
    if (all_f32) {
      r.cloud.points[v] = {load<float>(rec + offset[ix], swap), load<float>(rec + offset[iy], swap),
                           load<float>(rec + offset[iz], swap)};
    } else {
      r.cloud.points[v] = Eigen::Vector3d(loadAs(rec + offset[ix], P[ix].type, swap), loadAs(rec + offset[iy], P[iy].type, swap),
                                          loadAs(rec + offset[iz], P[iz].type, swap))
                              .cast<float>();
    }
    if (normals)
      r.cloud.normals[v] =
          Eigen::Vector3d(loadAs(rec + offset[inx], P[inx].type, swap), loadAs(rec + offset[iny], P[iny].type, swap),
                          loadAs(rec + offset[inz], P[inz].type, swap))
              .cast<float>();
    if (ilabel >= 0) r.cloud.labels[v] = labelFrom(loadAs(rec + offset[ilabel], P[ilabel].type, swap));
    for (const auto& [pi, f] : extra)
      r.cloud.scalars[f].values[v] =
          static_cast<float>(loadAs(rec + offset[static_cast<std::size_t>(pi)], P[static_cast<std::size_t>(pi)].type, swap));
  }
  cur.advance(record * e.count);
}

// The vertices value by value (ASCII, or binary records with lists).
void readVertexValues(const Element& e, const VertexLayout& l, Cursor& cur, ReadResult& r) {
  std::vector<double> values(e.properties.size());
  for (std::size_t v = 0; v < e.count; ++v) {
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (p.is_list) {
        const double n = cur.value(p.count_type, "a list count");
        for (std::size_t k = 0; k < static_cast<std::size_t>(std::max(0.0, n)); ++k) cur.value(p.type, "a list item");
        continue;
      }
      values[i] = cur.value(p.type, "a vertex property");
    }
    r.cloud.points[v] = Eigen::Vector3d(values[l.ix], values[l.iy], values[l.iz]).cast<float>();
    if (l.normals) r.cloud.normals[v] = Eigen::Vector3d(values[l.inx], values[l.iny], values[l.inz]).cast<float>();
    if (l.ilabel >= 0) r.cloud.labels[v] = labelFrom(values[l.ilabel]);
    for (const auto& [pi, f] : l.extra) r.cloud.scalars[f].values[v] = static_cast<float>(values[static_cast<std::size_t>(pi)]);
  }
}

// Any element but the vertices: the faces' polygons fanned into triangles, everything else skipped.
void readOtherElement(const Element& e, Encoding encoding, Cursor& cur, std::string_view bytes, std::string_view name,
                      ReadResult& r) {
  if (e.properties.empty()) return;  // its records hold nothing, however many (fuzz_detect: 5.7e16 of them hung the reader)
  const bool is_face = e.name == "face";
  int iface = -1;
  if (is_face) {
    iface = e.find("vertex_indices");
    if (iface < 0) iface = e.find("vertex_index");
    if (iface >= 0 && !e.properties[iface].is_list) iface = -1;
    if (e.count > bytes.size())
      badInput(name, fmt::format("the header declares {} faces but the file has only {} bytes", e.count, bytes.size()));
    if (iface >= 0) r.faces.reserve(e.count);
  }
  if (encoding != Encoding::ascii && e.fixedSize()) {
    std::size_t record = 0;
    for (const auto& p : e.properties) record += sizeOf(p.type);
    if (record > 0 && cur.remaining() / record < e.count)
      badInput(name, fmt::format("truncated: element '{}' needs {} bytes but only {} follow (byte offset {})", e.name,
                                 record * e.count, cur.remaining(), cur.pos()));
    cur.skip(record * e.count, "an element");
    return;
  }
  std::vector<std::uint32_t> poly;
  for (std::size_t f = 0; f < e.count; ++f) {
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (!p.is_list) {
        cur.value(p.type, "an element property");
        continue;
      }
      const double n = cur.value(p.count_type, "a list count");
      if (n < 0 || n > 1e6) badInput(name, fmt::format("{} element {}: invalid list length {}", e.name, f, n));
      const auto count = static_cast<std::size_t>(n);
      if (static_cast<int>(i) == iface) {
        poly.clear();
        for (std::size_t k = 0; k < count; ++k) {
          const double idx = cur.value(p.type, "a face index");
          if (idx < 0 || idx > 4294967295.0) badInput(name, fmt::format("face {}: invalid vertex index {}", f, idx));
          poly.push_back(static_cast<std::uint32_t>(idx));
        }
        for (std::size_t k = 2; k < poly.size(); ++k) r.faces.push_back({poly[0], poly[k - 1], poly[k]});
      } else if (encoding == Encoding::ascii) {
        for (std::size_t k = 0; k < count; ++k) cur.value(p.type, "a list item");
      } else {
        cur.skip(count * sizeOf(p.type), "a list");
      }
    }
  }
}

}  // namespace

ReadResult readPly(std::string_view bytes, std::string_view name) {
  const Header h = readHeader(bytes, name);
  ReadResult r;
  r.format = FileFormat::ply;
  r.encoding = h.encoding;
  Cursor cur(bytes, h.offset, h.encoding, name);
  cur.setLine(h.line);
  bool have_vertex = false;
  for (const Element& e : h.elements) {
    if (e.name == "vertex" && !have_vertex) {
      have_vertex = true;
      const VertexLayout l = vertexLayout(e, bytes, name, r);
      if (h.encoding != Encoding::ascii && e.fixedSize())
        readVertexRecords(e, l, cur, name, r);
      else
        readVertexValues(e, l, cur, r);
    } else {
      readOtherElement(e, h.encoding, cur, bytes, name, r);
    }
  }
  if (!have_vertex) badInput(name, "the file has no 'vertex' element");
  cur.expectEnd();
  return r;
}

std::string writePly(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, Encoding encoding,
                     float scale) {
  const std::size_t n = cloud.size();
  const bool normals = cloud.hasNormals();
  const bool labels = cloud.hasLabels();
  std::string out = fmt::format("ply\nformat {} 1.0\ncomment written by spraypath\nelement vertex {}\n", toString(encoding), n);
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (labels) out += "property uchar label\n";
  for (const auto& f : cloud.scalars) out += fmt::format("property float {}\n", f.name);
  if (!faces.empty()) out += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", faces.size());
  out += "end_header\n";
  if (encoding == Encoding::ascii) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (k) out += ' ';
        appendNumber(out, cloud.points[i][k] * scale);
      }
      if (normals)
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          appendNumber(out, cloud.normals[i][k]);
        }
      if (labels) out += fmt::format(" {}", cloud.labels[i]);
      for (const auto& f : cloud.scalars) {
        out += ' ';
        appendNumber(out, f.values[i]);
      }
      out += '\n';
    }
    for (const auto& f : faces) out += fmt::format("3 {} {} {}\n", f[0], f[1], f[2]);
    return out;
  }
  const bool swap = (encoding == Encoding::binary_big_endian) == kHostLittle;
  const std::size_t record = 12 + (normals ? 12 : 0) + (labels ? 1 : 0) + 4 * cloud.scalars.size();
  std::size_t pos = out.size();
  out.resize(pos + n * record + faces.size() * 13);
  auto put = [&](auto v) {
    if (swap) {
      char b[sizeof(v)];
      std::memcpy(b, &v, sizeof(v));
      std::reverse(b, b + sizeof(v));
      std::memcpy(out.data() + pos, b, sizeof(v));
    } else {
      std::memcpy(out.data() + pos, &v, sizeof(v));
    }
    pos += sizeof(v);
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) put(cloud.points[i][k] * scale);
    if (normals)
      for (int k = 0; k < 3; ++k) put(cloud.normals[i][k]);
    if (labels) put(cloud.labels[i]);
    for (const auto& f : cloud.scalars) put(f.values[i]);
  }
  for (const auto& f : faces) {
    put(std::uint8_t{3});
    for (auto v : f) put(static_cast<std::int32_t>(v));
  }
  return out;
}

}  // namespace spraypath::detail
