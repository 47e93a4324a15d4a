#include "hal/fake/fake_sys.h"

#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace suelo::hal {

ssize_t FakeAttribute::read(void* buf, size_t len) {
    const size_t n = std::min(len, value_.size());
    std::memcpy(buf, value_.data(), n);
    return static_cast<ssize_t>(n);
}

ssize_t FakeAttribute::write(const void* buf, size_t len) {
    if (fail_err_) return fail_err_;
    value_.assign(static_cast<const char*>(buf), len);
    writes_.push_back(value_);
    return static_cast<ssize_t>(len);
}

FakeI2cDevNode::FakeI2cDevNode(I2cEmulator& bus)
    : bus_(bus), funcs_(I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL) {}

int FakeI2cDevNode::ioctl(unsigned long request, void* arg) {
    if (request == I2C_FUNCS) {
        *static_cast<unsigned long*>(arg) = funcs_;
        return 0;
    }
    if (request != I2C_RDWR) return -ENOTTY;
    ++rdwr_calls_;
    if (sequence_next_ < sequence_.size()) {
        const int err = sequence_[sequence_next_++];
        if (err) return err;
    }
    if (fail_count_ > 0) {
        --fail_count_;
        return fail_err_;
    }
    auto* data = static_cast<i2c_rdwr_ioctl_data*>(arg);
    if (data->nmsgs == 0 || data->nmsgs > 2) return -EINVAL;
    // The ST chips take "write sub-address, then read" as one transaction.
    const i2c_msg* w = nullptr;
    const i2c_msg* r = nullptr;
    for (uint32_t i = 0; i < data->nmsgs; ++i) {
        const i2c_msg& m = data->msgs[i];
        if (m.addr != data->msgs[0].addr) return -EINVAL;
        if (m.flags & I2C_M_RD) {
            r = &m;
        } else {
            if (r) return -EINVAL;  // write after read: not what the drivers do
            w = &m;
        }
    }
    const int res = bus_.transfer(static_cast<uint8_t>(data->msgs[0].addr), w ? w->buf : nullptr,
                                  w ? w->len : 0, r ? r->buf : nullptr, r ? r->len : 0);
    if (res < 0) return res == -ENXIO ? -EREMOTEIO : res;  // i2c-dev reports NACKs so
    return static_cast<int>(data->nmsgs);
}

ssize_t FakeTty::read(void* buf, size_t len) {
    if (input.empty()) return -EAGAIN;
    const size_t n = std::min(len, input.size());
    std::memcpy(buf, input.data(), n);
    input.erase(0, n);
    return static_cast<ssize_t>(n);
}

ssize_t FakeTty::write(const void* buf, size_t len) {
    output.append(static_cast<const char*>(buf), len);
    return static_cast<ssize_t>(len);
}

FakeNode* FakeSys::node(int fd) {
    auto it = fds_.find(fd);
    return it == fds_.end() ? nullptr : it->second.get();
}

int FakeSys::open(const char* path, int) {
    auto f = open_fail_.find(path);
    if (f != open_fail_.end() && f->second != 0) return f->second;
    auto it = nodes_.find(path);
    if (it == nodes_.end()) return -ENOENT;
    const int fd = next_fd_++;
    fds_[fd] = it->second;
    return fd;
}

int FakeSys::close(int fd) {
    auto it = fds_.find(fd);
    if (it == fds_.end()) return -EBADF;
    std::shared_ptr<FakeNode> n = it->second;
    fds_.erase(it);
    for (const auto& f : fds_)
        if (f.second == n) return 0;
    n->closed();
    return 0;
}

int FakeSys::ioctl(int fd, unsigned long request, void* arg) {
    FakeNode* n = node(fd);
    return n ? n->ioctl(request, arg) : -EBADF;
}

ssize_t FakeSys::read(int fd, void* buf, size_t len) {
    FakeNode* n = node(fd);
    return n ? n->read(buf, len) : -EBADF;
}

ssize_t FakeSys::write(int fd, const void* buf, size_t len) {
    FakeNode* n = node(fd);
    return n ? n->write(buf, len) : -EBADF;
}

int FakeSys::poll(struct pollfd* fds, nfds_t n, int) {
    int ready = 0;
    for (nfds_t i = 0; i < n; ++i) {
        FakeNode* nd = node(fds[i].fd);
        fds[i].revents = nd ? nd->poll_events(fds[i].events) : POLLNVAL;
        if (fds[i].revents) ++ready;
    }
    return ready;
}

void* FakeSys::mmap(size_t len, int, int, int fd, off_t offset) {
    auto it = fds_.find(fd);
    if (it == fds_.end()) return MAP_FAILED;
    void* p = it->second->mmap(len, offset);
    if (p != MAP_FAILED) maps_[p] = {len, it->second};
    return p;
}

int FakeSys::munmap(void* addr, size_t len) {
    auto it = maps_.find(addr);
    if (it == maps_.end() || it->second.first != len) return -EINVAL;
    maps_.erase(it);
    return 0;
}

int FakeSys::tcgetattr(int fd, struct termios* t) {
    FakeNode* n = node(fd);
    return n ? n->tcgetattr(t) : -EBADF;
}

int FakeSys::tcsetattr(int fd, int actions, const struct termios* t) {
    FakeNode* n = node(fd);
    return n ? n->tcsetattr(actions, t) : -EBADF;
}

}  // namespace suelo::hal
