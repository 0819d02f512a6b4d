// Temporary folders for the tests that write files: each is new and empty,
// lies under the test's temporary directory (::testing::TempDir(), which
// honours TEST_TMPDIR and TMPDIR) and is removed with everything in it, so
// that no test leaves a file behind, failing or not.
#ifndef CERES_ASKER_TESTS_SCOPED_TEMP_DIR_H_
#define CERES_ASKER_TESTS_SCOPED_TEMP_DIR_H_

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

#include "gtest/gtest.h"

namespace ceres_asker {
namespace testing_util {

// A new, empty folder, removed with its contents when the object goes out
// of scope. Its name carries the prefix, the running test's name (if any and
// asked for), the process id and a counter, so concurrent test programs
// never share one.
class ScopedTempDir {
 public:
  explicit ScopedTempDir(const std::string& prefix = "ceres_asker", bool with_test_name = true) {
    static std::atomic<int> counter{0};
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = prefix;
    if (with_test_name && info != nullptr) {
      name += std::string("_") + info->test_suite_name() + "_" + info->name();
    }
    name += "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::path(::testing::TempDir()) / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScopedTempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;

  std::string path() const { return path_.string(); }
  // The path of a file (or folder) of this name inside it.
  std::string Sub(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// One folder for the whole test program, made on first use and removed when
// the program exits (a function-local static): for tests whose files are
// named per test and need no folder of their own.
inline const ScopedTempDir& ProgramTempDir(const std::string& prefix) {
  static const ScopedTempDir dir(prefix, /*with_test_name=*/false);
  return dir;
}

}  // namespace testing_util
}  // namespace ceres_asker

#endif  // CERES_ASKER_TESTS_SCOPED_TEMP_DIR_H_
