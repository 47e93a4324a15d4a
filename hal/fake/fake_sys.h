// An emulated kernel behind the Sys boundary: a table of device nodes by
// path, each answering read/write/ioctl/termios as the real driver would,
// with per-path open failures. The Linux backends run unmodified on it.
#pragma once

#include <poll.h>
#include <sys/mman.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hal/emu/i2c_emulator.h"
#include "hal/linux/sys.h"

namespace suelo::hal {

class FakeNode {
  public:
    virtual ~FakeNode() = default;
    virtual ssize_t read(void*, size_t) { return -EINVAL; }
    virtual ssize_t write(const void*, size_t) { return -EINVAL; }
    virtual int ioctl(unsigned long, void*) { return -ENOTTY; }
    virtual int tcgetattr(struct termios*) { return -ENOTTY; }
    virtual int tcsetattr(int, const struct termios*) { return -ENOTTY; }
    // mmap of this node (V4L2 buffers); MAP_FAILED when it has none there.
    virtual void* mmap(size_t, off_t) { return MAP_FAILED; }
    // poll(): which of `events` (and POLLERR/POLLHUP) are ready now.
    virtual short poll_events(short events) { return events & (POLLIN | POLLOUT); }
    // The last file descriptor on the node was closed.
    virtual void closed() {}
};

// A sysfs attribute: keeps what was written, optionally refuses writes.
class FakeAttribute final : public FakeNode {
  public:
    explicit FakeAttribute(std::string initial = "") : value_(std::move(initial)) {}
    ssize_t read(void* buf, size_t len) override;
    ssize_t write(const void* buf, size_t len) override;
    const std::string& value() const { return value_; }
    const std::vector<std::string>& writes() const { return writes_; }
    void fail_writes(int err) { fail_err_ = err; }

  private:
    std::string value_;
    std::vector<std::string> writes_;
    int fail_err_ = 0;
};

// /dev/i2c-N: I2C_FUNCS and I2C_RDWR, routed to the chips on a I2cEmulator.
class FakeI2cDevNode final : public FakeNode {
  public:
    explicit FakeI2cDevNode(I2cEmulator& bus);
    int ioctl(unsigned long request, void* arg) override;
    // The next n I2C_RDWR calls fail with err (e.g. -EIO, -ETIMEDOUT).
    void fail_next(int n, int err) {
        fail_count_ = n;
        fail_err_ = err;
    }
    // The next I2C_RDWR calls fail with these errors in turn (0: succeeds).
    void fail_sequence(std::vector<int> errs) {
        sequence_ = std::move(errs);
        sequence_next_ = 0;
    }
    void set_funcs(unsigned long funcs) { funcs_ = funcs; }
    uint64_t rdwr_calls() const { return rdwr_calls_; }

  private:
    I2cEmulator& bus_;
    unsigned long funcs_;
    int fail_count_ = 0;
    int fail_err_ = 0;
    std::vector<int> sequence_;
    size_t sequence_next_ = 0;
    uint64_t rdwr_calls_ = 0;
};

// A tty: remembers its termios settings and what was written to it.
class FakeTty final : public FakeNode {
  public:
    ssize_t read(void* buf, size_t len) override;
    ssize_t write(const void* buf, size_t len) override;
    int tcgetattr(struct termios* t) override {
        *t = termios_;
        return 0;
    }
    int tcsetattr(int, const struct termios* t) override {
        termios_ = *t;
        return 0;
    }
    const struct termios& settings() const { return termios_; }
    std::string output;  // bytes the program wrote
    std::string input;   // bytes waiting for the program to read

  private:
    struct termios termios_ {};
};

class FakeSys final : public Sys {
  public:
    void add(const std::string& path, std::shared_ptr<FakeNode> node) { nodes_[path] = node; }
    void remove(const std::string& path) { nodes_.erase(path); }
    // open() of path fails with err (e.g. -EACCES) until cleared with 0.
    void fail_open(const std::string& path, int err) { open_fail_[path] = err; }
    size_t open_fds() const { return fds_.size(); }
    size_t mappings() const { return maps_.size(); }

    int open(const char* path, int flags) override;
    int close(int fd) override;
    int ioctl(int fd, unsigned long request, void* arg) override;
    ssize_t read(int fd, void* buf, size_t len) override;
    ssize_t write(int fd, const void* buf, size_t len) override;
    int poll(struct pollfd* fds, nfds_t n, int timeout_ms) override;
    void* mmap(size_t len, int prot, int flags, int fd, off_t offset) override;
    int munmap(void* addr, size_t len) override;
    int tcgetattr(int fd, struct termios* t) override;
    int tcsetattr(int fd, int actions, const struct termios* t) override;
    int socket(int, int, int) override { return -EAFNOSUPPORT; }
    int bind(int, const struct sockaddr*, socklen_t) override { return -EBADF; }
    int getsockname(int, struct sockaddr*, socklen_t*) override { return -EBADF; }
    ssize_t sendto(int, const void*, size_t, int, const struct sockaddr*, socklen_t) override {
        return -EBADF;
    }
    ssize_t recvfrom(int, void*, size_t, int, struct sockaddr*, socklen_t*) override {
        return -EBADF;
    }

  private:
    FakeNode* node(int fd);
    std::map<std::string, std::shared_ptr<FakeNode>> nodes_;
    std::map<std::string, int> open_fail_;
    std::map<int, std::shared_ptr<FakeNode>> fds_;
    std::map<void*, std::pair<size_t, std::shared_ptr<FakeNode>>> maps_;
    int next_fd_ = 3;
};

}  // namespace suelo::hal
