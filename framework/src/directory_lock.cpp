#include "directory_lock.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "granpipe/error.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

std::string holder(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  std::string t = s.str();
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t.empty() ? "a process that has not said who it is" : t;
}

}  // namespace

DirectoryLock::DirectoryLock(const fs::path& dir, bool wait, const std::string& command) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FileIOError(dir.string(), "cannot create the output directory: " + ec.message());
  const fs::path file = dir / ".granpipe.lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw FileIOError(file.string(), std::string("cannot open: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) {
      const int e = errno;
      ::close(fd_);
      throw FileIOError(file.string(), std::string("cannot lock: ") + std::strerror(e));
    }
    const std::string who = holder(file);
    if (!wait) {
      ::close(fd_);
      throw InputError(dir.string() + " is in use by another granpipe (" + who +
                       "): one writer per output directory; wait for it (--wait), or choose "
                       "another --out");
    }
    spdlog::info("{} is in use by another granpipe ({}); waiting", dir.string(), who);
    while (::flock(fd_, LOCK_EX) != 0)
      if (errno != EINTR) {
        const int e = errno;
        ::close(fd_);
        throw FileIOError(file.string(), std::string("cannot lock: ") + std::strerror(e));
      }
  }
  // Who holds it, for the message a second run prints.
  const std::string me = "pid " + std::to_string(::getpid()) + ": " + command + "\n";
  if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, me.data(), me.size(), 0) < 0) {
    // the lock holds without the note
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

void refuse_inputs_among_outputs(const std::vector<std::string>& inputs, const fs::path& dir) {
  std::error_code ec;
  auto same = [&](const fs::path& a, const fs::path& b) {
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
  };
  for (const std::string& in : inputs) {
    const fs::path p(in);
    for (const char* file : {"results.h5", "report.html"})
      if (same(p, dir / file))
        throw InputError("the input " + in + " is the output " + (dir / file).string() +
                         ", which the run would overwrite: choose another output.dir (or --out)");
    for (const char* sub : {"series", "figures", "vtu", ".partial"})
      if (same(p.parent_path().empty() ? fs::path(".") : p.parent_path(), dir / sub))
        throw InputError("the input " + in + " lies in " + (dir / sub).string() +
                         ", which the run replaces: move it, or choose another output.dir "
                         "(or --out)");
  }
}

}  // namespace granpipe
