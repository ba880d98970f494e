#pragma once
// Shared helpers of the format readers and writers (not installed).

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/bytes.hpp"
#include "spraypath/io.hpp"

namespace spraypath::detail {

[[noreturn]] void badInput(std::string_view name, const std::string& message);

ReadResult readPly(std::string_view bytes, std::string_view name);
ReadResult readPcd(std::string_view bytes, std::string_view name);
ReadResult readXyz(std::string_view bytes, std::string_view name);
ReadResult readStl(std::string_view bytes, std::string_view name);
ReadResult readObj(std::string_view bytes, std::string_view name);

std::string writePly(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, Encoding encoding,
                     float scale);
std::string writePcd(const PointCloud& cloud, Encoding encoding, float scale);
std::string writeXyz(const PointCloud& cloud, float scale);
std::string writeStl(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, Encoding encoding,
                     float scale);
std::string writeObj(const PointCloud& cloud, const std::vector<std::array<std::uint32_t, 3>>& faces, float scale);

/// Splits text into lines; tracks 1-based line numbers; strips a trailing '\r'.
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::size_t offset = 0) : text_(text), pos_(offset) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++line_;
    return true;
  }
  [[nodiscard]] std::size_t line() const { return line_; }
  [[nodiscard]] std::size_t offset() const { return std::min(pos_, text_.size()); }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::size_t line_ = 0;
};

/// A point's label from a file's number: 0-255 as it is (a fraction cut off), one outside
/// saturated, NaN 0 (casting such a number to a byte is undefined; a PCL label may be any uint32).
inline std::uint8_t labelFrom(double v) { return v >= 255 ? 255 : v > 0 ? static_cast<std::uint8_t>(v) : 0; }

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

/// Splits on any of `separators` (runs of whitespace count as one separator).
inline void splitTokens(std::string_view line, std::vector<std::string_view>& out, std::string_view separators = " \t") {
  out.clear();
  std::size_t i = 0;
  const bool ws_only = separators.find_first_not_of(" \t") == std::string_view::npos;
  while (i <= line.size()) {
    if (ws_only) {
      while (i < line.size() && isSpace(line[i])) ++i;
      if (i >= line.size()) break;
    }
    std::size_t j = line.find_first_of(separators, i);
    if (j == std::string_view::npos) j = line.size();
    out.push_back(trim(line.substr(i, j - i)));
    i = j + 1;
    if (j == line.size()) break;
  }
}

/// Parses a floating-point number (also "nan", "inf", a leading '+'); false if not a number.
inline bool parseDouble(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc::result_out_of_range) {
    out = (!s.empty() && s.front() == '-') ? -HUGE_VAL : HUGE_VAL;
    return ptr == s.data() + s.size();
  }
  return ec == std::errc() && ptr == s.data() + s.size();
}

template <typename Int>
inline bool parseInt(std::string_view s, Int& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && !s.empty();
}

/// Appends the shortest text that reads back as exactly `v`.
inline void appendNumber(std::string& out, double v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ec == std::errc() ? ptr : buf);
}
inline void appendNumber(std::string& out, float v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ec == std::errc() ? ptr : buf);
}

}  // namespace spraypath::detail
