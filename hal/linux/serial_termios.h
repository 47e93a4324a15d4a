// A serial port in raw mode (8N1, no flow control, non-blocking), e.g. the
// pose stream on /dev/ttyS1 at 115200.
#pragma once

#include <string>

#include "hal/byte_stream.h"
#include "hal/linux/sys.h"

namespace suelo::hal {

// termios speed constant for a baud rate, or 0 if unsupported.
speed_t baud_to_speed(unsigned baud);

class TermiosSerial final : public ByteStream {
  public:
    TermiosSerial(Sys& sys, std::string path, unsigned baud);
    ~TermiosSerial() override;
    TermiosSerial(const TermiosSerial&) = delete;
    TermiosSerial& operator=(const TermiosSerial&) = delete;

    int open();  // 0 or a negative errno (logged)
    ssize_t read(uint8_t* buf, size_t len) override;
    ssize_t write(const uint8_t* buf, size_t len) override;

  private:
    Sys& sys_;
    std::string path_;
    unsigned baud_;
    int fd_ = -1;
};

}  // namespace suelo::hal
