#pragma once
// Small RAII wrapper over the HDF5 1.10 C API for oscillon's output files.
//
// * H5File   : an open file (create truncates, open_rw / open_read open an existing one);
//              closed by the destructor. Helpers create groups, set/get attributes and write or
//              read whole fixed-shape datasets.
// * H5Series : an extendible dataset of doubles, shape {rows, row_shape...}, unlimited first
//              dimension, chunked; one append() per sample (time series, profiles per cycle,
//              fields per frame). A resumed run reopens it and either keeps appending or first
//              truncate()s to the row count of its last checkpoint.
//
// Object names are HDF5 paths relative to the file root ("series/plate_z", "/fields/h");
// "/" is the root group (for file-level attributes). Parent groups of datasets are created as
// needed. On disk: doubles are IEEE f64 little endian, int64 is std i64 LE, float is f32 LE,
// string attributes are variable-length UTF-8 (h5py reads them as str). Units are recorded in a
// string attribute "unit" on datasets (e.g. "sigma", "sqrt(sigma/g)").
//
// Every failure throws std::runtime_error("h5: <what> '<file path>:<object>': <HDF5 message>").
// HDF5's automatic error printing to stderr is switched off when a file is created or opened.
//
// Note HDF5 1.10 locks files: close a file (destroy the H5File and its H5Series) before another
// process (e.g. h5py) opens it.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace osc::io {

// Owns one HDF5 identifier and releases it with the matching H5*close on destruction.
class H5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Handle() = default;
  H5Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  H5Handle(H5Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  H5Handle& operator=(H5Handle&& o) noexcept;
  ~H5Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();  // close now (no-op when empty)

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

class H5File {
 public:
  static H5File create(const std::string& path);     // create or truncate, read-write
  static H5File open_rw(const std::string& path);    // existing file, read-write
  static H5File open_read(const std::string& path);  // existing file, read-only

  H5File(H5File&&) noexcept = default;
  H5File& operator=(H5File&&) noexcept = default;
  ~H5File() = default;  // closes the file (H5Fclose via H5Handle)

  hid_t id() const { return file_.get(); }
  const std::string& path() const { return path_; }
  bool is_open() const { return file_.valid(); }

  void flush();  // H5Fflush(H5F_SCOPE_GLOBAL): push buffered data to the OS
  void close();  // explicit close; the object is unusable afterwards

  // True when the link `name` exists (every intermediate group too).
  bool exists(const std::string& name) const;
  // Creates group `name` and any missing parents; no-op if it already exists.
  void create_group(const std::string& name);

  // Attributes on the object `object` (group or dataset; "/" = the file's root group).
  // Setting an existing attribute replaces it (its type may change).
  void set_attr(const std::string& object, const std::string& attr, const std::string& value);
  void set_attr(const std::string& object, const std::string& attr, const char* value);
  void set_attr(const std::string& object, const std::string& attr, double value);
  void set_attr(const std::string& object, const std::string& attr, std::int64_t value);
  void set_attr(const std::string& object, const std::string& attr, int value);
  bool has_attr(const std::string& object, const std::string& attr) const;
  std::string attr_string(const std::string& object, const std::string& attr) const;
  double attr_double(const std::string& object, const std::string& attr) const;
  std::int64_t attr_int(const std::string& object, const std::string& attr) const;

  // Whole fixed-shape datasets (contiguous, 1 to 3 dimensions, row-major / C order).
  // The product of `shape` must equal data.size(). An existing dataset of that name is
  // replaced (HDF5 does not reclaim the old storage; replace rarely); an existing group of that
  // name is an error. `unit` (if not empty) is stored in the attribute "unit".
  void write_dataset(const std::string& name, const std::vector<double>& data,
                     const std::vector<hsize_t>& shape, const std::string& unit = "");
  void write_dataset(const std::string& name, const std::vector<std::int64_t>& data,
                     const std::vector<hsize_t>& shape, const std::string& unit = "");
  void write_dataset(const std::string& name, const std::vector<float>& data,
                     const std::vector<hsize_t>& shape, const std::string& unit = "");

  // A 1-D dataset of variable-length UTF-8 strings (h5py reads bytes objects, or str with
  // .asstr()); replaced like write_dataset.
  void write_strings(const std::string& name, const std::vector<std::string>& values,
                     const std::string& unit = "");
  std::vector<std::string> read_strings(const std::string& name) const;

  // Reads a whole dataset converted to the requested type; `shape` (optional) receives its
  // dimensions.
  std::vector<double> read_double(const std::string& name,
                                  std::vector<hsize_t>* shape = nullptr) const;
  std::vector<std::int64_t> read_int64(const std::string& name,
                                       std::vector<hsize_t>* shape = nullptr) const;

 private:
  H5File(H5Handle file, std::string path) : file_(std::move(file)), path_(std::move(path)) {}
  H5Handle open_object(const std::string& name) const;
  void write_any(const std::string& name, const void* data, std::size_t count,
                 const std::vector<hsize_t>& shape, hid_t file_type, hid_t mem_type,
                 const std::string& unit);
  template <class T>
  std::vector<T> read_any(const std::string& name, hid_t mem_type,
                          std::vector<hsize_t>* shape) const;

  H5Handle file_;
  std::string path_;
};

// Extendible double dataset of shape {size(), row_shape...}: unlimited first dimension,
// fixed row shape ({} for scalar rows, {nx} for profiles, {ny, nx} for fields).
// Keeps the dataset open; it does not keep the H5File object alive by itself, but HDF5 keeps
// the file open until the last object in it is closed.
class H5Series {
 public:
  // Creates the dataset `name` in `file` (parents created as needed) with zero rows.
  // chunk_rows = 0 picks a chunk of about 64 KiB (at least one row).
  static H5Series create(H5File& file, const std::string& name,
                         const std::vector<hsize_t>& row_shape, const std::string& unit = "",
                         hsize_t chunk_rows = 0);
  // Opens an existing series (created by create(), possibly in an earlier run).
  static H5Series open(H5File& file, const std::string& name);
  // open() if it exists, else create(); an existing series must have the same row shape.
  static H5Series open_or_create(H5File& file, const std::string& name,
                                 const std::vector<hsize_t>& row_shape,
                                 const std::string& unit = "");

  H5Series(H5Series&&) noexcept = default;
  H5Series& operator=(H5Series&&) noexcept = default;

  // Appends one row of row_size() doubles.
  void append(const double* row);
  void append(const std::vector<double>& row);  // checks row.size() == row_size()
  // Drops the rows from `rows` on (H5Dset_extent); rows > size() is an error.
  void truncate(hsize_t rows);

  hsize_t size() const { return rows_; }  // number of rows
  const std::vector<hsize_t>& row_shape() const { return row_shape_; }
  std::size_t row_size() const { return row_size_; }  // doubles per row
  const std::string& name() const { return name_; }

  std::vector<double> read_row(hsize_t row) const;
  std::vector<double> read_all() const;  // size() * row_size() values, row-major

  void set_attr(const std::string& attr, const std::string& value);
  void set_attr(const std::string& attr, double value);

 private:
  H5Series(H5Handle dset, std::string where, std::string name, std::vector<hsize_t> row_shape,
           hsize_t rows);
  [[noreturn]] void fail(const std::string& what) const;

  H5Handle dset_;
  std::string where_;  // file path, for error messages
  std::string name_;
  std::vector<hsize_t> row_shape_;
  std::size_t row_size_ = 1;
  hsize_t rows_ = 0;
};

}  // namespace osc::io
