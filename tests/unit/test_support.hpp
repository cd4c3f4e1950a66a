#pragma once
// Shared by the unit tests: a scratch directory per test, and checks run in Debian's
// /usr/bin/python3 (python3-gsd, h5py) on files the C++ code wrote.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace osc::test {

// A fresh directory per test (kept when the test fails, for inspection).
class ScratchDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("oscillon_") + info->test_suite_name() + "_" + std::to_string(::getpid()) +
            "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

struct PyResult {
  int rc = -1;
  std::string out;
};

// Writes `preamble` + `body` to dir/check.py and runs it as /usr/bin/python3 check.py ARG; the
// script prints PYTHON-OK when it reaches its end.
inline PyResult run_python(const std::filesystem::path& dir, const std::string& preamble,
                           const std::string& arg, const std::string& body) {
  const std::string script = (dir / "check.py").string();
  std::ofstream(script) << preamble << body << "\nprint('PYTHON-OK')\n";
  PyResult r;
  FILE* p = ::popen(("/usr/bin/python3 '" + script + "' '" + arg + "' 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.out += buf;
  const int status = ::pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// True if /usr/bin/python3 can import these modules (e.g. "gsd.hoomd, numpy").
inline bool python_can_import(const std::string& modules) {
  return std::system(("/usr/bin/python3 -c 'import " + modules + "' >/dev/null 2>&1").c_str()) == 0;
}

// CI sets CI=true (and .ci/run installs every dependency): there, a skip is a failure.
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace osc::test

// Skips the rest of the test, printing the missing dependency it names, unless `available`;
// under CI=true a missing dependency fails the test instead.
#define OSC_REQUIRE_DEPENDENCY(available, what)                                          \
  do {                                                                                   \
    if (!(available)) {                                                                  \
      if (::osc::test::in_ci()) FAIL() << "CI=true, so a skip is a failure: " << (what); \
      std::printf("SKIP: %s\n", std::string(what).c_str());                              \
      GTEST_SKIP() << (what);                                                            \
    }                                                                                    \
  } while (0)

#define EXPECT_PYTHON_OK(res)                                         \
  do {                                                                \
    const ::osc::test::PyResult& r_ = (res);                          \
    EXPECT_EQ(r_.rc, 0) << r_.out;                                    \
    EXPECT_NE(r_.out.find("PYTHON-OK"), std::string::npos) << r_.out; \
  } while (0)
