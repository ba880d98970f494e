#pragma once
/// \file io.hpp
/// Reading and writing point clouds and meshes: PLY (ascii, binary little/big endian), PCD v0.7
/// (ascii, binary, binary_compressed), XYZ/CSV/TXT, STL (ascii, binary) and OBJ. The format is
/// detected from the content; the extension only breaks ties between text formats.
/// All readers are pure functions of the bytes: thread-safe, no global state.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "spraypath/error.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// File formats spraypath reads and writes.
enum class FileFormat { ply, pcd, xyz, stl, obj };

/// Encodings (not every format has every encoding: PLY ascii/binary_le/binary_be, PCD
/// ascii/binary/binary_compressed, STL ascii/binary, XYZ and OBJ ascii).
enum class Encoding { ascii, binary_little_endian, binary_big_endian, binary, binary_compressed };

/// Length unit of coordinates in a file.
enum class Units { mm, m };

[[nodiscard]] std::string_view toString(FileFormat format);
[[nodiscard]] std::string_view toString(Encoding encoding);
[[nodiscard]] std::string_view toString(Units units);
/// Parses "mm" or "m"; throws Error(usage) otherwise.
[[nodiscard]] Units parseUnits(std::string_view text);
/// Millimetres per file unit (1 for mm, 1000 for m).
[[nodiscard]] double millimetresPer(Units units);

/// Options for reading.
struct ReadOptions {
  Units units = Units::mm;  ///< units of the file's coordinates; converted to mm once on read
  void validate() const {}
};

/// What a reader found. `cloud` holds every finite point (mm); `mesh.faces` index into
/// `cloud.points` when the file has faces (PLY faces, STL, OBJ).
struct ReadResult {
  PointCloud cloud;                                 ///< finite points, mm
  std::vector<std::array<std::uint32_t, 3>> faces;  ///< triangles (polygons fanned), may be empty
  FileFormat format = FileFormat::xyz;              ///< detected format
  Encoding encoding = Encoding::ascii;              ///< detected encoding
  Units units = Units::mm;                          ///< units assumed for the file
  std::size_t declared_points = 0;                  ///< points the file says it holds (or rows read)
  std::size_t dropped_non_finite = 0;               ///< NaN/Inf points dropped
  std::size_t dropped_faces = 0;                    ///< faces that referenced a dropped or missing vertex
  std::uint32_t width = 0, height = 0;              ///< PCD organisation (height > 1: organised)

  /// The points and faces as a mesh (vertices copied).
  [[nodiscard]] Mesh mesh() const { return Mesh{cloud.points, faces}; }
};

/// Reads a file of any supported format. Throws Error(bad_input) naming the file and the byte
/// offset or line of the problem; Error(bad_input) for unreadable files. O(file size).
[[nodiscard]] ReadResult readFile(const std::filesystem::path& path, const ReadOptions& options = {});

/// Reads from memory; `name` is used in messages and, for text formats, as an extension hint.
[[nodiscard]] ReadResult readBuffer(std::string_view bytes, std::string_view name, const ReadOptions& options = {});

/// Detects the format from the bytes (extension of `name` only as a tie-break between text
/// formats). Throws Error(bad_input) when nothing matches.
[[nodiscard]] FileFormat detectFormat(std::string_view bytes, std::string_view name);

/// Reads the whole file into memory. Throws Error(bad_input) if it cannot be opened or read.
[[nodiscard]] std::string readAll(const std::filesystem::path& path);

/// Options for writing.
struct WriteOptions {
  std::optional<FileFormat> format;  ///< default: from the extension (.ply .pcd .xyz/.txt/.csv .stl .obj)
  std::optional<Encoding> encoding;  ///< default: binary_little_endian (PLY), binary (PCD, STL), ascii otherwise
  Units units = Units::mm;           ///< units of the written coordinates
  void validate() const {}
};

/// Format implied by a file name's extension, if any.
[[nodiscard]] std::optional<FileFormat> formatFromExtension(const std::filesystem::path& path);

/// Serialises a cloud (with its normals, labels and scalar fields where the format can hold them;
/// `faces` written where the format has faces). Throws Error(usage) for an impossible combination.
[[nodiscard]] std::string encodeCloud(const PointCloud& cloud, FileFormat format, Encoding encoding,
                                      const std::vector<std::array<std::uint32_t, 3>>& faces = {}, Units units = Units::mm);

/// Writes a cloud atomically (temporary file in the same folder, then rename): nothing
/// half-written is ever left at `path`. Throws Error(output) on failure.
void writeCloud(const std::filesystem::path& path, const PointCloud& cloud, const WriteOptions& options = {});

/// Writes a mesh (PLY, STL or OBJ) atomically. Throws Error(output) on failure.
void writeMesh(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options = {});

/// Writes bytes to `path` atomically (temporary file + rename). Throws Error(output).
void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace spraypath
