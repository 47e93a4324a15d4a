// Lock-free single-producer / single-consumer ring.
//
// One thread pushes, one thread pops; nothing else touches the ring. Storage
// is a fixed array sized at compile time (power of two), so the ring never
// allocates. Head and tail are free-running counters: the producer publishes
// an element with a release store of head_, the consumer frees a slot with a
// release store of tail_, and each side reads the other's counter with
// acquire. Each side also caches the other's counter so the common case
// touches only its own cache line.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace suelo {

template <typename T, size_t Capacity>
class SpscRing {
    static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                  "SpscRing capacity must be a power of two");
    static_assert(std::is_trivially_copyable_v<T>, "SpscRing holds plain samples copied by value");

  public:
    SpscRing() = default;
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    static constexpr size_t capacity() { return Capacity; }

    // Producer side. Returns false (and counts the drop) when full.
    bool push(const T& value) {
        const uint64_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_cache_ == Capacity) {
            tail_cache_ = tail_.load(std::memory_order_acquire);
            if (head - tail_cache_ == Capacity) {
                dropped_.fetch_add(1, std::memory_order_relaxed);
                return false;
            }
        }
        slots_[head & kMask] = value;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    // Consumer side. Returns false when empty.
    bool pop(T& out) {
        const uint64_t tail = tail_.load(std::memory_order_relaxed);
        if (tail == head_cache_) {
            head_cache_ = head_.load(std::memory_order_acquire);
            if (tail == head_cache_) return false;
        }
        out = slots_[tail & kMask];
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

    // Consumer side: drop everything but the newest element (for "latest
    // value" consumers such as telemetry). Returns false when empty.
    bool pop_latest(T& out) {
        bool any = false;
        while (pop(out))
            any = true;
        return any;
    }

    // Either side; a snapshot that may be stale by the time it is used.
    size_t size() const {
        const uint64_t head = head_.load(std::memory_order_acquire);
        const uint64_t tail = tail_.load(std::memory_order_acquire);
        return static_cast<size_t>(head - tail);
    }
    bool empty() const { return size() == 0; }
    uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
    uint64_t pushed() const { return head_.load(std::memory_order_relaxed); }

  private:
    static constexpr uint64_t kMask = Capacity - 1;
    static constexpr size_t kCacheLine = 64;

    alignas(kCacheLine) std::atomic<uint64_t> head_{0};  // written by the producer
    uint64_t tail_cache_ = 0;                            // producer's view of tail_
    std::atomic<uint64_t> dropped_{0};
    alignas(kCacheLine) std::atomic<uint64_t> tail_{0};  // written by the consumer
    uint64_t head_cache_ = 0;                            // consumer's view of head_
    alignas(kCacheLine) std::array<T, Capacity> slots_{};
};

}  // namespace suelo
