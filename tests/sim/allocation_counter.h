// Heap allocations so far in this test executable (allocation_counter.cc replaces the global
// operator new to count them), for checks that a loop allocates nothing.
#pragma once

namespace pickplace::testing {

long AllocationCount();

}  // namespace pickplace::testing
