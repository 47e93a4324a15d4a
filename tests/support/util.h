// Small helpers shared by the tests.
#pragma once

#include <string>

namespace suelo::test {

// A fresh directory under build/ (or $TMPDIR) removed by the destructor.
class TempDir {
  public:
    TempDir();
    ~TempDir();
    const std::string& path() const { return path_; }
    std::string file(const std::string& name) const { return path_ + "/" + name; }
    void write(const std::string& name, const std::string& text) const;

  private:
    std::string path_;
};

struct CommandResult {
    int exit_code = -1;
    std::string output;  // stdout and stderr together
};

// Runs the suelo binary under test ($SUELO_CMD, which includes the qemu
// wrapper on ARM) with the given arguments through /bin/sh.
CommandResult run_suelo(const std::string& args);

bool contains(const std::string& haystack, const std::string& needle);

}  // namespace suelo::test
