// A thread count applied for the calling thread only, and given back after.
#include <gtest/gtest.h>
#include <omp.h>

#include <thread>

#include "spraypath/threads.hpp"

namespace sp = spraypath;

TEST(Threads, AppliedForTheCallingThreadOnlyAndGivenBack) {
  const int before = sp::availableThreads();
  {
    const sp::ScopedThreads one(1);
    EXPECT_EQ(sp::availableThreads(), 1);
    int team = 0;
#pragma omp parallel
    {
#pragma omp single
      team = omp_get_num_threads();
    }
    EXPECT_EQ(team, 1) << "a region the calling thread starts uses the count";
    {
      const sp::ScopedThreads three(3);
      EXPECT_EQ(sp::availableThreads(), 3);
    }
    EXPECT_EQ(sp::availableThreads(), 1) << "scopes nest";
    int other = 0;
    std::thread([&] { other = sp::availableThreads(); }).join();
    EXPECT_EQ(other, before) << "another thread keeps its own count";
  }
  EXPECT_EQ(sp::availableThreads(), before);
  {
    const sp::ScopedThreads none(0);
    EXPECT_EQ(sp::availableThreads(), before) << "0 leaves the count as it was";
  }
}
