#include "spraypath/line_source.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>

#include "spraypath/error.hpp"

namespace spraypath {

void SourceOptions::validate() const {
  if (kind == Kind::file && path.empty()) throw Error(ErrorKind::usage, "line source: a file source needs a path");
  if (kind == Kind::tcp) {
    if (host.empty()) throw Error(ErrorKind::usage, "line source: a tcp source needs a host (e.g. 127.0.0.1)");
    if (port < (listen ? 0 : 1) || port > 65535)
      throw Error(ErrorKind::usage, fmt::format("line source: tcp port must be in [{}, 65535], got {}", listen ? 0 : 1, port));
    if (!(reconnect_interval_s > 0) || !std::isfinite(reconnect_interval_s))
      throw Error(ErrorKind::usage, fmt::format("line source: reconnect interval must be > 0 s, got {}", reconnect_interval_s));
  }
}

namespace {
constexpr std::size_t kChunk = 1 << 20;

void closeFd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Waits for `fd` to be readable; false on timeout or an interrupted wait.
bool readable(int fd, std::chrono::milliseconds wait) {
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(wait.count()));
  return r > 0;
}

sockaddr_in resolve(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || !res)
    throw Error(ErrorKind::usage, fmt::format("line source: cannot resolve host '{}': {}", host, ::gai_strerror(rc)));
  sockaddr_in a{};
  std::memcpy(&a, res->ai_addr, sizeof a);
  ::freeaddrinfo(res);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}
}  // namespace

struct ByteSource::Impl {
  SourceOptions o;
  int fd = -1;         // the stream being read
  int listen_fd = -1;  // tcp listen
  int bound_port = 0;
  bool ended = false;
  bool ever_connected = false;
  std::chrono::steady_clock::time_point next_attempt{};

  ~Impl() {
    closeFd(fd);
    closeFd(listen_fd);
  }

  // One non-blocking connection attempt that waits at most `wait`.
  bool tryConnect(std::chrono::milliseconds wait) {
    const auto now = std::chrono::steady_clock::now();
    if (now < next_attempt) {
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(next_attempt - now, wait));
      return false;
    }
    next_attempt = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(o.reconnect_interval_s));
    const sockaddr_in a = resolve(o.host, o.port);
    int s = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (s < 0) return false;
    int rc = ::connect(s, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{s, POLLOUT, 0};
      if (::poll(&p, 1, static_cast<int>(wait.count())) > 0) {
        int err = 0;
        socklen_t len = sizeof err;
        ::getsockopt(s, SOL_SOCKET, SO_ERROR, &err, &len);
        rc = err == 0 ? 0 : -1;
      }
    }
    if (rc != 0) {
      ::close(s);
      return false;
    }
    fd = s;
    return true;
  }

  void openListener() {
    const sockaddr_in a = resolve(o.host, o.port);
    listen_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd < 0) throw Error(ErrorKind::usage, fmt::format("line source: socket: {}", std::strerror(errno)));
    const int one = 1;
    ::setsockopt(listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(listen_fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(listen_fd, 1) != 0) {
      const std::string why = std::strerror(errno);
      closeFd(listen_fd);
      throw Error(ErrorKind::usage, fmt::format("line source: cannot listen on {}:{}: {}", o.host, o.port, why));
    }
    sockaddr_in got{};
    socklen_t len = sizeof got;
    ::getsockname(listen_fd, reinterpret_cast<sockaddr*>(&got), &len);
    bound_port = ntohs(got.sin_port);
  }
};

ByteSource::ByteSource(const SourceOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  impl_->o = options;
  impl_->bound_port = options.port;
  switch (options.kind) {
    case SourceOptions::Kind::file:
      impl_->fd = ::open(options.path.c_str(), O_RDONLY | O_CLOEXEC);
      if (impl_->fd < 0)
        throw Error(ErrorKind::bad_input,
                    fmt::format("line source: cannot open {}: {}", options.path.string(), std::strerror(errno)));
      break;
    case SourceOptions::Kind::stdin_stream:
      impl_->fd = ::dup(0);
      break;
    case SourceOptions::Kind::tcp:
      if (options.listen)
        impl_->openListener();
      else
        resolve(options.host, options.port);  // a bad host is a usage error now, not a silent retry loop
      break;
  }
}

ByteSource::~ByteSource() = default;

ReadStatus ByteSource::read(std::string& out, std::chrono::milliseconds wait) {
  Impl& s = *impl_;
  if (s.ended) return ReadStatus::end;
  const bool tcp = s.o.kind == SourceOptions::Kind::tcp;
  if (tcp && s.fd < 0) {
    if (s.ever_connected && !s.o.reconnect) return s.ended = true, ReadStatus::end;
    bool made = false;
    if (s.o.listen) {
      if (readable(s.listen_fd, wait)) {
        s.fd = ::accept4(s.listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
        made = s.fd >= 0;
      }
    } else {
      made = s.tryConnect(wait);
    }
    if (!made) return ReadStatus::timeout;
    s.ever_connected = true;
    return ReadStatus::connected;
  }
  if (s.o.kind != SourceOptions::Kind::file && !readable(s.fd, wait)) return ReadStatus::timeout;
  const std::size_t old = out.size();
  out.resize(old + kChunk);
  const ssize_t n = ::read(s.fd, out.data() + old, kChunk);
  out.resize(old + static_cast<std::size_t>(std::max<ssize_t>(n, 0)));
  if (n > 0) return ReadStatus::data;
  if (n < 0 && (errno == EINTR || errno == EAGAIN)) return ReadStatus::timeout;
  closeFd(s.fd);  // end of file, or the peer closed or reset the connection
  if (tcp && s.o.reconnect) return ReadStatus::disconnected;
  s.ended = true;
  return tcp ? ReadStatus::disconnected : ReadStatus::end;
}

std::string ByteSource::describe() const {
  const auto& o = impl_->o;
  switch (o.kind) {
    case SourceOptions::Kind::file:
      return "file " + o.path.string();
    case SourceOptions::Kind::stdin_stream:
      return "stdin";
    case SourceOptions::Kind::tcp:
      break;
  }
  return fmt::format("{}{}:{}", o.listen ? "tcp listen " : "tcp://", o.host, port());
}

int ByteSource::port() const noexcept { return impl_->bound_port; }

ByteSink::ByteSink(const std::string& host, int port, std::chrono::milliseconds patience, std::chrono::milliseconds retry) {
  if (port < 1 || port > 65535) throw Error(ErrorKind::usage, fmt::format("tcp port must be in [1, 65535], got {}", port));
  const sockaddr_in a = resolve(host, port);
  const auto until = std::chrono::steady_clock::now() + patience;
  while (true) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ >= 0 && ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) break;
    closeFd(fd_);
    if (std::chrono::steady_clock::now() >= until)
      throw Error(ErrorKind::output, fmt::format("cannot connect to {}:{}: {}", host, port, std::strerror(errno)));
    std::this_thread::sleep_for(retry);
  }
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

ByteSink::~ByteSink() { closeFd(fd_); }

bool ByteSink::send(std::string_view bytes) {
  for (std::size_t at = 0; at < bytes.size();) {
    const ssize_t n = ::send(fd_, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    at += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace spraypath
