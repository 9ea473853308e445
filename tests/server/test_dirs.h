// Folders for the server tests' stores, one per test, removed when the test program ends (set
// GLINT_KEEP_TEST_DIRS to keep them for a look after a failure).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

namespace glint::server {

/// Every folder freshTestDir handed out; removed at exit, after the tests closed their stores.
class TestDirs {
 public:
  static TestDirs& all() {
    static TestDirs dirs;
    return dirs;
  }
  void add(const std::string& dir) { dirs_.push_back(dir); }
  ~TestDirs() {
    if (std::getenv("GLINT_KEEP_TEST_DIRS")) return;
    for (const std::string& dir : dirs_) {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  }

 private:
  std::vector<std::string> dirs_;
};

/// An empty folder for the running test: TEMP/glint-PREFIX-TESTNAME-PID.
inline std::string freshTestDir(const std::string& prefix) {
  const std::string dir =
      (std::filesystem::temp_directory_path() /
       ("glint-" + prefix + "-" +
        std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
        std::to_string(::getpid())))
          .string();
  std::filesystem::remove_all(dir);
  TestDirs::all().add(dir);
  return dir;
}

}  // namespace glint::server
