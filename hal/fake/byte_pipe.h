// Byte pipes: two connected ByteStream ends with bounded buffers, like a
// null-modem cable, with fault injection (a write error, a short sink).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>

#include "hal/byte_stream.h"

namespace suelo::hal {

class BytePipe {
  public:
    explicit BytePipe(size_t capacity = 4096);
    ~BytePipe();
    ByteStream& a();
    ByteStream& b();
    // The next write on end a (or b) fails with err.
    void fail_next_write_a(int err);
    void fail_next_write_b(int err);

  private:
    struct Buffer {
        std::deque<uint8_t> bytes;
        size_t capacity;
    };
    class End;
    Buffer ab_;
    Buffer ba_;
    std::unique_ptr<End> a_;
    std::unique_ptr<End> b_;
};

}  // namespace suelo::hal
