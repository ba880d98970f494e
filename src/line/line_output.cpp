#include "line_output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"

namespace spraypath::detail {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

EventLog::EventLog(const fs::path& path, std::function<void(const std::string&)> echo)
    : path_(path), echo_(std::move(echo)), t0_(std::chrono::steady_clock::now()) {
  if (path == "-") {
    fd_ = STDOUT_FILENO;
    return;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw Error(ErrorKind::output, fmt::format("line: cannot write the event log {} ({})", path.string(), std::strerror(errno)));
  own_ = true;
}

EventLog::~EventLog() {
  if (own_) ::close(fd_);
}

std::string EventLog::line(const char* event, const ojson& fields) const {
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
  ojson j;
  j["t_ms"] = std::round(ms * 1000) / 1000;
  j["event"] = event;
  for (const auto& [k, v] : fields.items()) j[k] = v;
  return j.dump();
}

bool EventLog::put(const std::string& text) {
  const std::string whole = text + '\n';
  std::size_t done = 0;
  while (done < whole.size()) {
    const ssize_t n = ::write(fd_, whole.data() + done, whole.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error_ = n < 0 ? errno : ENOSPC;
      if (own_ && done > 0) {  // cut the broken line back out: the log stays one object per line
        const int rc = ::ftruncate(fd_, static_cast<off_t>(size_));
        (void)rc;  // a device (/dev/full) cannot be cut: nothing of the line is in it anyway
      }
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  size_ += static_cast<long long>(whole.size());
  return true;
}

void EventLog::emit(const char* event, const ojson& fields) {
  const std::string text = line(event, fields);
  const std::lock_guard lock(m_);
  bool ok = true;
  if (failing_ > 0) {
    ok = put(line("event_log_resumed", {{"lost", failing_}, {"note", "those lines went to standard error"}}));
    if (ok) failing_ = 0;
  }
  ok = ok && put(text);
  if (!ok) {
    if (failing_++ == 0)
      fmt::print(stderr, "spraypath: line: cannot write the event log {} ({}); its lines go to standard error until it can\n",
                 path_.string(), std::strerror(error_));
    fmt::print(stderr, "{}\n", text);
    std::fflush(stderr);
    ++lost_;
  }
  if (echo_) echo_(text);
}

std::uint64_t EventLog::lost() const {
  const std::lock_guard lock(m_);
  return lost_;
}

fs::path PartFolder::make(const std::string& name) {
  if (!ready_) {
    std::error_code ec;
    made_ = fs::create_directories(dir_, ec);
    if (ec || !fs::is_directory(dir_))
      throw Error(ErrorKind::output, fmt::format("cannot make the part's folder {}: {}", dir_.string(),
                                                 ec ? ec.message() : "a file of that name is in the way"));
    ready_ = true;
  }
  return dir_ / name;
}

void PartFolder::write(const std::string& name, std::string_view bytes) {
  writeFileAtomic(make(name), bytes);
  files_.push_back(name);
}

void PartFolder::writeCloud(const std::string& name, const PointCloud& cloud) {
  spraypath::writeCloud(make(name), cloud);
  files_.push_back(name);
}

void PartFolder::rollback() noexcept {
  std::error_code ec;
  for (const std::string& f : files_) fs::remove(dir_ / f, ec);
  if (made_) fs::remove(dir_, ec);  // only where empty: nothing of anybody else's goes
  files_.clear();
}

}  // namespace spraypath::detail
