#include "tests/support/alloc_counter.h"

#include <atomic>
#include <cstdlib>
#include <new>

// GCC cannot see that these replacements pair malloc with free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(size_t n) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, size_t) noexcept {
    std::free(p);
}

namespace suelo::test {

long allocations() {
    return g_allocations.load(std::memory_order_relaxed);
}

bool allocation_counter_works() {
    const long before = allocations();
    void* probe = ::operator new(16);  // a call, which the compiler may not elide
    ::operator delete(probe);
    return allocations() - before == 1;
}

}  // namespace suelo::test
