// Counts global operator new calls in the test binary (definitions in alloc_counter.cpp).
#pragma once

#include <cstddef>

namespace ev4wd::seed001::test {
std::size_t allocation_count();
}  // namespace ev4wd::seed001::test
