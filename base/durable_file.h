// Every file suelo writes (trajectories, plots, maps, mosaics, the sweep's
// tables, the configuration) goes through here, so that:
// - where it goes is checked before the work starts: absent (in a writable
//   directory) or a regular file; a directory, FIFO, device or socket is
//   refused, never replaced (rename(2) over /dev/null as root turns it into
//   a regular file);
// - it is written to a new temporary beside the target (created O_EXCL: a
//   symlink planted there is never followed), flushed, fsynced, renamed over
//   the target and the directory fsynced: a crash, a full disk or a failed
//   run leaves the old file whole, never half of the new one.
// Start-up and shut-down only (it allocates and does file I/O).
#pragma once

#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>

namespace suelo {

// A FILE* that closes itself (for the files this module does not write:
// a stream to /dev/null, a file read by a library).
struct FileCloser {
    void operator()(FILE* f) const {
        if (f) std::fclose(f);
    }
};
using FilePtr = std::unique_ptr<FILE, FileCloser>;

// Whether `path` may be written: true when it is absent (and its directory
// exists and is writable) or a regular file; false with error =
// "path: reason" (a directory, a FIFO, a character device, an empty path).
bool check_output_path(const std::string& path, std::string& error);

// Whether two output paths name the same file however they are spelled
// (./o.tum and o.tum, a/../o.tum): their directories resolved, the names
// compared.
bool same_output(const std::string& a, const std::string& b);

// The same for an output directory (suelo record --out, sweep --out):
// absent (its parent writable) or a directory.
bool check_output_directory(const std::string& path, std::string& error);

// A file written durably; destroyed before commit() (an error path, an
// exception), the temporary is removed and the target left as it was.
class DurableFile {
  public:
    DurableFile() = default;
    ~DurableFile();
    DurableFile(const DurableFile&) = delete;
    DurableFile& operator=(const DurableFile&) = delete;

    // check_output_path, then a new temporary beside `path`. False with
    // error ("path: reason").
    bool open(const std::string& path, std::string& error);
    // Where to write, between open() and commit().
    FILE* stream() const { return f_; }
    // Flushed, fsynced, renamed over the target, the directory fsynced.
    // False with error (the temporary removed, the target untouched),
    // also when a write to stream() failed before.
    bool commit(std::string& error);
    // Removes the temporary; the target stays as it was.
    void abandon();
    const std::string& path() const { return path_; }
    const std::string& temporary() const { return tmp_; }

  private:
    FILE* f_ = nullptr;
    std::string path_, tmp_;
};

// `n` bytes as the whole new content of `path`, durably. False with error.
bool write_file_durably(const std::string& path, const void* data, size_t n, std::string& error);

// The directory a file at `path` is created in ("." for a bare name).
std::string directory_of(const std::string& path);

}  // namespace suelo
