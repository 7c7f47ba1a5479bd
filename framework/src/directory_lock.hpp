// One writer per output directory: an advisory lock (flock) on DIR/.granpipe.lock, held for
// the whole of a run or a simulation. The kernel drops it when the process ends, however it
// ends, so a killed run leaves nothing to clean up before --resume.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace granpipe {

class DirectoryLock {
 public:
  /// Creates `dir` if need be and locks it. A directory another granpipe holds is refused
  /// with an InputError naming the holder's pid and command (exit 2), or, with `wait`,
  /// waited for. @throws FileIOError when the lock file cannot be made.
  DirectoryLock(const std::filesystem::path& dir, bool wait, const std::string& command);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

/// Refuses (InputError, before the first frame) an input that is one of the files a run
/// writes into `dir`: results.h5, report.html, or anything under series/, figures/, vtu/ or
/// .partial/. Compared by file identity (device and inode), not by name.
void refuse_inputs_among_outputs(const std::vector<std::string>& inputs,
                                 const std::filesystem::path& dir);

}  // namespace granpipe
