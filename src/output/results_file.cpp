#include "output/results_file.hpp"

#include <filesystem>

#include "io/atomic_file.hpp"

namespace osc::output {

namespace fs = std::filesystem;

namespace {
io::H5File open_results(const std::string& path, bool fresh) {
  if (fresh) return io::H5File::create(path);
  const std::string copy = path + ".ckpt";
  if (fs::exists(copy)) fs::copy_file(copy, path, fs::copy_options::overwrite_existing);
  return io::H5File::open_rw(path);
}
}  // namespace

ResultsFile::ResultsFile(std::string path, bool fresh)
    : path_(std::move(path)), file_(open_results(path_, fresh)) {}

void ResultsFile::snapshot() {
  file_.flush();
  io::atomic_write_file(path_ + ".ckpt", io::read_file(path_));
}

}  // namespace osc::output
