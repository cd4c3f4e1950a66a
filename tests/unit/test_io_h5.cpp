// Tests of the HDF5 wrapper osc::io::H5File / H5Series.
//
// References: files written through the wrapper are read back (1) with the plain HDF5 1.10 C
// API (H5Fopen/H5Dopen/H5Dread/H5Aread, no wrapper code) and (2) with h5py in /usr/bin/python3
// through popen (skipped only if h5py cannot be imported).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/h5.hpp"

#include "unit/test_support.hpp"

namespace fs = std::filesystem;
using osc::io::H5File;
using osc::io::H5Series;

namespace {

class H5Test : public osc::test::ScratchDirTest {};

bool python_has_h5py() {
  static const bool ok = osc::test::python_can_import("h5py, numpy");
  return ok;
}

osc::test::PyResult run_python(const fs::path& dir, const std::string& h5_path, const std::string& body) {
  return osc::test::run_python(dir, "import sys\nimport numpy as np\nimport h5py\npath = sys.argv[1]\n",
                               h5_path, body);
}

// Plain C API helpers (the reference reader).
std::vector<hsize_t> c_dims(hid_t d, std::vector<hsize_t>* maxdims = nullptr) {
  const hid_t s = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(rank), maxd(rank);
  H5Sget_simple_extent_dims(s, dims.data(), maxd.data());
  H5Sclose(s);
  if (maxdims) *maxdims = maxd;
  return dims;
}

std::string c_string_attr(hid_t obj, const char* name) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  char* s = nullptr;
  EXPECT_GE(H5Aread(a, t, &s), 0);
  std::string out = s ? s : "";
  H5free_memory(s);
  H5Tclose(t);
  H5Aclose(a);
  return out;
}

// Writes the reference content used by the round-trip test.
void write_reference(const std::string& path) {
  H5File f = H5File::create(path);
  f.set_attr("/", "application", "oscillon");
  f.set_attr("/", "dt", 0.5);
  f.set_attr("/", "seed", std::int64_t{1234567890123});
  f.create_group("series");
  H5Series z = H5Series::create(f, "series/plate_z", {}, "sigma");
  for (int i = 0; i < 10; ++i) z.append(std::vector<double>{0.5 * i});
  H5Series h = H5Series::create(f, "profiles/h", {4}, "sigma");
  for (int i = 0; i < 3; ++i) h.append(std::vector<double>{1.0 * i, 2.0 * i, 3.0 * i, 4.0 * i});
  H5Series rho = H5Series::create(f, "fields/rho", {2, 3});
  for (int i = 0; i < 2; ++i) {
    std::vector<double> row(6);
    for (int j = 0; j < 6; ++j) row[j] = 10.0 * i + j;
    rho.append(row);
  }
  f.write_dataset("grid/x", std::vector<double>{0.5, 1.5, 2.5, 3.5}, {4}, "sigma");
  f.write_dataset("grid/cells", std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}, {2, 3});
  std::vector<float> cube(2 * 3 * 4);
  for (std::size_t i = 0; i < cube.size(); ++i) cube[i] = 0.25f * i;
  f.write_dataset("grid/cube", cube, {2, 3, 4});
  f.set_attr("grid/x", "note", "cell centres");
  f.flush();
}

}  // namespace

// Series append / reopen / truncate / append; read back with the C API and with h5py.
TEST_F(H5Test, SeriesAppendReopenTruncateRoundTrip) {
  const std::string path = file("series.h5");
  write_reference(path);

  {  // A resumed run: reopen, append 5 rows, then drop back to its checkpoint (12 rows).
    H5File f = H5File::open_rw(path);
    H5Series z = H5Series::open(f, "series/plate_z");
    EXPECT_EQ(z.size(), 10u);
    EXPECT_TRUE(z.row_shape().empty());
    for (int i = 10; i < 15; ++i) z.append(std::vector<double>{0.5 * i});
    EXPECT_EQ(z.size(), 15u);
    z.truncate(12);
    EXPECT_EQ(z.size(), 12u);
    z.append(std::vector<double>{99.0});
    EXPECT_EQ(z.size(), 13u);
    EXPECT_EQ(z.read_row(12), std::vector<double>{99.0});
    H5Series h = H5Series::open(f, "profiles/h");
    EXPECT_EQ(h.size(), 3u);
    EXPECT_EQ(h.row_shape(), (std::vector<hsize_t>{4}));
    EXPECT_EQ(h.read_row(2), (std::vector<double>{2, 4, 6, 8}));
    H5Series rho = H5Series::open(f, "fields/rho");
    EXPECT_EQ(rho.row_shape(), (std::vector<hsize_t>{2, 3}));
    EXPECT_EQ(f.attr_string("series/plate_z", "unit"), "sigma");
  }

  // Reference 1: plain HDF5 C API.
  {
    const hid_t fid = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(fid, 0);
    const hid_t d = H5Dopen2(fid, "series/plate_z", H5P_DEFAULT);
    ASSERT_GE(d, 0);
    std::vector<hsize_t> maxdims;
    EXPECT_EQ(c_dims(d, &maxdims), (std::vector<hsize_t>{13}));
    EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
    const hid_t dcpl = H5Dget_create_plist(d);
    EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
    H5Pclose(dcpl);
    std::vector<double> v(13);
    ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    for (int i = 0; i < 12; ++i) EXPECT_EQ(v[i], 0.5 * i);
    EXPECT_EQ(v[12], 99.0);
    EXPECT_EQ(c_string_attr(d, "unit"), "sigma");
    H5Dclose(d);

    const hid_t r = H5Dopen2(fid, "fields/rho", H5P_DEFAULT);
    EXPECT_EQ(c_dims(r), (std::vector<hsize_t>{2, 2, 3}));
    std::vector<double> rv(12);
    H5Dread(r, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, rv.data());
    EXPECT_EQ(rv[6 + 4], 14.0);  // row 1, element (1, 1)
    H5Dclose(r);

    const hid_t c = H5Dopen2(fid, "grid/cells", H5P_DEFAULT);
    const hid_t ct = H5Dget_type(c);
    EXPECT_TRUE(H5Tequal(ct, H5T_STD_I64LE) > 0);
    H5Tclose(ct);
    EXPECT_EQ(c_dims(c), (std::vector<hsize_t>{2, 3}));
    H5Dclose(c);

    const hid_t root = H5Gopen2(fid, "/", H5P_DEFAULT);
    EXPECT_EQ(c_string_attr(root, "application"), "oscillon");
    std::int64_t seed = 0;
    const hid_t a = H5Aopen(root, "seed", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &seed);
    H5Aclose(a);
    EXPECT_EQ(seed, 1234567890123);
    H5Gclose(root);
    H5Fclose(fid);
  }

  // Reference 2: h5py.
  OSC_REQUIRE_DEPENDENCY(python_has_h5py(), "/usr/bin/python3 cannot import h5py (apt-get install python3-h5py)");
  const osc::test::PyResult r = run_python(dir_, path, R"PY(
f = h5py.File(path, 'r')
z = f['series/plate_z']
assert z.shape == (13,) and z.maxshape == (None,), (z.shape, z.maxshape)
assert z.dtype == np.float64
assert z.chunks is not None
np.testing.assert_array_equal(z[:12], 0.5 * np.arange(12))
assert z[12] == 99.0
assert z.attrs['unit'] == 'sigma', repr(z.attrs['unit'])
h = f['profiles/h']
assert h.shape == (3, 4) and h.maxshape == (None, 4)
np.testing.assert_array_equal(h[2], [2, 4, 6, 8])
rho = f['fields/rho']
assert rho.shape == (2, 2, 3) and rho.maxshape == (None, 2, 3)
np.testing.assert_array_equal(rho[1], [[10, 11, 12], [13, 14, 15]])
x = f['grid/x']
np.testing.assert_array_equal(x[:], [0.5, 1.5, 2.5, 3.5])
assert x.attrs['unit'] == 'sigma' and x.attrs['note'] == 'cell centres'
cells = f['grid/cells']
assert cells.dtype == np.int64 and cells.shape == (2, 3)
np.testing.assert_array_equal(cells[:], [[1, 2, 3], [4, 5, 6]])
cube = f['grid/cube']
assert cube.dtype == np.float32 and cube.shape == (2, 3, 4)
np.testing.assert_array_equal(cube[:].ravel(), 0.25 * np.arange(24))
assert f.attrs['application'] == 'oscillon'
assert f.attrs['dt'] == 0.5
assert f.attrs['seed'] == 1234567890123 and f.attrs['seed'].dtype == np.int64
)PY");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("PYTHON-OK"), std::string::npos) << r.out;
}

// Attributes: set, overwrite (with a different type), read back through the wrapper.
TEST_F(H5Test, AttributesOverwriteAndReadBack) {
  const std::string path = file("attrs.h5");
  H5File f = H5File::create(path);
  f.create_group("run/params");
  EXPECT_TRUE(f.exists("run/params"));
  EXPECT_TRUE(f.exists("/run"));
  EXPECT_FALSE(f.exists("run/nothing/deeper"));
  f.set_attr("run/params", "gamma", 2.5);
  f.set_attr("run/params", "n", 42);
  f.set_attr("run/params", "label", std::string("f = 30 Hz"));
  EXPECT_TRUE(f.has_attr("run/params", "gamma"));
  EXPECT_FALSE(f.has_attr("run/params", "nope"));
  EXPECT_EQ(f.attr_double("run/params", "gamma"), 2.5);
  EXPECT_EQ(f.attr_int("run/params", "n"), 42);
  EXPECT_EQ(f.attr_string("run/params", "label"), "f = 30 Hz");
  f.set_attr("run/params", "gamma", "replaced");  // type changes
  EXPECT_EQ(f.attr_string("run/params", "gamma"), "replaced");
  f.write_dataset("run/data", std::vector<double>{1, 2}, {2});
  f.write_dataset("run/data", std::vector<double>{3, 4, 5}, {3});  // replaces
  std::vector<hsize_t> shape;
  EXPECT_EQ(f.read_double("run/data", &shape), (std::vector<double>{3, 4, 5}));
  EXPECT_EQ(shape, (std::vector<hsize_t>{3}));
  f.create_group("run/params");  // idempotent
}

// Errors name the file and the object, and HDF5 prints nothing on stderr.
TEST_F(H5Test, ErrorsAreExceptionsWithPathAndName) {
  const std::string path = file("errors.h5");
  H5File f = H5File::create(path);
  H5Series s = H5Series::create(f, "s", {3});
  s.append(std::vector<double>{1, 2, 3});

  EXPECT_THROW(s.append(std::vector<double>{1, 2}), std::invalid_argument);
  EXPECT_THROW(s.truncate(2), std::invalid_argument);
  EXPECT_THROW(s.read_row(1), std::out_of_range);
  EXPECT_THROW(f.write_dataset("bad", std::vector<double>{1, 2, 3}, {2, 2}), std::invalid_argument);
  EXPECT_THROW(H5Series::open_or_create(f, "s", {4}), std::runtime_error);
  f.create_group("g");
  EXPECT_THROW(f.write_dataset("g", std::vector<double>{1}, {1}), std::runtime_error);
  EXPECT_TRUE(f.exists("g"));

  ::testing::internal::CaptureStderr();
  try {
    H5Series::open(f, "no/such/series");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("no/such/series"), std::string::npos) << msg;
  }
  try {
    H5File::open_rw(file("missing.h5"));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(f.attr_double("/", "absent"), std::runtime_error);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// A series survives truncate to zero and regrowth; open_or_create reopens it.
TEST_F(H5Test, TruncateToZeroAndOpenOrCreate) {
  const std::string path = file("zero.h5");
  {
    H5File f = H5File::create(path);
    H5Series s = H5Series::open_or_create(f, "t", {}, "sqrt(sigma/g)");
    for (int i = 0; i < 2000; ++i) s.append(std::vector<double>{double(i)});  // > 1 chunk
    s.truncate(0);
    EXPECT_EQ(s.size(), 0u);
    s.append(std::vector<double>{7.0});
  }
  H5File f = H5File::open_rw(path);
  H5Series s = H5Series::open_or_create(f, "t", {});
  EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(s.read_all(), std::vector<double>{7.0});
  EXPECT_EQ(f.attr_string("t", "unit"), "sqrt(sigma/g)");
}
