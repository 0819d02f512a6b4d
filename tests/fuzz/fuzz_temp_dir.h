// The fuzzers' scratch directory (bal_reader_fuzzer.cc, g2o_reader_fuzzer.cc).
#ifndef CERES_ASKER_TESTS_FUZZ_FUZZ_TEMP_DIR_H_
#define CERES_ASKER_TESTS_FUZZ_FUZZ_TEMP_DIR_H_

#include <stdlib.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace ceres_asker_fuzz {

// Where the temporary directory goes: $ENV_VAR, else /dev/shm (a RAM file
// system: rewriting a file on a disk file system costs about half a
// millisecond, more than the parsing), else $TMPDIR, else /tmp.
inline std::string TempRoot(const char* env_var) {
  const char* explicit_dir = std::getenv(env_var);
  if (explicit_dir != nullptr && *explicit_dir != '\0') return explicit_dir;
  if (access("/dev/shm", W_OK | X_OK) == 0) return "/dev/shm";
  const char* tmp = std::getenv("TMPDIR");
  if (tmp != nullptr && *tmp != '\0') return tmp;
  return "/tmp";
}

// Creates a fresh directory from the mkdtemp template `templ` (ending in
// XXXXXX); returns its path, or "" if mkdtemp failed.
inline std::string MakeTempDir(const std::string& templ) {
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (mkdtemp(buf.data()) == nullptr) return std::string();
  return buf.data();
}

}  // namespace ceres_asker_fuzz

#endif  // CERES_ASKER_TESTS_FUZZ_FUZZ_TEMP_DIR_H_
