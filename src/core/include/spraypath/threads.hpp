#pragma once
/// \file threads.hpp
/// How many threads a call's parallel regions use. OpenMP keeps its team size per thread (a
/// std::thread does not see what main set), so a stage that takes a thread count applies it for
/// the calling thread while it runs and gives the old one back after.

namespace spraypath {

/// From its construction to its end, the OpenMP regions the calling thread starts use `threads`
/// threads (0: as they would have). Only the calling thread is affected.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads);
  ~ScopedThreads();
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int before_ = 0;
};

/// The threads the calling thread's next OpenMP region would use (omp_get_max_threads()).
[[nodiscard]] int availableThreads();

}  // namespace spraypath
