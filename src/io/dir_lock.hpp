#pragma once
// One process per run directory: an exclusive flock(2) on DIR/.lock, held for the life of the
// object (run, resume, run --force). The holder writes its PID into the file, so a refused
// second process can name it. The kernel drops the lock when the holder dies, however it dies
// (kill -9 included): a lock file left behind never blocks anyone.
#include <stdexcept>
#include <string>

namespace osc::io {

class DirLock {
 public:
  // Takes the lock of directory `dir` (which must exist) without waiting. Throws DirBusy when
  // another process holds it, std::runtime_error when the lock file cannot be opened.
  explicit DirLock(const std::string& dir);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

  static std::string path_in(const std::string& dir) { return dir + "/.lock"; }

 private:
  int fd_ = -1;
};

// Another process holds the directory's lock. pid(): the holder's, 0 when unknown.
class DirBusy : public std::runtime_error {
 public:
  DirBusy(const std::string& message, long pid) : std::runtime_error(message), pid_(pid) {}
  long pid() const { return pid_; }

 private:
  long pid_;
};

}  // namespace osc::io
