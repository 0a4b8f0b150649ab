// Counts heap allocations in a test executable: global operator new and glibc's malloc family (Eigen calls malloc
// directly for dynamic storage). Link the object library ev4wd_test_alloc_counter into a test executable of its
// own: it replaces the allocation functions for the whole executable.
#pragma once

#include <cstddef>

namespace ev4wd::testing {
/// Allocations in the whole process so far.
std::size_t allocation_count();
/// Allocations made by the calling thread so far (DDS tests: Cyclone's own threads allocate freely).
std::size_t thread_allocation_count();
}  // namespace ev4wd::testing
