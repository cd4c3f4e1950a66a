#pragma once
// Crash-safe replacement of a whole file.
//
// atomic_write_file(path, bytes) writes `bytes` to `path + ".tmp"`, fsyncs it, renames it over
// `path` and fsyncs the containing directory. A reader (or a run killed at any instant) sees
// either the old complete file or the new complete file, never a partial one. Two writers
// targeting the same path at the same time would share the ".tmp" name: callers must not do that.
//
// Errors (open/write/fsync/rename failures) throw std::runtime_error naming the path and the
// system error; the temporary file is removed on failure.
#include <string>

namespace osc::io {

void atomic_write_file(const std::string& path, const std::string& bytes);

// The whole content of a file (binary-safe); throws std::runtime_error naming the path.
std::string read_file(const std::string& path);

}  // namespace osc::io
