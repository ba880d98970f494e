#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>
#include <system_error>

#include "io_internal.hpp"

namespace spraypath {

namespace detail {
void badInput(std::string_view name, const std::string& message) {
  throw Error(ErrorKind::bad_input, fmt::format("{}: {}", name, message));
}
}  // namespace detail

std::string_view toString(FileFormat format) {
  switch (format) {
    case FileFormat::ply:
      return "ply";
    case FileFormat::pcd:
      return "pcd";
    case FileFormat::xyz:
      return "xyz";
    case FileFormat::stl:
      return "stl";
    case FileFormat::obj:
      return "obj";
  }
  return "?";
}

std::string_view toString(Encoding encoding) {
  switch (encoding) {
    case Encoding::ascii:
      return "ascii";
    case Encoding::binary_little_endian:
      return "binary_little_endian";
    case Encoding::binary_big_endian:
      return "binary_big_endian";
    case Encoding::binary:
      return "binary";
    case Encoding::binary_compressed:
      return "binary_compressed";
  }
  return "?";
}

std::string_view toString(Units units) { return units == Units::m ? "m" : "mm"; }

Units parseUnits(std::string_view text) {
  if (text == "mm") return Units::mm;
  if (text == "m") return Units::m;
  throw Error(ErrorKind::usage, fmt::format("unknown units '{}': expected mm or m", text));
}

double millimetresPer(Units units) { return units == Units::m ? 1000.0 : 1.0; }

std::string readAll(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(ErrorKind::bad_input, fmt::format("{}: is a directory, expected a file", path.string()));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(ErrorKind::bad_input, fmt::format("{}: cannot open for reading ({})", path.string(), std::strerror(errno)));
  std::string data;
  char buf[1 << 16];
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  if (size > 0) {
    data.resize(static_cast<std::size_t>(size));
    const std::size_t got = std::fread(data.data(), 1, data.size(), f);
    data.resize(got);
  }
  // Files whose size is unknown up front (pipes, /proc): read to the end.
  for (std::size_t got; (got = std::fread(buf, 1, sizeof buf, f)) > 0;) data.append(buf, got);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw Error(ErrorKind::bad_input, fmt::format("{}: read error", path.string()));
  return data;
}

namespace {

std::string lowerExtension(std::string_view name) {
  std::string ext = std::filesystem::path(std::string(name)).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool looksBinary(std::string_view bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 4096);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t' && c != '\f' && c != '\v')) return true;
  }
  return false;
}

// First line that is neither blank nor a comment ('#'), trimmed.
std::string_view firstContentLine(std::string_view bytes) {
  detail::LineReader reader(bytes.substr(0, std::min<std::size_t>(bytes.size(), 1 << 16)));
  std::string_view line;
  while (reader.next(line)) {
    line = detail::trim(line);
    if (!line.empty() && line.front() != '#') return line;
  }
  return {};
}

bool startsWith(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

}  // namespace

FileFormat detectFormat(std::string_view bytes, std::string_view name) {
  if (startsWith(bytes, "ply\n") || startsWith(bytes, "ply\r\n")) return FileFormat::ply;
  if (bytes.size() >= 84) {
    const auto n = detail::load<std::uint32_t>(bytes.data() + 80, !detail::kHostLittle);
    if (n > 0 && 84 + 50ull * n == bytes.size()) return FileFormat::stl;
  }
  const std::string_view head = detail::trim(bytes.substr(0, 512));
  if (startsWith(head, "solid") && !looksBinary(bytes) && bytes.substr(0, 1 << 16).find("facet") != std::string_view::npos)
    return FileFormat::stl;
  if (startsWith(bytes, "# .PCD")) return FileFormat::pcd;
  const std::string_view first = firstContentLine(bytes);
  for (std::string_view key : {"VERSION", "FIELDS"})
    if (startsWith(first, key) && !looksBinary(bytes.substr(0, 64))) return FileFormat::pcd;
  if (bytes.empty()) detail::badInput(name, "the file is empty");
  if (looksBinary(bytes.substr(0, std::min<std::size_t>(bytes.size(), 512))))
    detail::badInput(name, "unrecognised binary format: expected PLY, PCD, STL, OBJ or XYZ text");
  for (std::string_view key : {"v ", "vn ", "vt ", "f ", "o ", "g ", "mtllib ", "usemtl ", "s "})
    if (startsWith(first, key)) return FileFormat::obj;
  const std::string ext = lowerExtension(name);
  if (ext == ".obj") return FileFormat::obj;
  if (ext == ".ply") detail::badInput(name, "missing 'ply' magic line at the start of the file");
  if (ext == ".pcd") detail::badInput(name, "not a PCD file: expected a VERSION or FIELDS header line");
  return FileFormat::xyz;
}

namespace {

// Drops non-finite points (keeping attributes in step) and remaps faces.
void finalize(ReadResult& r, std::string_view name) {
  const std::size_t n = r.cloud.points.size();
  for (const auto& f : r.faces)
    for (auto v : f)
      if (v >= n) detail::badInput(name, fmt::format("a face references vertex {} but there are only {} vertices", v, n));
  std::vector<std::uint32_t> remap(n);
  std::vector<std::uint32_t> kept;
  kept.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (r.cloud.points[i].allFinite()) {
      remap[i] = static_cast<std::uint32_t>(kept.size());
      kept.push_back(static_cast<std::uint32_t>(i));
    } else {
      remap[i] = UINT32_MAX;
    }
  }
  r.dropped_non_finite = n - kept.size();
  if (r.dropped_non_finite == 0) return;
  r.cloud = select(r.cloud, kept);
  std::vector<std::array<std::uint32_t, 3>> faces;
  faces.reserve(r.faces.size());
  for (const auto& f : r.faces) {
    const std::array<std::uint32_t, 3> g{remap[f[0]], remap[f[1]], remap[f[2]]};
    if (g[0] == UINT32_MAX || g[1] == UINT32_MAX || g[2] == UINT32_MAX) {
      ++r.dropped_faces;
    } else {
      faces.push_back(g);
    }
  }
  r.faces = std::move(faces);
}

}  // namespace

ReadResult readBuffer(std::string_view bytes, std::string_view name, const ReadOptions& options) {
  options.validate();
  ReadResult r;
  switch (detectFormat(bytes, name)) {
    case FileFormat::ply:
      r = detail::readPly(bytes, name);
      break;
    case FileFormat::pcd:
      r = detail::readPcd(bytes, name);
      break;
    case FileFormat::xyz:
      r = detail::readXyz(bytes, name);
      break;
    case FileFormat::stl:
      r = detail::readStl(bytes, name);
      break;
    case FileFormat::obj:
      r = detail::readObj(bytes, name);
      break;
  }
  finalize(r, name);
  r.units = options.units;
  if (options.units != Units::mm) scale(r.cloud, millimetresPer(options.units));
  return r;
}

ReadResult readFile(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string bytes = readAll(path);
  return readBuffer(bytes, path.string(), options);
}

std::optional<FileFormat> formatFromExtension(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path.string());
  if (ext == ".ply") return FileFormat::ply;
  if (ext == ".pcd") return FileFormat::pcd;
  if (ext == ".xyz" || ext == ".txt" || ext == ".csv" || ext == ".pts" || ext == ".asc") return FileFormat::xyz;
  if (ext == ".stl") return FileFormat::stl;
  if (ext == ".obj") return FileFormat::obj;
  return std::nullopt;
}

std::string encodeCloud(const PointCloud& cloud, FileFormat format, Encoding encoding,
                        const std::vector<std::array<std::uint32_t, 3>>& faces, Units units) {
  const auto scale = static_cast<float>(1.0 / millimetresPer(units));
  auto reject = [&] {
    throw Error(ErrorKind::usage,
                fmt::format("{} files cannot be written with {} encoding", toString(format), toString(encoding)));
  };
  switch (format) {
    case FileFormat::ply:
      if (encoding == Encoding::binary) encoding = Encoding::binary_little_endian;
      if (encoding == Encoding::binary_compressed) reject();
      return detail::writePly(cloud, faces, encoding, scale);
    case FileFormat::pcd:
      if (encoding == Encoding::binary_little_endian) encoding = Encoding::binary;
      if (encoding == Encoding::binary_big_endian) reject();
      return detail::writePcd(cloud, encoding, scale);
    case FileFormat::xyz:
      if (encoding != Encoding::ascii) reject();
      return detail::writeXyz(cloud, scale);
    case FileFormat::stl:
      if (encoding == Encoding::binary_little_endian) encoding = Encoding::binary;
      if (encoding != Encoding::ascii && encoding != Encoding::binary) reject();
      if (faces.empty()) throw Error(ErrorKind::usage, "STL holds triangles only: the data has no faces");
      return detail::writeStl(cloud, faces, encoding, scale);
    case FileFormat::obj:
      if (encoding != Encoding::ascii) reject();
      return detail::writeObj(cloud, faces, scale);
  }
  return {};
}

namespace {

FileFormat outputFormat(const std::filesystem::path& path, const WriteOptions& options) {
  if (options.format) return *options.format;
  if (auto f = formatFromExtension(path)) return *f;
  throw Error(ErrorKind::usage, fmt::format("{}: cannot tell the output format from the extension '{}': use .ply, .pcd, .xyz, "
                                            ".txt, .csv, .stl or .obj",
                                            path.string(), path.extension().string()));
}

Encoding defaultEncoding(FileFormat format) {
  switch (format) {
    case FileFormat::ply:
      return Encoding::binary_little_endian;
    case FileFormat::pcd:
    case FileFormat::stl:
      return Encoding::binary;
    default:
      return Encoding::ascii;
  }
}

}  // namespace

void writeCloud(const std::filesystem::path& path, const PointCloud& cloud, const WriteOptions& options) {
  options.validate();
  const FileFormat format = outputFormat(path, options);
  const Encoding encoding = options.encoding.value_or(defaultEncoding(format));
  writeFileAtomic(path, encodeCloud(cloud, format, encoding, {}, options.units));
}

void writeMesh(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options) {
  options.validate();
  const FileFormat format = outputFormat(path, options);
  if (format == FileFormat::pcd || format == FileFormat::xyz)
    throw Error(ErrorKind::usage,
                fmt::format("{}: {} cannot hold a mesh; use .ply, .stl or .obj", path.string(), toString(format)));
  const Encoding encoding = options.encoding.value_or(defaultEncoding(format));
  PointCloud cloud;
  cloud.points = mesh.vertices;
  writeFileAtomic(path, encodeCloud(cloud, format, encoding, mesh.faces, options.units));
}

void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw Error(ErrorKind::output, "output path is empty");
  if (fs::is_directory(path, ec))
    throw Error(ErrorKind::output, fmt::format("{}: is a directory, expected a file name", path.string()));
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    throw Error(ErrorKind::output, fmt::format("{}: folder '{}' does not exist", path.string(), dir.string()));
  std::random_device rd;
  const fs::path tmp = dir / fmt::format(".{}.{:08x}.tmp", path.filename().string(), rd());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error(ErrorKind::output, fmt::format("{}: cannot write ({})", path.string(), std::strerror(errno)));
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    const int err = errno;
    fs::remove(tmp, ec);
    throw Error(ErrorKind::output, fmt::format("{}: write failed ({})", path.string(), std::strerror(err)));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw Error(ErrorKind::output, fmt::format("{}: cannot move the finished file into place ({})", path.string(), why));
  }
}

}  // namespace spraypath
