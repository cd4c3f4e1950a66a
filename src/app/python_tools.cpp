#include "app/python_tools.hpp"

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace osc::app {

namespace fs = std::filesystem;

std::string find_python_script(const std::string& name) {
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / "../python" / name);
    candidates.push_back(exe.parent_path() / "../share/oscillon/python" / name);
  }
#ifdef OSC_SOURCE_DIR
  candidates.push_back(fs::path(OSC_SOURCE_DIR) / "python" / name);
#endif
  for (const auto& c : candidates)
    if (fs::exists(c, ec)) return fs::weakly_canonical(c, ec).string();
  return {};
}

std::string python_interpreter() {
  const char* env = std::getenv("OSCILLON_PYTHON");
  return env != nullptr && *env ? env : "/usr/bin/python3";
}

}  // namespace osc::app
