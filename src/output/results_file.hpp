#pragma once
// The run's HDF5 file (results.h5), shared by the recorders. HDF5 1.10 cannot guarantee a file
// that survives kill -9 in the middle of a write, so the file is rebuilt on resume: at every
// checkpoint it is flushed and copied atomically to results.h5.ckpt; a resumed run starts from
// that copy, verified (it opens as HDF5) before it replaces results.h5, and truncates each
// series to the row count saved in the checkpoint. A damaged copy never replaces results.h5.
#include <string>
#include <vector>

#include "io/h5.hpp"

namespace osc::output {

class ResultsFile {
 public:
  // fresh: create a new file. Otherwise restore it from its checkpoint copy if the copy opens,
  // else open results.h5 as it is (a note says so). Throws std::runtime_error, touching neither
  // file, when neither opens.
  ResultsFile(std::string path, bool fresh);
  io::H5File& h5() { return file_; }
  const std::string& path() const { return path_; }
  // Flush and copy to <path>.ckpt atomically (called just before a checkpoint is written).
  void snapshot();
  void flush() { file_.flush(); }
  // What opening the file found worth reporting (a damaged copy); empty normally.
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  std::string path_;
  std::vector<std::string> notes_;
  io::H5File file_;
};

}  // namespace osc::output
