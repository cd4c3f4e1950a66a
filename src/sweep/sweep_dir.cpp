#include "sweep/sweep_dir.hpp"

#include <fcntl.h>
#include <signal.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/dir_lock.hpp"
#include "output/run_directory.hpp"

namespace osc::sweep {

namespace fs = std::filesystem;

namespace {

nlohmann::json read_status(const std::string& point_dir) {
  const std::string path = output::RunDirectory{point_dir}.status();
  std::error_code ec;
  if (!fs::exists(path, ec)) return {};
  try {
    return nlohmann::json::parse(io::read_file(path));
  } catch (const std::exception&) {
    return {};
  }
}

}  // namespace

const char* to_string(PointState s) {
  switch (s) {
    case PointState::Absent: return "absent";
    case PointState::Fresh: return "fresh";
    case PointState::Running: return "running";
    case PointState::Interrupted: return "interrupted";
    case PointState::Stopped: return "stopped";
    case PointState::Finished: return "finished";
    case PointState::Failed: return "failed";
  }
  return "absent";
}

namespace {
// Whether the process whose PID is in the run directory's lock file still exists (never takes
// the lock: a probe could make a point's starting process fail). Unknown: alive.
bool holder_alive(const std::string& run_dir) {
  std::ifstream in(io::DirLock::path_in(run_dir));
  long pid = 0;
  if (!(in >> pid) || pid <= 0) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}
}  // namespace

PointState point_state(const std::string& point_dir) {
  const output::RunDirectory d{point_dir};
  std::error_code ec;
  if (!fs::exists(d.config_toml(), ec)) return PointState::Absent;
  const nlohmann::json status = read_status(point_dir);
  const std::string state = status.is_object() ? status.value("state", "") : "";
  if (state == "finished") return PointState::Finished;
  if (state == "failed") return PointState::Failed;
  if (!fs::exists(d.checkpoint(), ec)) return PointState::Fresh;
  if (state == "interrupted") return PointState::Interrupted;
  if (state != "running") return PointState::Stopped;
  return holder_alive(point_dir) ? PointState::Running : PointState::Interrupted;
}

double point_wall_seconds(const std::string& point_dir) {
  const nlohmann::json status = read_status(point_dir);
  if (status.is_object() && status.contains("wall_s") && status["wall_s"].is_number())
    return status["wall_s"].get<double>();
  return std::numeric_limits<double>::quiet_NaN();
}

std::string point_settle(const std::string& point_dir) {
  const nlohmann::json status = read_status(point_dir);
  if (!status.is_object() || !status.contains("settle") || !status["settle"].is_string()) return {};
  std::string out = status["settle"].get<std::string>();
  if (out == "settled" && status.contains("cycle") && status["cycle"].is_number_integer())
    out += fmt::format(" after {} cycles", status["cycle"].get<std::int64_t>());
  if (out == "unsettled") out += " at the cap";
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string points_csv(const Sweep& sweep) {
  std::string out = "index,point";
  for (const Axis& a : sweep.axes) out += "," + csv_field(a.key);
  out += "\n";
  for (const Point& p : sweep.points) {
    out += fmt::format("{},{}", p.index, p.name);
    for (std::size_t a = 0; a < sweep.axes.size(); ++a) out += "," + csv_field(sweep.axes[a].labels[p.value_index[a]]);
    out += "\n";
  }
  return out;
}

void write_if_changed(const std::string& path, const std::string& bytes) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    try {
      if (io::read_file(path) == bytes) return;
    } catch (const std::exception&) {
    }
  }
  const std::string tmp = fmt::format("{}.tmp.{}", path, ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot write {}: {}", tmp, std::strerror(errno)));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(fmt::format("cannot write {}: {}", tmp, std::strerror(err)));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(fmt::format("cannot write {}: {}", tmp, std::strerror(errno)));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(fmt::format("cannot rename {} to {}: {}", tmp, path, std::strerror(err)));
  }
}

}  // namespace osc::sweep
