#include "hal/fake/byte_pipe.h"

namespace suelo::hal {

class BytePipe::End final : public ByteStream {
  public:
    End(Buffer& out, Buffer& in) : out_(out), in_(in) {}
    ssize_t read(uint8_t* buf, size_t len) override {
        size_t n = 0;
        while (n < len && !in_.bytes.empty()) {
            buf[n++] = in_.bytes.front();
            in_.bytes.pop_front();
        }
        return static_cast<ssize_t>(n);
    }
    ssize_t write(const uint8_t* buf, size_t len) override {
        if (fail_err_ != 0) {
            const int err = fail_err_;
            fail_err_ = 0;
            return err;
        }
        size_t n = 0;
        while (n < len && out_.bytes.size() < out_.capacity)
            out_.bytes.push_back(buf[n++]);
        return static_cast<ssize_t>(n);
    }
    int fail_err_ = 0;

  private:
    Buffer& out_;
    Buffer& in_;
};

BytePipe::BytePipe(size_t capacity)
    : ab_{{}, capacity},
      ba_{{}, capacity},
      a_(std::make_unique<End>(ab_, ba_)),
      b_(std::make_unique<End>(ba_, ab_)) {}

BytePipe::~BytePipe() = default;
ByteStream& BytePipe::a() {
    return *a_;
}
ByteStream& BytePipe::b() {
    return *b_;
}

void BytePipe::fail_next_write_a(int err) {
    a_->fail_err_ = err;
}
void BytePipe::fail_next_write_b(int err) {
    b_->fail_err_ = err;
}

}  // namespace suelo::hal
