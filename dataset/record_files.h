// What the recorder's writer thread does to the file system, behind a
// narrow interface so that its tests can fill a disk (a partial write, then
// ENOSPC) without one. Failures return -errno.
//
// IndexFile is an append-only CSV over it: rows are buffered (64 KiB,
// allocated at open) and written by flush(); a flush that fails part-way
// truncates the file back to its last whole row, so a reader never sees
// half a row, and keeps the rows it could not write (unwritten()).
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace suelo {

class FileWriter {
  public:
    virtual ~FileWriter() = default;
    // A new (or emptied) file, appended to (so writes after a truncate go
    // to the new end): a descriptor, or -errno.
    virtual int create(const char* path) = 0;
    // Bytes written (possibly fewer than len), or -errno.
    virtual ssize_t write(int fd, const void* buf, size_t len) = 0;
    virtual int truncate(int fd, off_t len) = 0;
    virtual int sync(int fd) = 0;  // data to the device
    virtual int close(int fd) = 0;
    virtual int remove(const char* path) = 0;
};

// The real file system.
FileWriter& linux_file_writer();

// Writes all of buf, looping on partial writes. 0, or -errno (-ENOSPC when
// the device is full); `written` says how far it got.
int write_all(FileWriter& fs, int fd, const void* buf, size_t len, size_t& written);

class IndexFile {
  public:
    static constexpr size_t kBufferBytes = 64 * 1024;

    IndexFile() = default;
    ~IndexFile();
    IndexFile(const IndexFile&) = delete;
    IndexFile& operator=(const IndexFile&) = delete;

    int open(FileWriter& fs, const std::string& path);
    bool is_open() const { return fd_ >= 0; }
    const std::string& path() const { return path_; }
    // Buffers one row (with its newline); flushes first when the buffer is
    // full. 0, or the flush's -errno.
    int append(const char* row, size_t len);
    // Writes the buffered rows. 0, or -errno with the file cut back to its
    // last whole row and the rest left in unwritten().
    int flush();
    // flush(), then the data to the device.
    int sync();
    int close();
    std::string unwritten() const { return std::string(buf_.data(), len_); }
    // Forgets the unwritten rows (their frames are gone).
    void discard() { len_ = 0; }

  private:
    FileWriter* fs_ = nullptr;
    int fd_ = -1;
    std::string path_;
    std::vector<char> buf_;
    size_t len_ = 0;  // buffered
    off_t size_ = 0;  // whole rows in the file
};

}  // namespace suelo
