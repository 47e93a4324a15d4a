// Two connected Datagram ends in memory (a loopback "network"), with a bounded
// queue per direction and the ability to drop or corrupt the next datagram.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "hal/datagram.h"

namespace suelo::hal {

class LoopbackLink {
  public:
    explicit LoopbackLink(size_t queue_limit = 64);
    Datagram& a() { return a_; }
    Datagram& b() { return b_; }
    void drop_next() { drop_next_ = true; }

  private:
    using Queue = std::deque<std::vector<uint8_t>>;
    class End final : public Datagram {
      public:
        End(LoopbackLink& link, Queue& out, Queue& in, Endpoint self)
            : link_(link), out_(out), in_(in), self_(self) {}
        ssize_t send(const uint8_t* buf, size_t len) override;
        ssize_t receive(uint8_t* buf, size_t len, Endpoint* from) override;

      private:
        LoopbackLink& link_;
        Queue& out_;
        Queue& in_;
        Endpoint self_;
    };
    size_t limit_;
    bool drop_next_ = false;
    Queue ab_;
    Queue ba_;
    End a_;
    End b_;
};

}  // namespace suelo::hal
