#pragma once
// The line's output (private to the line module): the event log, and each part's folder. Both
// keep the line running when the disk fills or the folder goes away mid-run: the log puts what it
// cannot write on standard error and says so once it can write again; a part's folder that cannot
// be written whole is removed, so that no part is left half delivered.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath::detail {

/// The JSON-lines log: one object per line, `t_ms` since the start and `event` first; each line
/// written whole (one write(2)) under a lock, so that lines from the ingestion and the workers
/// never interleave. A line that cannot be written (ENOSPC, EIO) is cut back out of the file,
/// goes to standard error instead, and is counted; the first line written after such a run is
/// `event_log_resumed` with the count (`lost`).
class EventLog {
 public:
  /// `path` "-": standard output. Throws Error (output) where the file cannot be opened.
  EventLog(const std::filesystem::path& path, std::function<void(const std::string&)> echo);
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  void emit(const char* event, const nlohmann::ordered_json& fields = nlohmann::ordered_json::object());
  /// Lines that went to standard error instead of the log, over the run.
  [[nodiscard]] std::uint64_t lost() const;

 private:
  std::string line(const char* event, const nlohmann::ordered_json& fields) const;
  bool put(const std::string& line);  // under m_: the whole line written, or the file as it was

  mutable std::mutex m_;
  std::filesystem::path path_;
  int fd_ = -1;
  bool own_ = false;
  long long size_ = 0;         // bytes of whole lines in the file
  std::uint64_t failing_ = 0;  // lines lost since the last one written
  std::uint64_t lost_ = 0;
  int error_ = 0;  // errno of the last line that could not be written
  std::function<void(const std::string&)> echo_;
  std::chrono::steady_clock::time_point t0_;
};

/// One part's files, written one by one into `dir` (created on the first). `rollback()` removes
/// what was written, and the folder where this made it.
class PartFolder {
 public:
  explicit PartFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}
  void write(const std::string& name, std::string_view bytes);
  void writeCloud(const std::string& name, const PointCloud& cloud);
  void rollback() noexcept;
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] const std::vector<std::string>& files() const { return files_; }

 private:
  std::filesystem::path make(const std::string& name);

  std::filesystem::path dir_;
  bool made_ = false, ready_ = false;
  std::vector<std::string> files_;
};

}  // namespace spraypath::detail
