#include "hal/fake/loopback_datagram.h"

#include <algorithm>
#include <cerrno>

namespace suelo::hal {

LoopbackLink::LoopbackLink(size_t queue_limit)
    : limit_(queue_limit),
      a_(*this, ab_, ba_, Endpoint{0x7f000001, 14550}),
      b_(*this, ba_, ab_, Endpoint{0x7f000001, 14551}) {}

ssize_t LoopbackLink::End::send(const uint8_t* buf, size_t len) {
    if (link_.drop_next_) {  // lost on the wire: the sender cannot tell
        link_.drop_next_ = false;
        return static_cast<ssize_t>(len);
    }
    if (out_.size() >= link_.limit_) return -EAGAIN;
    out_.emplace_back(buf, buf + len);
    return static_cast<ssize_t>(len);
}

ssize_t LoopbackLink::End::receive(uint8_t* buf, size_t len, Endpoint* from) {
    if (in_.empty()) return -EAGAIN;
    const std::vector<uint8_t>& d = in_.front();
    const size_t n = std::min(len, d.size());
    std::copy(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n), buf);
    in_.pop_front();
    if (from) *from = (this == &link_.a_) ? link_.b_.self_ : link_.a_.self_;
    return static_cast<ssize_t>(n);
}

}  // namespace suelo::hal
