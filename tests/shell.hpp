// Helpers for tests that run the granpipe binary: a shell command's exit code and output,
// and a fresh scratch folder per test.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace granpipe::test {

struct ShellResult {
  int code;         ///< the exit code, or -1 when killed by a signal
  std::string out;  ///< stdout and stderr together
};

inline ShellResult sh(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

/// An empty folder TMP/<suite>_<pid>/<name>.
inline std::filesystem::path scratch(const std::string& suite, const std::string& name) {
  const auto d =
      std::filesystem::temp_directory_path() / (suite + "_" + std::to_string(getpid())) / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace granpipe::test
