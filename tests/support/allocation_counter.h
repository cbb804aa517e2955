#pragma once
// Counts heap allocations made by this thread, through a replaced global operator new and
// malloc hooks, so tests can prove that real-time code allocates nothing:
//
//   vfkit::testing::AllocationScope scope;
//   controller.step(q, f, dq);
//   EXPECT_EQ(scope.allocations(), 0);
//
// Link the `vfkit_test_support` target to use it.

#include <cstddef>

namespace vfkit::testing {

/// Allocations (operator new, malloc, calloc, realloc) by this thread since the process began.
std::size_t allocation_count() noexcept;

/// Allocations by this thread during the scope's lifetime.
class AllocationScope {
 public:
  AllocationScope() noexcept : start_(allocation_count()) {}
  std::size_t allocations() const noexcept { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace vfkit::testing
