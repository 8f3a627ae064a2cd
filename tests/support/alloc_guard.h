#pragma once
/// @file
/// Heap-allocation guard for tests: proves the "no heap on the control path"
/// contract (STYLE.md, after Drake's LimitMalloc).
///
/// Every test executable links alloc_guard.cc, which replaces the global
/// operator new/delete family and interposes malloc/calloc/realloc/free (or,
/// under ASan/TSan, installs the sanitizer allocator hooks). While an
/// AllocGuard is alive on a thread, every allocation made *by that thread* is
/// counted; allocations by other threads (gtest, loggers) are not.
///
///   stride::test::AllocGuard guard;
///   for (int i = 0; i < 10000; ++i) cycle.step(...);
///   EXPECT_EQ(guard.allocations(), 0u);

#include <cstddef>
#include <cstdint>

namespace stride::test {

/// Counts heap allocations on the current thread during its lifetime. Nestable.
class AllocGuard {
 public:
  AllocGuard() noexcept;
  ~AllocGuard();
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;

  /// Allocations (malloc, calloc, realloc, operator new of any form) since construction.
  [[nodiscard]] std::uint64_t allocations() const noexcept;
  /// Frees (free, operator delete) since construction.
  [[nodiscard]] std::uint64_t frees() const noexcept;

 private:
  std::uint64_t alloc_start_;
  std::uint64_t free_start_;
};

/// True when the hooks are live in this executable (false would mean the guard
/// cannot see allocations; the self-test fails in that case).
[[nodiscard]] bool alloc_hooks_active() noexcept;

}  // namespace stride::test
