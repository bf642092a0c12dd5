// One writer per output folder: a FolderLock holds an exclusive flock(2) on `<dir>/.slamadapt.lock`
// for as long as it lives, so a second run (or record) into the same folder is refused at start
// instead of mixing its files with the first's. The kernel drops the lock when the process ends,
// however it ends (SIGKILL, power loss of the process), so a lock is never stale; the file stays
// and holds the last holder's pid.
//
//   const FolderLock lock(out_dir, "run");   // throws std::runtime_error when another holds it
#pragma once

#include <filesystem>
#include <string>

namespace slamadapt {

class FolderLock {
 public:
  /// Creates `dir` if needed and locks it. Throws std::runtime_error naming the folder, `what`
  /// and the holder's pid when another process (or another FolderLock) holds it, or naming the
  /// file when it cannot be created.
  FolderLock(const std::filesystem::path& dir, const std::string& what);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace slamadapt
