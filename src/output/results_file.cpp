#include "output/results_file.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "io/atomic_file.hpp"

namespace osc::output {

namespace fs = std::filesystem;

namespace {
// An HDF5 file that opens (HDF5 checks its superblock and end of file: a truncated or
// overwritten file does not); else why not.
std::string unreadable(const std::string& path) {
  try {
    (void)io::H5File::open_read(path);
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

io::H5File open_results(const std::string& path, bool fresh, std::vector<std::string>& notes) {
  if (fresh) return io::H5File::create(path);
  const std::string copy = path + ".ckpt";
  if (fs::exists(copy)) {
    const std::string why = unreadable(copy);
    if (why.empty()) {
      io::atomic_write_file(path, io::read_file(copy));  // verified: it replaces results.h5 in one rename
      return io::H5File::open_rw(path);
    }
    notes.push_back(fmt::format("{} is damaged ({}): it is left as it is and {} is continued, cut back to the "
                                "checkpoint's rows",
                                copy, why, path));
  }
  if (const std::string why = unreadable(path); !why.empty())
    throw std::runtime_error(fmt::format("cannot continue {} ({}){}; both files are left as they are", path, why,
                                         notes.empty() ? "" : " and " + copy + " is damaged"));
  return io::H5File::open_rw(path);
}
}  // namespace

ResultsFile::ResultsFile(std::string path, bool fresh) : path_(std::move(path)), file_(open_results(path_, fresh, notes_)) {}

void ResultsFile::snapshot() {
  file_.flush();
  io::atomic_write_file(path_ + ".ckpt", io::read_file(path_));
}

}  // namespace osc::output
