#include "base/durable_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "base/input_file.h"

namespace suelo {
namespace {

std::string why_errno(const std::string& path, const char* what, int e) {
    return path + ": " + what + ": " + std::strerror(e);
}

// A name beside `path` no one else uses: the process id and a counter; the
// O_EXCL open below refuses one that exists (a file, a planted symlink).
std::string temporary_name(const std::string& path) {
    static std::atomic<unsigned> counter{0};
    return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

void sync_directory(const std::string& path) {
    const int fd = ::open(directory_of(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

}  // namespace

std::string directory_of(const std::string& path) {
    const size_t slash = path.rfind('/');
    return slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
}

// Whether a file can be made in `dir`, by making one (O_EXCL, removed at
// once): access(2) says yes for root in /proc, where nothing can be made,
// and the work would be lost at its end. 0, or the errno.
static int probe_creatable(const std::string& dir) {
    static unsigned counter = 0;
    for (int attempt = 0; attempt < 100; ++attempt) {
        const std::string probe =
            dir + "/.suelo-check-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
        const int fd =
            ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
        if (fd >= 0) {
            ::close(fd);
            ::unlink(probe.c_str());
            return 0;
        }
        if (errno != EEXIST) return errno;
    }
    return EEXIST;
}

namespace {

std::string resolved_output(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    char* dir = ::realpath(directory_of(path).c_str(), nullptr);
    if (!dir) return path;  // no such directory: refused by check_output_path
    std::string out = std::string(dir) + "/" + name;
    std::free(dir);
    return out;
}

}  // namespace

bool same_output(const std::string& a, const std::string& b) {
    return a == b || resolved_output(a) == resolved_output(b);
}

bool check_output_path(const std::string& path, std::string& error) {
    if (path.empty()) return error = "an empty path is no output file", false;
    // stat follows a symlink: what the name leads to is what was meant. A
    // symlink itself is replaced by the rename, never written through.
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
        if (!S_ISREG(st.st_mode))
            return error = path + ": cannot write: " + file_type_name(st.st_mode) +
                           ", not a regular file (an output never replaces one)",
                   false;
    } else if (errno != ENOENT) {
        return error = why_errno(path, "cannot write", errno), false;
    }
    // Absent or a regular file: the temporary is made beside it.
    const std::string dir = directory_of(path);
    if (::stat(dir.c_str(), &st) != 0)
        return error = why_errno(path, ("cannot write: its directory " + dir).c_str(), errno),
               false;
    if (!S_ISDIR(st.st_mode))
        return error = path + ": cannot write: " + dir + " is not a directory", false;
    if (const int e = probe_creatable(dir); e != 0)
        return error = why_errno(path, ("cannot write in " + dir).c_str(), e), false;
    return true;
}

bool check_output_directory(const std::string& path, std::string& error) {
    if (path.empty()) return error = "an empty path is no output directory", false;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        if (errno != ENOENT) return error = why_errno(path, "cannot write", errno), false;
        std::string parent = path;
        while (parent.size() > 1 && parent.back() == '/')
            parent.pop_back();
        return check_output_path(parent, error);  // absent: created in its parent
    }
    if (!S_ISDIR(st.st_mode))
        return error = path + ": cannot write: " + file_type_name(st.st_mode) + ", not a directory",
               false;
    if (const int e = probe_creatable(path); e != 0)
        return error = why_errno(path, "cannot write", e), false;
    return true;
}

DurableFile::~DurableFile() {
    abandon();
}

void DurableFile::abandon() {
    if (!f_) return;
    std::fclose(f_);
    f_ = nullptr;
    ::unlink(tmp_.c_str());
}

bool DurableFile::open(const std::string& path, std::string& error) {
    abandon();
    path_ = path;
    if (!check_output_path(path, error)) return false;
    int fd = -1;
    for (int attempt = 0; fd < 0 && attempt < 100; ++attempt) {
        tmp_ = temporary_name(path);
        // 0666 and the umask, as fopen(path, "w") would have made the file.
        fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
        if (fd < 0 && errno != EEXIST) break;
    }
    if (fd < 0) return error = why_errno(tmp_, "cannot create", errno), false;
    f_ = ::fdopen(fd, "w");
    if (!f_) {
        error = why_errno(tmp_, "fdopen", errno);
        ::close(fd);
        ::unlink(tmp_.c_str());
        return false;
    }
    return true;
}

bool DurableFile::commit(std::string& error) {
    if (!f_) return error = path_ + ": not open", false;
    const bool written = std::fflush(f_) == 0 && !std::ferror(f_);
    const int e = written ? (::fsync(fileno(f_)) == 0 ? 0 : errno) : errno;
    FILE* f = f_;
    f_ = nullptr;
    const bool closed = std::fclose(f) == 0;
    if (!written || e != 0 || !closed) {
        ::unlink(tmp_.c_str());
        error = path_ + ": write failed" + (e != 0 ? std::string(": ") + std::strerror(e) : "");
        return false;
    }
    // Checked again: a FIFO or a device put there while the work ran is
    // still never replaced.
    if (!check_output_path(path_, error)) {
        ::unlink(tmp_.c_str());
        return false;
    }
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
        error = why_errno(path_, "rename", errno);
        ::unlink(tmp_.c_str());
        return false;
    }
    sync_directory(path_);
    return true;
}

bool write_file_durably(const std::string& path, const void* data, size_t n, std::string& error) {
    DurableFile f;
    if (!f.open(path, error)) return false;
    if (n > 0 && std::fwrite(data, 1, n, f.stream()) != n)
        return error = path + ": write failed: " + std::strerror(errno), false;
    return f.commit(error);
}

}  // namespace suelo
