// libFuzzer target for the BAL reader, BalProblem::Load (examples/bal).
//
// BalProblem has no in-memory API, so each input is written to a file in a
// private temporary directory of this process (mkdtemp, so parallel fuzzing
// processes, -jobs / -fork, never share files; under /dev/shm when there is
// one, see TempRoot in fuzz_temp_dir.h) and loaded from there.
//
// Load must never crash, abort, leak or hit undefined behaviour (the build
// uses ASan + UBSan), and it must keep its documented contract. Every
// violation below calls Die(), which libFuzzer reports as a crash with the
// input saved:
//
//   * failure: *error is set and starts with "<path>:", and *problem is left
//     unchanged (a sentinel problem is passed in);
//   * success: positive counts, every index in range, every value finite;
//     and the problem round-trips: WriteBal then Load gives the same bits;
//   * plain-text input (one in four, by a hash of the bytes): the same bytes
//     behind ~64 KiB of spaces (so that tokens straddle the reader's 64 KiB
//     buffer boundary at an alignment that depends on the input) give the
//     same result and, apart from the path, the same error message.
//
// Inputs that start with "BZh1".."BZh9" take the bzip2 path. A custom
// mutator decompresses such inputs, mutates the text and recompresses it
// (half of the time; otherwise it mutates the compressed bytes, to exercise
// corrupt-stream handling), so the fuzzer can explore the parser behind a
// valid bzip2 layer whose CRCs raw byte mutations would almost always break.
#include <bzlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "examples/bal/bal_problem.h"
#include "tests/fuzz/fuzz_temp_dir.h"

using ceres_asker::bal::BalProblem;

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

std::string g_dir;
std::string g_input_path;
std::string g_padded_path;
std::string g_roundtrip_path;

[[noreturn]] void Die(const char* what, const std::string& detail = std::string()) {
  std::fprintf(stderr, "bal_reader_fuzzer: CONTRACT VIOLATION: %s%s%s\n", what,
               detail.empty() ? "" : ": ", detail.c_str());
  std::abort();
}

void RemoveTempFiles() {
  std::remove(g_input_path.c_str());
  std::remove(g_padded_path.c_str());
  std::remove(g_roundtrip_path.c_str());
  if (!g_dir.empty()) rmdir(g_dir.c_str());
}

void WriteFileOrDie(const std::string& path, const std::string& prefix, const uint8_t* data,
                    size_t size) {
  // A new file each time: truncating and rewriting one can make the file
  // system flush it (ext4's auto_da_alloc).
  std::remove(path.c_str());
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) Die("cannot create the temporary file", path);
  bool ok = true;
  if (!prefix.empty()) ok = std::fwrite(prefix.data(), 1, prefix.size(), file) == prefix.size();
  if (ok && size > 0) ok = std::fwrite(data, 1, size, file) == size;
  if (std::fclose(file) != 0) ok = false;
  if (!ok) Die("cannot write the temporary file", path);
}

bool IsBz2(const uint8_t* data, size_t size) {
  return size >= 4 && data[0] == 'B' && data[1] == 'Z' && data[2] == 'h' && data[3] >= '1' &&
         data[3] <= '9';
}

// A problem no valid file can produce: 1 camera, 2 points, 1 observation,
// recognisable values. Load must leave it unchanged when it fails.
BalProblem Sentinel() {
  BalProblem p(1, 2);
  p.AddObservation(0, 1, 1234.5, -6789.25);
  for (size_t k = 0; k < p.mutable_cameras()->size(); ++k) (*p.mutable_cameras())[k] = 0.5 + k;
  for (size_t k = 0; k < p.mutable_points()->size(); ++k) (*p.mutable_points())[k] = -0.25 * k;
  return p;
}

template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool SameProblem(const BalProblem& a, const BalProblem& b) {
  return SameBits(a.camera_index(), b.camera_index()) &&
         SameBits(a.point_index(), b.point_index()) &&
         SameBits(a.observations(), b.observations()) && SameBits(a.cameras(), b.cameras()) &&
         SameBits(a.points(), b.points());
}

void CheckValid(const BalProblem& p) {
  if (p.num_cameras() <= 0 || p.num_points() <= 0 || p.num_observations() <= 0) {
    Die("a loaded problem has a non-positive count");
  }
  if (p.cameras().size() != static_cast<size_t>(BalProblem::kCameraSize) * p.num_cameras() ||
      p.points().size() != static_cast<size_t>(BalProblem::kPointSize) * p.num_points() ||
      p.observations().size() != 2 * p.camera_index().size() ||
      p.point_index().size() != p.camera_index().size()) {
    Die("a loaded problem has inconsistent array sizes");
  }
  for (int k = 0; k < p.num_observations(); ++k) {
    if (p.camera_index()[k] < 0 || p.camera_index()[k] >= p.num_cameras() ||
        p.point_index()[k] < 0 || p.point_index()[k] >= p.num_points()) {
      Die("a loaded problem has an index out of range", std::to_string(k));
    }
  }
  for (const std::vector<double>* values : {&p.observations(), &p.cameras(), &p.points()}) {
    for (double v : *values) {
      if (!std::isfinite(v)) Die("a loaded problem has a non-finite value");
    }
  }
}

// Loads path; on failure checks the failure contract. Returns whether it
// loaded; *message gets the error without its "<path>" prefix.
bool LoadAndCheck(const std::string& path, BalProblem* out, std::string* message) {
  const BalProblem sentinel = Sentinel();
  BalProblem problem = sentinel;
  std::string error;
  const bool ok = BalProblem::Load(path, &problem, &error);
  if (!ok) {
    if (error.empty()) Die("Load failed without a message");
    if (error.compare(0, path.size() + 1, path + ":") != 0) {
      Die("the error message does not start with the path", error);
    }
    if (!SameProblem(problem, sentinel)) Die("a failed Load changed *problem", error);
    *message = error.substr(path.size());
  } else {
    CheckValid(problem);
    message->clear();
  }
  *out = std::move(problem);
  return ok;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  const std::string templ =
      ceres_asker_fuzz::TempRoot("BAL_FUZZ_TMPDIR") + "/bal_reader_fuzzer.XXXXXX";
  g_dir = ceres_asker_fuzz::MakeTempDir(templ);
  if (g_dir.empty()) Die("mkdtemp failed", templ);
  g_input_path = g_dir + "/input.bal";
  g_padded_path = g_dir + "/padded.bal";
  g_roundtrip_path = g_dir + "/roundtrip.bal";
  std::atexit(RemoveTempFiles);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (g_dir.empty()) LLVMFuzzerInitialize(nullptr, nullptr);

  WriteFileOrDie(g_input_path, "", data, size);
  BalProblem problem;
  std::string message;
  const bool ok = LoadAndCheck(g_input_path, &problem, &message);

  if (ok) {
    std::string error;
    if (!problem.WriteBal(g_roundtrip_path, &error)) Die("WriteBal failed", error);
    BalProblem again;
    std::string again_message;
    if (!LoadAndCheck(g_roundtrip_path, &again, &again_message)) {
      Die("Load of WriteBal's output failed", again_message);
    }
    if (!SameProblem(problem, again)) Die("WriteBal + Load did not reproduce the problem");
  }

  // For one plain input in four (chosen by content, so that a reproducer
  // takes the same path): the reader's buffer is 64 KiB, put the input's
  // tokens across its end. (Writing and skipping 64 KiB costs about as much
  // as everything else together.)
  uint32_t hash = 2166136261u;  // FNV-1a
  for (size_t k = 0; k < size; ++k) hash = (hash ^ data[k]) * 16777619u;
  if (!IsBz2(data, size) && hash % 4 == 0) {
    const size_t pad = (size_t{1} << 16) - 1 - (size % 61);
    WriteFileOrDie(g_padded_path, std::string(pad, ' '), data, size);
    BalProblem padded;
    std::string padded_message;
    const bool padded_ok = LoadAndCheck(g_padded_path, &padded, &padded_message);
    if (padded_ok != ok) {
      Die("leading spaces changed whether the file loads",
          ok ? padded_message : message);
    }
    if (ok && !SameProblem(problem, padded)) {
      Die("leading spaces changed the loaded problem");
    }
    if (!ok && padded_message != message) {
      Die("leading spaces changed the error message", message + " vs " + padded_message);
    }
  }
  return 0;
}

// ---------------------------------------------------------------------------
// Structure-aware mutation of bzip2 inputs.

namespace {

bool Bz2Decompress(const uint8_t* data, size_t size, size_t limit, std::string* out) {
  out->assign(limit, '\0');
  unsigned int out_size = static_cast<unsigned int>(limit);
  const int rc = BZ2_bzBuffToBuffDecompress(
      &(*out)[0], &out_size, const_cast<char*>(reinterpret_cast<const char*>(data)),
      static_cast<unsigned int>(size), /*small=*/0, /*verbosity=*/0);
  if (rc != BZ_OK) return false;
  out->resize(out_size);
  return true;
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  if (!IsBz2(data, size) || (seed & 1) != 0) return LLVMFuzzerMutate(data, size, max_size);
  // Decompress (bounded), mutate the text, recompress.
  constexpr size_t kMaxText = 1 << 16;
  std::string text;
  if (!Bz2Decompress(data, size, kMaxText, &text)) return LLVMFuzzerMutate(data, size, max_size);
  const size_t text_size_in = text.size();
  const size_t text_max = std::min(kMaxText, std::max(text_size_in * 2, size_t{64}));
  text.resize(std::max(text_max, text_size_in), '\0');
  const size_t text_size =
      LLVMFuzzerMutate(reinterpret_cast<uint8_t*>(&text[0]), text_size_in, text_max);
  std::vector<char> compressed(max_size + 1024);
  unsigned int compressed_size = static_cast<unsigned int>(compressed.size());
  // Block size 1 (100k) keeps libbz2's work memory small (about 1 MB instead
  // of 7.6 MB for 9) and the fuzzer fast; now and then another, so that the
  // header digit varies too.
  const int block = (seed >> 1) % 8 == 0 ? 1 + static_cast<int>((seed >> 4) % 9) : 1;
  if (BZ2_bzBuffToBuffCompress(compressed.data(), &compressed_size, &text[0],
                               static_cast<unsigned int>(text_size), block, 0, 0) != BZ_OK ||
      compressed_size > max_size) {
    return LLVMFuzzerMutate(data, size, max_size);
  }
  std::memcpy(data, compressed.data(), compressed_size);
  return compressed_size;
}
