// Helpers shared by the COLMAP tests: a fresh temporary folder that removes
// itself (tests/scoped_temp_dir.h), and whole-file reads and writes.
#ifndef CERES_ASKER_TESTS_COLMAP_TEST_UTIL_H_
#define CERES_ASKER_TESTS_COLMAP_TEST_UTIL_H_

#include <fstream>
#include <sstream>
#include <string>

#include "gtest/gtest.h"
#include "scoped_temp_dir.h"

namespace ceres_asker {
namespace colmap {

using testing_util::ScopedTempDir;

inline std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void WriteFileBytes(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  ASSERT_TRUE(out.good()) << path;
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  ASSERT_TRUE(out.good()) << path;
}

// The shared COLMAP models (../shared/data/colmap), or "" if absent.
inline std::string SharedColmapDir(const std::string& name) {
  const std::string dir = std::string(CERES_ASKER_SHARED_DATA_DIR) + "/colmap/" + name;
  std::error_code ec;
  return std::filesystem::exists(dir + "/cameras.txt", ec) ? dir : "";
}

}  // namespace colmap
}  // namespace ceres_asker

#endif  // CERES_ASKER_TESTS_COLMAP_TEST_UTIL_H_
