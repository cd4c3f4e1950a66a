#include "io/h5.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace osc::io {

namespace {

// Collects the descriptions of the innermost-to-outermost records of HDF5's default error
// stack (automatic printing is off, so the stack is still there after a failed call) and
// clears it.
std::string h5_message() {
  std::string msg;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        auto* s = static_cast<std::string*>(data);
        if (n >= 3) return 0;  // the outer records are the most informative
        if (!s->empty()) *s += "; ";
        *s += (e->desc && *e->desc) ? e->desc : (e->func_name ? e->func_name : "?");
        return 0;
      },
      &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? std::string("HDF5 call failed") : msg;
}

[[noreturn]] void fail(const std::string& what, const std::string& path,
                       const std::string& object) {
  throw std::runtime_error("h5: " + what + " '" + path + ":" + object + "': " + h5_message());
}

// Switch off HDF5's automatic printing of error stacks to stderr (it is per thread state in
// the library; setting it again is harmless). Errors are reported through exceptions instead.
void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

hsize_t product(const std::vector<hsize_t>& v) {
  hsize_t p = 1;
  for (hsize_t x : v) p *= x;
  return p;
}

// Link creation property list that creates missing parent groups.
H5Handle make_lcpl(const std::string& path, const std::string& name) {
  H5Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!lcpl.valid() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0) {
    fail("cannot create link property list for", path, name);
  }
  return lcpl;
}

// Variable-length UTF-8 string datatype.
H5Handle make_string_type(const std::string& path, const std::string& name) {
  H5Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!t.valid() || H5Tset_size(t.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(t.get(), H5T_CSET_UTF8) < 0) {
    fail("cannot make string type for", path, name);
  }
  return t;
}

// --- attribute helpers on an open object id (group or dataset) --------------------------------

// Creates (replacing any existing) scalar attribute `attr` of type `file_type` on `obj` and
// writes `value` (in memory type `mem_type`).
void write_scalar_attr(hid_t obj, const std::string& path, const std::string& where,
                       const std::string& attr, hid_t file_type, hid_t mem_type,
                       const void* value) {
  const std::string label = where + "@" + attr;
  const htri_t exists = H5Aexists(obj, attr.c_str());
  if (exists < 0) fail("cannot query attribute", path, label);
  if (exists > 0 && H5Adelete(obj, attr.c_str()) < 0) fail("cannot replace attribute", path, label);

  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!space.valid()) fail("cannot create dataspace for attribute", path, label);
  H5Handle a(H5Acreate2(obj, attr.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
             H5Aclose);
  if (!a.valid()) fail("cannot create attribute", path, label);
  if (H5Awrite(a.get(), mem_type, value) < 0) fail("cannot write attribute", path, label);
}

void write_string_attr(hid_t obj, const std::string& path, const std::string& where,
                       const std::string& attr, const std::string& value) {
  H5Handle t = make_string_type(path, where + "@" + attr);
  const char* cstr = value.c_str();
  write_scalar_attr(obj, path, where, attr, t.get(), t.get(), &cstr);
}

H5Handle open_attr(hid_t obj, const std::string& path, const std::string& where,
                   const std::string& attr) {
  H5Handle a(H5Aopen(obj, attr.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) fail("cannot open attribute", path, where + "@" + attr);
  return a;
}

template <class T>
T read_numeric_attr(hid_t obj, const std::string& path, const std::string& where,
                    const std::string& attr, hid_t mem_type) {
  H5Handle a = open_attr(obj, path, where, attr);
  H5Handle space(H5Aget_space(a.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1) {
    throw std::runtime_error("h5: attribute '" + path + ":" + where + "@" + attr +
                             "' is not a single value");
  }
  T value{};
  if (H5Aread(a.get(), mem_type, &value) < 0) {
    fail("cannot read attribute", path, where + "@" + attr);
  }
  return value;
}

std::string read_string_attr(hid_t obj, const std::string& path, const std::string& where,
                             const std::string& attr) {
  const std::string label = where + "@" + attr;
  H5Handle a = open_attr(obj, path, where, attr);
  H5Handle ftype(H5Aget_type(a.get()), H5Tclose);
  if (!ftype.valid()) fail("cannot get type of attribute", path, label);
  if (H5Tget_class(ftype.get()) != H5T_STRING) {
    throw std::runtime_error("h5: attribute '" + path + ":" + label + "' is not a string");
  }
  const htri_t vlen = H5Tis_variable_str(ftype.get());
  if (vlen < 0) fail("cannot inspect attribute", path, label);
  if (vlen > 0) {
    H5Handle mtype = make_string_type(path, label);
    char* s = nullptr;
    if (H5Aread(a.get(), mtype.get(), &s) < 0) fail("cannot read attribute", path, label);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  // Fixed-length string (e.g. written by other tools).
  const std::size_t n = H5Tget_size(ftype.get());
  H5Handle mtype(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!mtype.valid() || H5Tset_size(mtype.get(), n) < 0) fail("cannot read attribute", path, label);
  std::string out(n, '\0');
  if (H5Aread(a.get(), mtype.get(), out.data()) < 0) fail("cannot read attribute", path, label);
  out.resize(std::min(out.find('\0'), out.size()));
  return out;
}

}  // namespace

// --- H5Handle ----------------------------------------------------------------------------------

H5Handle& H5Handle::operator=(H5Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void H5Handle::reset() {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = H5I_INVALID_HID;
}

// --- H5File ------------------------------------------------------------------------------------

H5File H5File::create(const std::string& path) {
  silence_hdf5();
  H5Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) fail("cannot create file", path, "/");
  return H5File(std::move(f), path);
}

H5File H5File::open_rw(const std::string& path) {
  silence_hdf5();
  H5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) fail("cannot open file (read-write)", path, "/");
  return H5File(std::move(f), path);
}

H5File H5File::open_read(const std::string& path) {
  silence_hdf5();
  H5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) fail("cannot open file (read-only)", path, "/");
  return H5File(std::move(f), path);
}

void H5File::flush() {
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) fail("cannot flush", path_, "/");
}

void H5File::close() { file_.reset(); }

bool H5File::exists(const std::string& name) const {
  // H5Lexists fails (rather than returning false) when a parent group is missing, so walk the
  // path one component at a time.
  std::string prefix = (!name.empty() && name[0] == '/') ? "/" : "";
  std::size_t pos = prefix.size();
  while (pos < name.size()) {
    std::size_t next = name.find('/', pos);
    if (next == std::string::npos) next = name.size();
    if (next > pos) {
      prefix += name.substr(pos, next - pos);
      const htri_t e = H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT);
      if (e < 0) fail("cannot look up", path_, prefix);
      if (e == 0) return false;
      prefix += '/';
    }
    pos = next + 1;
  }
  return true;
}

void H5File::create_group(const std::string& name) {
  if (exists(name)) return;
  H5Handle lcpl = make_lcpl(path_, name);
  H5Handle g(H5Gcreate2(file_.get(), name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
             H5Gclose);
  if (!g.valid()) fail("cannot create group", path_, name);
}

H5Handle H5File::open_object(const std::string& name) const {
  H5Handle o(H5Oopen(file_.get(), name.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.valid()) fail("cannot open object", path_, name);
  return o;
}

void H5File::set_attr(const std::string& object, const std::string& attr,
                      const std::string& value) {
  H5Handle o = open_object(object);
  write_string_attr(o.get(), path_, object, attr, value);
}

void H5File::set_attr(const std::string& object, const std::string& attr, const char* value) {
  set_attr(object, attr, std::string(value ? value : ""));
}

void H5File::set_attr(const std::string& object, const std::string& attr, double value) {
  H5Handle o = open_object(object);
  write_scalar_attr(o.get(), path_, object, attr, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void H5File::set_attr(const std::string& object, const std::string& attr, std::int64_t value) {
  H5Handle o = open_object(object);
  write_scalar_attr(o.get(), path_, object, attr, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void H5File::set_attr(const std::string& object, const std::string& attr, int value) {
  set_attr(object, attr, static_cast<std::int64_t>(value));
}

bool H5File::has_attr(const std::string& object, const std::string& attr) const {
  H5Handle o = open_object(object);
  const htri_t e = H5Aexists(o.get(), attr.c_str());
  if (e < 0) fail("cannot query attribute", path_, object + "@" + attr);
  return e > 0;
}

std::string H5File::attr_string(const std::string& object, const std::string& attr) const {
  H5Handle o = open_object(object);
  return read_string_attr(o.get(), path_, object, attr);
}

double H5File::attr_double(const std::string& object, const std::string& attr) const {
  H5Handle o = open_object(object);
  return read_numeric_attr<double>(o.get(), path_, object, attr, H5T_NATIVE_DOUBLE);
}

std::int64_t H5File::attr_int(const std::string& object, const std::string& attr) const {
  H5Handle o = open_object(object);
  return read_numeric_attr<std::int64_t>(o.get(), path_, object, attr, H5T_NATIVE_INT64);
}

void H5File::write_any(const std::string& name, const void* data, std::size_t count,
                       const std::vector<hsize_t>& shape, hid_t file_type, hid_t mem_type,
                       const std::string& unit) {
  if (shape.empty() || shape.size() > H5S_MAX_RANK) {
    throw std::invalid_argument("h5: dataset '" + path_ + ":" + name + "': bad rank " +
                                std::to_string(shape.size()));
  }
  if (product(shape) != count) {
    throw std::invalid_argument("h5: dataset '" + path_ + ":" + name + "': shape holds " +
                                std::to_string(product(shape)) + " values, data has " +
                                std::to_string(count));
  }
  if (exists(name)) {  // replace an existing dataset, but never delete a group by accident
    H5Handle old(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!old.valid()) fail("exists and is not a dataset:", path_, name);
    old.reset();
    if (H5Ldelete(file_.get(), name.c_str(), H5P_DEFAULT) < 0) {
      fail("cannot replace dataset", path_, name);
    }
  }
  H5Handle lcpl = make_lcpl(path_, name);
  H5Handle space(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr), H5Sclose);
  if (!space.valid()) fail("cannot create dataspace for", path_, name);
  H5Handle d(H5Dcreate2(file_.get(), name.c_str(), file_type, space.get(), lcpl.get(),
                        H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (!d.valid()) fail("cannot create dataset", path_, name);
  if (count > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    fail("cannot write dataset", path_, name);
  }
  if (!unit.empty()) write_string_attr(d.get(), path_, name, "unit", unit);
}

void H5File::write_dataset(const std::string& name, const std::vector<double>& data,
                           const std::vector<hsize_t>& shape, const std::string& unit) {
  write_any(name, data.data(), data.size(), shape, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, unit);
}

void H5File::write_dataset(const std::string& name, const std::vector<std::int64_t>& data,
                           const std::vector<hsize_t>& shape, const std::string& unit) {
  write_any(name, data.data(), data.size(), shape, H5T_STD_I64LE, H5T_NATIVE_INT64, unit);
}

void H5File::write_dataset(const std::string& name, const std::vector<float>& data,
                           const std::vector<hsize_t>& shape, const std::string& unit) {
  write_any(name, data.data(), data.size(), shape, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, unit);
}

template <class T>
std::vector<T> H5File::read_any(const std::string& name, hid_t mem_type,
                                std::vector<hsize_t>* shape) const {
  H5Handle d(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) fail("cannot open dataset", path_, name);
  H5Handle space(H5Dget_space(d.get()), H5Sclose);
  if (!space.valid()) fail("cannot get dataspace of", path_, name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail("cannot get rank of", path_, name);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
    fail("cannot get shape of", path_, name);
  }
  std::vector<T> out(static_cast<std::size_t>(product(dims)));
  if (!out.empty() &&
      H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    fail("cannot read dataset", path_, name);
  }
  if (shape) *shape = dims;
  return out;
}

void H5File::write_strings(const std::string& name, const std::vector<std::string>& values,
                           const std::string& unit) {
  H5Handle t = make_string_type(path_, name);
  std::vector<const char*> ptrs;
  ptrs.reserve(values.size());
  for (const auto& v : values) ptrs.push_back(v.c_str());
  write_any(name, ptrs.data(), ptrs.size(), {static_cast<hsize_t>(ptrs.size())}, t.get(), t.get(), unit);
}

std::vector<std::string> H5File::read_strings(const std::string& name) const {
  H5Handle d(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) fail("cannot open dataset", path_, name);
  H5Handle ftype(H5Dget_type(d.get()), H5Tclose);
  if (!ftype.valid() || H5Tget_class(ftype.get()) != H5T_STRING || H5Tis_variable_str(ftype.get()) <= 0) {
    throw std::runtime_error("h5: dataset '" + path_ + ":" + name + "' is not a variable-length string dataset");
  }
  H5Handle space(H5Dget_space(d.get()), H5Sclose);
  if (!space.valid()) fail("cannot get dataspace of", path_, name);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail("cannot get size of", path_, name);
  std::vector<char*> raw(static_cast<std::size_t>(n), nullptr);
  H5Handle mtype = make_string_type(path_, name);
  if (n > 0 && H5Dread(d.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0) {
    fail("cannot read dataset", path_, name);
  }
  std::vector<std::string> out;
  out.reserve(raw.size());
  for (char* s : raw) out.emplace_back(s ? s : "");
  if (n > 0) H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, raw.data());
  return out;
}

std::vector<double> H5File::read_double(const std::string& name,
                                        std::vector<hsize_t>* shape) const {
  return read_any<double>(name, H5T_NATIVE_DOUBLE, shape);
}

std::vector<std::int64_t> H5File::read_int64(const std::string& name,
                                             std::vector<hsize_t>* shape) const {
  return read_any<std::int64_t>(name, H5T_NATIVE_INT64, shape);
}

// --- H5Series ----------------------------------------------------------------------------------

H5Series::H5Series(H5Handle dset, std::string where, std::string name,
                   std::vector<hsize_t> row_shape, hsize_t rows)
    : dset_(std::move(dset)),
      where_(std::move(where)),
      name_(std::move(name)),
      row_shape_(std::move(row_shape)),
      row_size_(static_cast<std::size_t>(product(row_shape_))),
      rows_(rows) {}

void H5Series::fail(const std::string& what) const { io::fail(what, where_, name_); }

H5Series H5Series::create(H5File& file, const std::string& name,
                          const std::vector<hsize_t>& row_shape, const std::string& unit,
                          hsize_t chunk_rows) {
  if (row_shape.size() + 1 > H5S_MAX_RANK ||
      std::any_of(row_shape.begin(), row_shape.end(), [](hsize_t n) { return n == 0; })) {
    throw std::invalid_argument("h5: series '" + file.path() + ":" + name +
                                "': row dimensions must be >= 1");
  }
  const hsize_t row_size = product(row_shape);
  if (chunk_rows == 0) chunk_rows = std::max<hsize_t>(1, (64 * 1024) / (8 * row_size));

  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{chunk_rows};
  for (hsize_t n : row_shape) {
    dims.push_back(n);
    maxdims.push_back(n);
    chunk.push_back(n);
  }
  const int rank = static_cast<int>(dims.size());

  H5Handle space(H5Screate_simple(rank, dims.data(), maxdims.data()), H5Sclose);
  if (!space.valid()) io::fail("cannot create dataspace for series", file.path(), name);
  H5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!dcpl.valid() || H5Pset_chunk(dcpl.get(), rank, chunk.data()) < 0) {
    io::fail("cannot set chunking for series", file.path(), name);
  }
  H5Handle lcpl = make_lcpl(file.path(), name);
  H5Handle d(H5Dcreate2(file.id(), name.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(),
                        dcpl.get(), H5P_DEFAULT),
             H5Dclose);
  if (!d.valid()) io::fail("cannot create series", file.path(), name);
  if (!unit.empty()) write_string_attr(d.get(), file.path(), name, "unit", unit);
  return H5Series(std::move(d), file.path(), name, row_shape, 0);
}

H5Series H5Series::open(H5File& file, const std::string& name) {
  H5Handle d(H5Dopen2(file.id(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) io::fail("cannot open series", file.path(), name);

  H5Handle type(H5Dget_type(d.get()), H5Tclose);
  if (!type.valid() || H5Tget_class(type.get()) != H5T_FLOAT) {
    throw std::runtime_error("h5: series '" + file.path() + ":" + name +
                             "' is not a floating-point dataset");
  }
  H5Handle space(H5Dget_space(d.get()), H5Sclose);
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 1) io::fail("cannot get rank of series", file.path(), name);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank)), maxdims(dims.size());
  if (H5Sget_simple_extent_dims(space.get(), dims.data(), maxdims.data()) < 0) {
    io::fail("cannot get shape of series", file.path(), name);
  }
  if (maxdims[0] != H5S_UNLIMITED) {
    throw std::runtime_error("h5: series '" + file.path() + ":" + name +
                             "' has no unlimited first dimension");
  }
  std::vector<hsize_t> row_shape(dims.begin() + 1, dims.end());
  return H5Series(std::move(d), file.path(), name, std::move(row_shape), dims[0]);
}

H5Series H5Series::open_or_create(H5File& file, const std::string& name,
                                  const std::vector<hsize_t>& row_shape,
                                  const std::string& unit) {
  if (!file.exists(name)) return create(file, name, row_shape, unit);
  H5Series s = open(file, name);
  if (s.row_shape() != row_shape) {
    throw std::runtime_error("h5: series '" + file.path() + ":" + name +
                             "' exists with a different row shape");
  }
  return s;
}

void H5Series::append(const double* row) {
  std::vector<hsize_t> dims{rows_ + 1}, start{rows_}, count{1};
  for (hsize_t n : row_shape_) {
    dims.push_back(n);
    start.push_back(0);
    count.push_back(n);
  }
  const int rank = static_cast<int>(dims.size());
  if (H5Dset_extent(dset_.get(), dims.data()) < 0) fail("cannot extend series");

  H5Handle fspace(H5Dget_space(dset_.get()), H5Sclose);
  if (!fspace.valid() || H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr,
                                             count.data(), nullptr) < 0) {
    fail("cannot select row in series");
  }
  H5Handle mspace(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  if (!mspace.valid()) fail("cannot create memory space for series");
  if (H5Dwrite(dset_.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT, row) < 0) {
    fail("cannot write row of series");
  }
  ++rows_;
}

void H5Series::append(const std::vector<double>& row) {
  if (row.size() != row_size_) {
    throw std::invalid_argument("h5: series '" + where_ + ":" + name_ + "': row has " +
                                std::to_string(row.size()) + " values, expected " +
                                std::to_string(row_size_));
  }
  append(row.data());
}

void H5Series::truncate(hsize_t rows) {
  if (rows > rows_) {
    throw std::invalid_argument("h5: series '" + where_ + ":" + name_ + "': cannot truncate " +
                                std::to_string(rows_) + " rows to " + std::to_string(rows));
  }
  std::vector<hsize_t> dims{rows};
  dims.insert(dims.end(), row_shape_.begin(), row_shape_.end());
  if (H5Dset_extent(dset_.get(), dims.data()) < 0) fail("cannot truncate series");
  rows_ = rows;
}

std::vector<double> H5Series::read_row(hsize_t row) const {
  if (row >= rows_) {
    throw std::out_of_range("h5: series '" + where_ + ":" + name_ + "': row " +
                            std::to_string(row) + " of " + std::to_string(rows_));
  }
  std::vector<hsize_t> start{row}, count{1};
  for (hsize_t n : row_shape_) {
    start.push_back(0);
    count.push_back(n);
  }
  H5Handle fspace(H5Dget_space(dset_.get()), H5Sclose);
  if (!fspace.valid() || H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr,
                                             count.data(), nullptr) < 0) {
    fail("cannot select row in series");
  }
  H5Handle mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                  H5Sclose);
  std::vector<double> out(row_size_);
  if (!mspace.valid() || H5Dread(dset_.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(),
                                 H5P_DEFAULT, out.data()) < 0) {
    fail("cannot read row of series");
  }
  return out;
}

std::vector<double> H5Series::read_all() const {
  std::vector<double> out(static_cast<std::size_t>(rows_) * row_size_);
  if (!out.empty() &&
      H5Dread(dset_.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    fail("cannot read series");
  }
  return out;
}

void H5Series::set_attr(const std::string& attr, const std::string& value) {
  write_string_attr(dset_.get(), where_, name_, attr, value);
}

void H5Series::set_attr(const std::string& attr, double value) {
  write_scalar_attr(dset_.get(), where_, name_, attr, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

}  // namespace osc::io
