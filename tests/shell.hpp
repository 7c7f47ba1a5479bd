// Helpers for tests that run the granpipe binary: a shell command's exit code and output,
// and a fresh scratch folder per test.
#pragma once

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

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

/// Starts `args` (args[0] the program) in the background; its pid, or -1.
inline pid_t spawn(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  return posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0 ? pid : -1;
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
