#include "spraypath/threads.hpp"

#include <omp.h>

namespace spraypath {

ScopedThreads::ScopedThreads(int threads) {
  if (threads <= 0) return;
  before_ = omp_get_max_threads();
  omp_set_num_threads(threads);
}

ScopedThreads::~ScopedThreads() {
  if (before_ > 0) omp_set_num_threads(before_);
}

int availableThreads() { return omp_get_max_threads(); }

}  // namespace spraypath
