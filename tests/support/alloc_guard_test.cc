// Self-test of the allocation guard: it must catch allocations of every kind,
// and it must not raise a false alarm on allocation-free code.
#include "alloc_guard.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

namespace {

using stride::test::AllocGuard;

TEST(AllocGuard, HooksAreActive) { EXPECT_TRUE(stride::test::alloc_hooks_active()); }

TEST(AllocGuard, CatchesOperatorNew) {
  AllocGuard guard;
  auto p = std::make_unique<int>(42);
  EXPECT_EQ(*p, 42);
  EXPECT_GE(guard.allocations(), 1u);
}

TEST(AllocGuard, CatchesContainerGrowth) {
  AllocGuard guard;
  std::vector<double> v;
  for (int i = 0; i < 100; ++i) v.push_back(i);
  EXPECT_GE(guard.allocations(), 1u);
}

TEST(AllocGuard, CatchesMalloc) {
  AllocGuard guard;
  void* volatile p = std::malloc(64);
  std::free(p);
  EXPECT_EQ(guard.allocations(), 1u);
  EXPECT_EQ(guard.frees(), 1u);
}

TEST(AllocGuard, CatchesStringBeyondSso) {
  AllocGuard guard;
  std::string s(200, 'x');
  EXPECT_EQ(s.size(), 200u);
  EXPECT_GE(guard.allocations(), 1u);
}

TEST(AllocGuard, NoFalseAlarmOnStackWork) {
  std::array<double, 256> a{};
  AllocGuard guard;
  double sum = 0.0;
  for (int rep = 0; rep < 10000; ++rep) {
    std::iota(a.begin(), a.end(), static_cast<double>(rep));
    sum += std::accumulate(a.begin(), a.end(), 0.0);
  }
  EXPECT_GT(sum, 0.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(guard.frees(), 0u);
}

TEST(AllocGuard, IgnoresOtherThreads) {
  std::thread worker;
  {
    // Start the thread outside the guard (thread creation allocates).
    worker = std::thread([] {
      std::vector<int> v(1000, 1);
      (void)v;
    });
    AllocGuard guard;
    worker.join();
    EXPECT_EQ(guard.allocations(), 0u);
  }
}

TEST(AllocGuard, Nested) {
  AllocGuard outer;
  {
    AllocGuard inner;
    auto p = std::make_unique<double>(1.0);
    EXPECT_EQ(inner.allocations(), 1u);
  }
  EXPECT_EQ(outer.allocations(), 1u);
}

}  // namespace
