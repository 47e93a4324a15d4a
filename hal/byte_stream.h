// A byte stream (serial port). Never blocks: read and write return what they
// could move now.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace suelo::hal {

class ByteStream {
  public:
    virtual ~ByteStream() = default;
    // Bytes read (0 when nothing is waiting) or a negative errno.
    virtual ssize_t read(uint8_t* buf, size_t len) = 0;
    // Bytes accepted (possibly fewer than len when the sink is full) or a
    // negative errno.
    virtual ssize_t write(const uint8_t* buf, size_t len) = 0;
};

}  // namespace suelo::hal
