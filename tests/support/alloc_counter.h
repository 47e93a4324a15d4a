// Counts every allocation made through operator new in a test binary (the
// replacement lives in alloc_counter.cpp, linked into every test), so tests
// can check that real-time paths allocate nothing.
#pragma once

namespace suelo::test {

long allocations();
// True when the counter sees an allocation made now (so a zero means something).
bool allocation_counter_works();

}  // namespace suelo::test
