// oscillon movie DIR: the run's movies (python/movie.py draws the frames with matplotlib and pipes
// them to ffmpeg): movie.mp4, the strobed column density from above, and for a quasi-2D box
// movie_side.mp4, the grains from the side. This command checks the directory and hands over.
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/python_tools.hpp"
#include "io/run_file.hpp"
#include "output/run_directory.hpp"

namespace osc::app {

namespace fs = std::filesystem;

int movie_command(const MovieOptions& o) {
  const output::RunDirectory d{o.dir};
  if (!fs::exists(d.config_toml()))
    throw io::ConfigError(fmt::format("{} is not a run directory (no config.toml)", o.dir));
  if (!fs::exists(d.results()) && !fs::exists(d.results() + ".ckpt"))
    throw io::ConfigError(fmt::format("{} has no strobed frames yet (no results.h5): run it first, or wait for "
                                      "its first checkpoint",
                                      o.dir));
  const std::string script = find_python_script("movie.py");
  const std::string python = python_interpreter();
  if (script.empty() || !fs::exists(python))
    throw std::runtime_error(fmt::format("{} not found: movies need python/movie.py and Debian's /usr/bin/python3 "
                                         "(with matplotlib, h5py, gsd) and ffmpeg (scripts/install-deps.sh)",
                                         script.empty() ? "python/movie.py" : python));
  std::vector<std::string> args{python, script, o.dir, "--fps", fmt::format("{}", o.fps)};
  if (!o.out_dir.empty()) args.insert(args.end(), {"--out", o.out_dir});
  if (o.no_side) args.emplace_back("--no-side");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  ::execv(argv[0], argv.data());  // its exit status is the command's: 0, 1, or 2 (refused)
  throw std::runtime_error(fmt::format("cannot run {}: {}", python, std::strerror(errno)));
}

}  // namespace osc::app
