// PCD v0.7 reader and writer: ascii, binary, binary_compressed (LZF).
#include <fmt/format.h>
#include <liblzf/lzf.h>

#include "io_internal.hpp"

namespace spraypath::detail {
namespace {

struct Field {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  std::size_t offset = 0;  // within an AoS record
};

double loadField(const char* p, const Field& f) {
  switch (f.type) {
    case 'F':
      return f.size == 8 ? load<double>(p, !kHostLittle) : load<float>(p, !kHostLittle);
    case 'I':
      switch (f.size) {
        case 1:
          return load<std::int8_t>(p, false);
        case 2:
          return load<std::int16_t>(p, !kHostLittle);
        case 4:
          return load<std::int32_t>(p, !kHostLittle);
        default:
          return static_cast<double>(load<std::int64_t>(p, !kHostLittle));
      }
    default:
      switch (f.size) {
        case 1:
          return load<std::uint8_t>(p, false);
        case 2:
          return load<std::uint16_t>(p, !kHostLittle);
        case 4:
          return load<std::uint32_t>(p, !kHostLittle);
        default:
          return static_cast<double>(load<std::uint64_t>(p, !kHostLittle));
      }
  }
}

}  // namespace

namespace {

// The header: the fields with their layout, the cloud's shape, the encoding, the sensor's position.
struct Header {
  std::vector<Field> fields;
  std::size_t record = 0;  // bytes of one point's fields (AoS)
  std::size_t width = 0, height = 1, points = 0;
  Encoding encoding = Encoding::ascii;
  std::optional<Eigen::Vector3d> viewpoint;
  int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ilabel = -1;
  bool normals = false;
};

// The header's lines as read, before they are checked against each other.
struct HeaderLines {
  std::vector<Field> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<char> types;
  std::size_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::optional<Encoding> encoding;
  std::optional<Eigen::Vector3d> viewpoint;
};

// One header line into `h`; false once the DATA line (the last) was read.
bool headerLine(const std::vector<std::string_view>& tok, const std::string& where, std::string_view name, HeaderLines& h) {
  const std::string_view key = tok[0];
  if (key == "VERSION") return true;
  if (key == "FIELDS" || key == "COLUMNS") {
    h.fields.clear();
    for (std::size_t i = 1; i < tok.size(); ++i) h.fields.push_back(Field{std::string(tok[i])});
  } else if (key == "SIZE") {
    h.sizes.clear();
    for (std::size_t i = 1; i < tok.size(); ++i) {
      std::size_t sz;
      if (!parseInt(tok[i], sz) || (sz != 1 && sz != 2 && sz != 4 && sz != 8))
        badInput(name, fmt::format("{}: SIZE must be 1, 2, 4 or 8, found '{}'", where, tok[i]));
      h.sizes.push_back(sz);
    }
  } else if (key == "TYPE") {
    h.types.clear();
    for (std::size_t i = 1; i < tok.size(); ++i) {
      if (tok[i].size() != 1 || (tok[i][0] != 'F' && tok[i][0] != 'I' && tok[i][0] != 'U'))
        badInput(name, fmt::format("{}: TYPE must be F, I or U, found '{}'", where, tok[i]));
      h.types.push_back(tok[i][0]);
    }
  } else if (key == "COUNT") {
    h.counts.clear();
    for (std::size_t i = 1; i < tok.size(); ++i) {
      std::size_t c;
      if (!parseInt(tok[i], c) || c == 0 || c > 1u << 20) badInput(name, fmt::format("{}: invalid COUNT '{}'", where, tok[i]));
      h.counts.push_back(c);
    }
  } else if (key == "WIDTH") {
    if (tok.size() != 2 || !parseInt(tok[1], h.width)) badInput(name, where + ": invalid WIDTH");
    h.have_width = true;
  } else if (key == "HEIGHT") {
    if (tok.size() != 2 || !parseInt(tok[1], h.height)) badInput(name, where + ": invalid HEIGHT");
  } else if (key == "VIEWPOINT") {  // tx ty tz qw qx qy qz: the sensor's position (its rotation is not needed)
    Eigen::Vector3d t;
    if (tok.size() != 8 || !parseDouble(tok[1], t.x()) || !parseDouble(tok[2], t.y()) || !parseDouble(tok[3], t.z()) ||
        !t.allFinite())
      badInput(name, where + ": VIEWPOINT must be 7 numbers (tx ty tz qw qx qy qz)");
    h.viewpoint = t;
  } else if (key == "POINTS") {
    if (tok.size() != 2 || !parseInt(tok[1], h.points)) badInput(name, where + ": invalid POINTS");
    h.have_points = true;
  } else if (key == "DATA") {
    if (tok.size() != 2) badInput(name, where + ": expected 'DATA ascii|binary|binary_compressed'");
    if (tok[1] == "ascii")
      h.encoding = Encoding::ascii;
    else if (tok[1] == "binary")
      h.encoding = Encoding::binary;
    else if (tok[1] == "binary_compressed")
      h.encoding = Encoding::binary_compressed;
    else
      badInput(name, fmt::format("{}: unknown DATA '{}': expected ascii, binary or binary_compressed", where, tok[1]));
    return false;
  } else {
    badInput(name, fmt::format("{}: unknown header keyword '{}'", where, key));
  }
  return true;
}

// The header's lines checked against each other, the record laid out, the fields found.
Header checkedHeader(HeaderLines h, std::size_t bytes, std::string_view name) {
  if (!h.encoding) badInput(name, "truncated header: no DATA line");
  if (h.fields.empty()) badInput(name, "the header has no FIELDS line");
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size() || h.counts.size() != h.fields.size())
    badInput(name, fmt::format("header: FIELDS lists {} fields but SIZE has {}, TYPE {} and COUNT {}", h.fields.size(),
                               h.sizes.size(), h.types.size(), h.counts.size()));
  if (!h.have_width && !h.have_points) badInput(name, "header: neither WIDTH nor POINTS is given");
  if (!h.have_points) h.points = h.width * h.height;
  if (!h.have_width) h.width = h.points, h.height = 1;
  if (h.width * h.height != h.points)
    badInput(name, fmt::format("header: WIDTH × HEIGHT = {} × {} disagrees with POINTS {}", h.width, h.height, h.points));
  Header out;
  out.fields = std::move(h.fields);
  for (std::size_t i = 0; i < out.fields.size(); ++i) {
    Field& f = out.fields[i];
    f.size = h.sizes[i], f.type = h.types[i], f.count = h.counts[i];
    if (f.type == 'F' && f.size != 4 && f.size != 8)
      badInput(name, fmt::format("header: float field '{}' has SIZE {}; expected 4 or 8", f.name, f.size));
    f.offset = out.record;
    out.record += f.size * f.count;
  }
  auto find = [&](std::string_view n) -> int {
    for (std::size_t i = 0; i < out.fields.size(); ++i)
      if (out.fields[i].name == n) return static_cast<int>(i);
    return -1;
  };
  out.ix = find("x"), out.iy = find("y"), out.iz = find("z");
  if (out.ix < 0 || out.iy < 0 || out.iz < 0) badInput(name, "header: FIELDS has no x, y and z");
  out.inx = find("normal_x"), out.iny = find("normal_y"), out.inz = find("normal_z");
  out.normals = out.inx >= 0 && out.iny >= 0 && out.inz >= 0;
  out.ilabel = find("label");
  if (h.points > bytes) badInput(name, fmt::format("header declares {} points but the file has only {} bytes", h.points, bytes));
  out.width = h.width, out.height = h.height, out.points = h.points;
  out.encoding = *h.encoding, out.viewpoint = h.viewpoint;
  return out;
}

// The ASCII points, a line each, after the header.
void readAscii(const Header& h, LineReader& lines, std::string_view name, ReadResult& r) {
  const auto& fields = h.fields;
  std::size_t total_values = 0;
  std::vector<std::size_t> first(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) first[i] = total_values, total_values += fields[i].count;
  std::vector<double> v(total_values);
  std::vector<std::string_view> tok;
  std::string_view line;
  std::size_t p = 0;
  while (p < h.points && lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    if (tok.size() != total_values)
      badInput(name, fmt::format("line {}: expected {} values, found {}", lines.line(), total_values, tok.size()));
    for (std::size_t k = 0; k < total_values; ++k)
      if (!parseDouble(tok[k], v[k])) badInput(name, fmt::format("line {}: expected a number, found '{}'", lines.line(), tok[k]));
    r.cloud.points[p] = Eigen::Vector3d(v[first[h.ix]], v[first[h.iy]], v[first[h.iz]]).cast<float>();
    if (h.normals) r.cloud.normals[p] = Eigen::Vector3d(v[first[h.inx]], v[first[h.iny]], v[first[h.inz]]).cast<float>();
    if (h.ilabel >= 0) r.cloud.labels[p] = labelFrom(v[first[h.ilabel]]);
    ++p;
  }
  if (p < h.points) badInput(name, fmt::format("truncated: the header declares {} points but the file has {}", h.points, p));
  while (lines.next(line))
    if (!trim(line).empty())
      badInput(name, fmt::format("line {}: more points than the header's POINTS {}", lines.line(), h.points));
}

// The binary data after the header at `data_pos`: the points' records (binary), or the LZF-compressed
// field arrays decompressed into `decompressed` (binary_compressed).
const char* binaryData(const Header& h, std::string_view bytes, std::size_t data_pos, std::string_view name,
                       std::string& decompressed) {
  if (h.encoding != Encoding::binary_compressed) {
    if (bytes.size() - data_pos < h.points * h.record)
      badInput(name, fmt::format("truncated: {} points of {} bytes need {} bytes but only {} follow the header "
                                 "(byte offset {})",
                                 h.points, h.record, h.points * h.record, bytes.size() - data_pos, data_pos));
    return bytes.data() + data_pos;
  }
  if (data_pos + 8 > bytes.size()) badInput(name, "truncated: no compressed-size words after the header");
  const auto csize = load<std::uint32_t>(bytes.data() + data_pos, !kHostLittle);
  const auto usize = load<std::uint32_t>(bytes.data() + data_pos + 4, !kHostLittle);
  data_pos += 8;
  if (usize != h.points * h.record)
    badInput(name, fmt::format("uncompressed size {} disagrees with POINTS × record size = {} × {}", usize, h.points, h.record));
  if (csize > bytes.size() - data_pos)
    badInput(name,
             fmt::format("truncated: compressed data of {} bytes, only {} follow the header", csize, bytes.size() - data_pos));
  decompressed.resize(usize);
  if (usize > 0) {
    const unsigned got = lzf_decompress(bytes.data() + data_pos, csize, decompressed.data(), usize);
    if (got != usize)
      badInput(name, fmt::format("corrupt compressed data at byte offset {}: LZF gave {} of {} bytes", data_pos, got, usize));
  }
  return decompressed.data();
}

// The binary points: records (AoS) or field arrays (SoA, binary_compressed).
void readBinary(const Header& h, const char* data, ReadResult& r) {
  const auto& fields = h.fields;
  const bool soa = h.encoding == Encoding::binary_compressed;
  const std::size_t points = h.points, record = h.record;
  // Address of field f of point i, in AoS (binary) or SoA (binary_compressed) layout.
  auto at = [&](int f, std::size_t i) -> const char* {
    const Field& fd = fields[static_cast<std::size_t>(f)];
    return soa ? data + fd.offset * points + i * fd.size * fd.count : data + i * record + fd.offset;
  };
  const int ix = h.ix, iy = h.iy, iz = h.iz;
  const bool fast = !soa && fields[ix].type == 'F' && fields[ix].size == 4 && fields[iy].type == 'F' && fields[iy].size == 4 &&
                    fields[iz].type == 'F' && fields[iz].size == 4;
  for (std::size_t i = 0; i < points; ++i) {
    if (fast) {
      const char* rec = data + i * record;
      r.cloud.points[i] = {load<float>(rec + fields[ix].offset, !kHostLittle), load<float>(rec + fields[iy].offset, !kHostLittle),
                           load<float>(rec + fields[iz].offset, !kHostLittle)};
    } else {
      r.cloud.points[i] =
          Eigen::Vector3d(loadField(at(ix, i), fields[ix]), loadField(at(iy, i), fields[iy]), loadField(at(iz, i), fields[iz]))
              .cast<float>();
    }
    if (h.normals)
      r.cloud.normals[i] = Eigen::Vector3d(loadField(at(h.inx, i), fields[h.inx]), loadField(at(h.iny, i), fields[h.iny]),
                                           loadField(at(h.inz, i), fields[h.inz]))
                               .cast<float>();
    if (h.ilabel >= 0) r.cloud.labels[i] = labelFrom(loadField(at(h.ilabel, i), fields[h.ilabel]));
  }
}

}  // namespace

ReadResult readPcd(std::string_view bytes, std::string_view name) {
  LineReader lines(bytes);
  std::string_view line;
  std::vector<std::string_view> tok;
  HeaderLines hl;
  while (lines.next(line)) {
    splitTokens(line, tok);
    if (tok.empty() || tok[0].front() == '#') continue;
    if (!headerLine(tok, fmt::format("header line {}", lines.line()), name, hl)) break;
  }
  const Header h = checkedHeader(std::move(hl), bytes.size(), name);
  ReadResult r;
  r.cloud.sensor_origin = h.viewpoint;
  r.format = FileFormat::pcd;
  r.encoding = h.encoding;
  r.declared_points = h.points;
  r.width = static_cast<std::uint32_t>(h.width);
  r.height = static_cast<std::uint32_t>(h.height);
  r.cloud.points.resize(h.points);
  if (h.normals) r.cloud.normals.resize(h.points);
  if (h.ilabel >= 0) r.cloud.labels.resize(h.points);
  if (h.encoding == Encoding::ascii) {
    readAscii(h, lines, name, r);
  } else {
    std::string decompressed;
    readBinary(h, binaryData(h, bytes, lines.offset(), name, decompressed), r);
  }
  return r;
}

std::string writePcd(const PointCloud& cloud, Encoding encoding, float scale) {
  const std::size_t n = cloud.size();
  struct Out {
    std::string name;
    int kind;  // 0 point, 1 normal, 2 label, 3+ scalar
    int comp;
    char type;
    std::size_t size;
  };
  std::vector<Out> fields{{"x", 0, 0, 'F', 4}, {"y", 0, 1, 'F', 4}, {"z", 0, 2, 'F', 4}};
  if (cloud.hasNormals())
    for (int k = 0; k < 3; ++k) fields.push_back({std::string("normal_") + "xyz"[k], 1, k, 'F', 4});
  if (cloud.hasLabels()) fields.push_back({"label", 2, 0, 'U', 1});
  for (std::size_t s = 0; s < cloud.scalars.size(); ++s)
    fields.push_back({cloud.scalars[s].name, 3 + static_cast<int>(s), 0, 'F', 4});
  std::string out = "# .PCD v0.7 - Point Cloud Data file format (written by spraypath)\nVERSION 0.7\nFIELDS";
  for (const auto& f : fields) out += " " + f.name;
  out += "\nSIZE";
  for (const auto& f : fields) out += fmt::format(" {}", f.size);
  out += "\nTYPE";
  for (const auto& f : fields) out += fmt::format(" {}", f.type);
  out += "\nCOUNT";
  for (std::size_t i = 0; i < fields.size(); ++i) out += " 1";
  const Eigen::Vector3d vp = cloud.sensor_origin.value_or(Eigen::Vector3d::Zero()) * scale;
  out += fmt::format("\nWIDTH {}\nHEIGHT 1\nVIEWPOINT {} {} {} 1 0 0 0\nPOINTS {}\nDATA {}\n", n, vp.x(), vp.y(), vp.z(), n,
                     toString(encoding));
  auto value = [&](const Out& f, std::size_t i) -> float {
    switch (f.kind) {
      case 0:
        return cloud.points[i][f.comp] * scale;
      case 1:
        return cloud.normals[i][f.comp];
      case 2:
        return cloud.labels[i];
      default:
        return cloud.scalars[static_cast<std::size_t>(f.kind - 3)].values[i];
    }
  };
  auto put = [&](std::string& dst, const Out& f, std::size_t i) {
    if (f.kind == 2)
      store<std::uint8_t>(dst, cloud.labels[i], false);
    else
      store<float>(dst, value(f, i), !kHostLittle);
  };
  if (encoding == Encoding::ascii) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < fields.size(); ++k) {
        if (k) out += ' ';
        if (fields[k].kind == 2)
          out += fmt::format("{}", cloud.labels[i]);
        else
          appendNumber(out, value(fields[k], i));
      }
      out += '\n';
    }
    return out;
  }
  if (encoding == Encoding::binary) {
    for (std::size_t i = 0; i < n; ++i)
      for (const auto& f : fields) put(out, f, i);
    return out;
  }
  std::string soa;
  for (const auto& f : fields)
    for (std::size_t i = 0; i < n; ++i) put(soa, f, i);
  std::string packed(soa.size() + soa.size() / 16 + 64, '\0');
  unsigned csize = soa.empty() ? 0
                               : lzf_compress(soa.data(), static_cast<unsigned>(soa.size()), packed.data(),
                                              static_cast<unsigned>(packed.size()));
  if (csize == 0 && !soa.empty()) throw Error(ErrorKind::output, "LZF compression failed");
  store<std::uint32_t>(out, csize, !kHostLittle);
  store<std::uint32_t>(out, static_cast<std::uint32_t>(soa.size()), !kHostLittle);
  out.append(packed.data(), csize);
  return out;
}

}  // namespace spraypath::detail
