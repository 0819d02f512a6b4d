// Tests of BalProblem: loading (plain and bzip2), rejecting malformed files
// with useful messages, and writing.
#include "examples/bal/bal_problem.h"

#include <bzlib.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "scoped_temp_dir.h"

namespace ceres_asker {
namespace bal {
namespace {

using ::testing::HasSubstr;

// A file of this name in the program's own temporary folder, removed at exit.
std::string TempPath(const std::string& name) {
  return testing_util::ProgramTempDir("bal_problem_test").Sub(name);
}

void WriteFile(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  ASSERT_TRUE(out.good()) << path;
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Compresses content with libbz2 into a .bz2 file (appending if asked, which
// makes a multi-stream file).
void WriteBz2(const std::string& path, const std::string& content, bool append = false) {
  std::FILE* file = std::fopen(path.c_str(), append ? "ab" : "wb");
  ASSERT_NE(file, nullptr) << path;
  int bzerror = BZ_OK;
  BZFILE* bz = BZ2_bzWriteOpen(&bzerror, file, /*blockSize100k=*/9, /*verbosity=*/0,
                               /*workFactor=*/0);
  ASSERT_EQ(bzerror, BZ_OK);
  BZ2_bzWrite(&bzerror, bz, const_cast<char*>(content.data()), static_cast<int>(content.size()));
  ASSERT_EQ(bzerror, BZ_OK);
  BZ2_bzWriteClose(&bzerror, bz, /*abandon=*/0, nullptr, nullptr);
  ASSERT_EQ(bzerror, BZ_OK);
  ASSERT_EQ(std::fclose(file), 0);
}

// The good test problem: 4 cameras (camera 3 never observed), 5 points
// (point 4 never observed), 6 observations.
//   line 1: header, lines 2-7: observations, lines 8-43: cameras (one number
//   per line), lines 44-58: points.
struct GoodFile {
  std::vector<int> camera_index = {0, 0, 1, 1, 2, 2};
  std::vector<int> point_index = {0, 1, 1, 2, 3, 0};
  std::vector<std::string> observation_lines = {
      "0 0 -1.5 2.25",          "0 1 3.0e+01 -4.5", "1 1 0.125 7",
      "1 2 -8.000000e+00 9.5", "2 3 10 -11",        "2 0 12.5 13"};
  std::vector<double> observations = {-1.5, 2.25, 30.0, -4.5, 0.125, 7.0,
                                      -8.0, 9.5,  10.0, -11., 12.5,  13.0};

  std::vector<double> Cameras() const {
    std::vector<double> c;
    for (int i = 0; i < 4; ++i) {
      const double camera[9] = {0.01 * (i + 1), -0.02, 0.03,  0.5 * i, -1.25, 3.0 + i,
                                500.0 + i,      -0.1, 0.015};
      c.insert(c.end(), camera, camera + 9);
    }
    return c;
  }
  std::vector<double> Points() const {
    std::vector<double> p;
    for (int j = 0; j < 5; ++j) {
      p.push_back(0.25 * j);
      p.push_back(-1.0 - j);
      p.push_back(2.5 + 0.125 * j);
    }
    return p;
  }

  std::vector<std::string> Lines() const {
    std::vector<std::string> lines = {"4 5 6"};
    lines.insert(lines.end(), observation_lines.begin(), observation_lines.end());
    char buffer[64];
    for (double v : Cameras()) {
      std::snprintf(buffer, sizeof(buffer), "%.17g", v);
      lines.push_back(buffer);
    }
    for (double v : Points()) {
      std::snprintf(buffer, sizeof(buffer), "%.17g", v);
      lines.push_back(buffer);
    }
    return lines;
  }
};

std::string Join(const std::vector<std::string>& lines, const std::string& eol = "\n") {
  std::string out;
  for (const std::string& line : lines) out += line + eol;
  return out;
}

std::string GoodText() { return Join(GoodFile().Lines()); }

void ExpectGood(const BalProblem& problem) {
  const GoodFile good;
  EXPECT_EQ(problem.num_cameras(), 4);
  EXPECT_EQ(problem.num_points(), 5);
  EXPECT_EQ(problem.num_observations(), 6);
  EXPECT_EQ(problem.camera_index(), good.camera_index);
  EXPECT_EQ(problem.point_index(), good.point_index);
  EXPECT_EQ(problem.observations(), good.observations);
  EXPECT_EQ(problem.cameras(), good.Cameras());
  EXPECT_EQ(problem.points(), good.Points());
}

void ExpectSame(const BalProblem& a, const BalProblem& b) {
  EXPECT_EQ(a.num_cameras(), b.num_cameras());
  EXPECT_EQ(a.num_points(), b.num_points());
  EXPECT_EQ(a.camera_index(), b.camera_index());
  EXPECT_EQ(a.point_index(), b.point_index());
  EXPECT_EQ(a.observations(), b.observations());
  EXPECT_EQ(a.cameras(), b.cameras());
  EXPECT_EQ(a.points(), b.points());
}

// Writes content to a file called name and expects Load to fail with an
// error naming the file and containing every one of the pieces.
// Load(name) fails, names the file and every piece, and leaves the output
// untouched.
::testing::AssertionResult Rejected(const std::string& name,
                                    const std::string& content,
                                    const std::vector<std::string>& pieces) {
  const std::string path = TempPath(name);
  WriteFile(path, content);
  BalProblem problem;
  std::string error;
  if (BalProblem::Load(path, &problem, &error)) {
    return ::testing::AssertionFailure() << name << " was accepted";
  }
  if (error.find(name) == std::string::npos) {
    return ::testing::AssertionFailure() << "error does not name " << name << ": " << error;
  }
  for (const std::string& piece : pieces) {
    if (error.find(piece) == std::string::npos) {
      return ::testing::AssertionFailure() << "error lacks '" << piece << "': " << error;
    }
  }
  if (problem.num_observations() != 0) {
    return ::testing::AssertionFailure() << "the output must be left untouched";
  }
  return ::testing::AssertionSuccess();
}

std::vector<std::string> GoodLines() { return GoodFile().Lines(); }

std::vector<std::string> Replace(int line_number, const std::string& text) {
  std::vector<std::string> lines = GoodLines();
  lines.at(line_number - 1) = text;
  return lines;
}

std::vector<std::string> FirstLines(int count) {
  std::vector<std::string> lines = GoodLines();
  lines.resize(count);
  return lines;
}

// ---------------------------------------------------------------------------

TEST(BalProblemLoad, GoodPlainText) {
  const std::string path = TempPath("good.txt");
  WriteFile(path, GoodText());
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
  EXPECT_EQ(problem.mutable_camera(2), problem.mutable_camera_for_observation(4));
  EXPECT_EQ(problem.point(3)[2], 2.5 + 0.375);
}

TEST(BalProblemLoad, GoodBz2LoadsIdentically) {
  const std::string path = TempPath("good.txt.bz2");
  WriteBz2(path, GoodText());
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
}

TEST(BalProblemLoad, FormatIsDecidedByContentNotName) {
  // bzip2 data under a .txt name, and plain text under a .bz2 name.
  const std::string compressed = TempPath("really_compressed.txt");
  WriteBz2(compressed, GoodText());
  const std::string plain = TempPath("really_plain.txt.bz2");
  WriteFile(plain, GoodText());
  for (const std::string& path : {compressed, plain}) {
    BalProblem problem;
    std::string error;
    ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
    ExpectGood(problem);
  }
}

TEST(BalProblemLoad, MultiStreamBz2) {
  const std::string text = GoodText();
  const std::string path = TempPath("multi.txt.bz2");
  const size_t half = text.size() / 2;
  WriteBz2(path, text.substr(0, half));
  WriteBz2(path, text.substr(half), /*append=*/true);
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
}

TEST(BalProblemLoad, CrlfLineEndingsAccepted) {
  const std::string path = TempPath("crlf.txt");
  WriteFile(path, Join(GoodLines(), "\r\n"));
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
}

TEST(BalProblemLoad, AnyWhitespaceBetweenCameraAndPointNumbers) {
  std::vector<std::string> lines = FirstLines(7);
  std::string tail;
  const GoodFile good;
  char buffer[64];
  for (double v : good.Cameras()) {
    std::snprintf(buffer, sizeof(buffer), "%.17g \t ", v);
    tail += buffer;
  }
  tail += "\n\n";
  for (double v : good.Points()) {
    std::snprintf(buffer, sizeof(buffer), "+%.17g\r\n", v);
    // A '+' sign before a negative number would be wrong; only add it to
    // non-negative ones.
    tail += v < 0 ? std::string(buffer + 1) : std::string(buffer);
  }
  const std::string path = TempPath("whitespace.txt");
  WriteFile(path, Join(lines) + "  \t\n" + tail);  // a blank line, too
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
}

TEST(BalProblemLoad, NoFinalNewlineAccepted) {
  const std::string path = TempPath("no_final_newline.txt");
  std::string text = GoodText();
  text.pop_back();
  WriteFile(path, text);
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  ExpectGood(problem);
}

// ---- malformed input ------------------------------------------------------

TEST(BalProblemLoad, MissingFile) {
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(TempPath("no_such_dir/missing.txt"), &problem, &error));
  EXPECT_THAT(error, HasSubstr("missing.txt"));
  EXPECT_THAT(error, HasSubstr("cannot open"));
}

TEST(BalProblemLoad, Directory) {
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(testing_util::ProgramTempDir("bal_problem_test").path(), &problem,
                                &error));
  EXPECT_THAT(error, HasSubstr("directory"));
}

TEST(BalProblemLoad, EmptyFile) {
  EXPECT_TRUE(Rejected("empty.txt", "", {":1:", "empty"}));
}

TEST(BalProblemLoad, OnlyWhitespace) {
  EXPECT_TRUE(Rejected("blank.txt", " \n\r\n\t\n", {":1:", "header", "end of file"}));
}

TEST(BalProblemLoad, TruncatedInObservations) {
  // Header and 3 of 6 observations.
  EXPECT_TRUE(Rejected("trunc_obs.txt", Join(FirstLines(4)),
                 {":4:", "expected 4 numbers for observation 3 (camera point x y)",
                  "end of file"}));
}

TEST(BalProblemLoad, ObservationLineTooShort) {
  EXPECT_TRUE(Rejected("short_obs.txt", Join(Replace(4, "1 1 0.125")),
                 {":4:", "observation 2", "got only 3"}));
}

TEST(BalProblemLoad, ObservationLineTooLong) {
  EXPECT_TRUE(Rejected("long_obs.txt", Join(Replace(4, "1 1 0.125 7 8")),
                 {":4:", "observation 2", "'8'"}));
}

TEST(BalProblemLoad, TruncatedInCameras) {
  // Lines 8..20: camera 0 complete, 4 numbers of camera 1.
  EXPECT_TRUE(Rejected("trunc_cameras.txt", Join(FirstLines(20)),
                 {":20:", "expected 9 numbers for camera 1", "end of file"}));
}

TEST(BalProblemLoad, TruncatedInPoints) {
  // Lines 44..50: points 0 and 1 complete, 1 number of point 2.
  EXPECT_TRUE(Rejected("trunc_points.txt", Join(FirstLines(50)),
                 {":50:", "expected 3 numbers for point 2 (x y z)", "end of file"}));
}

TEST(BalProblemLoad, TruncatedAfterObservations) {
  EXPECT_TRUE(Rejected("trunc_after_obs.txt", Join(FirstLines(7)),
                 {":7:", "camera 0", "end of file"}));
}

TEST(BalProblemLoad, TruncatedMidLine) {
  std::string text = GoodText();
  text.resize(text.size() / 2);
  EXPECT_TRUE(Rejected("trunc_midline.txt", text, {"end of file"}));
}

TEST(BalProblemLoad, HeaderZeroCount) {
  EXPECT_TRUE(Rejected("zero_cameras.txt", Join(Replace(1, "0 5 6")),
                 {":1:", "num_cameras", "positive", "'0'"}));
}

TEST(BalProblemLoad, HeaderNegativeCount) {
  EXPECT_TRUE(Rejected("negative_points.txt", Join(Replace(1, "4 -5 6")),
                 {":1:", "num_points", "positive", "'-5'"}));
}

TEST(BalProblemLoad, HeaderNonInteger) {
  EXPECT_TRUE(Rejected("float_header.txt", Join(Replace(1, "4 5 6.5")),
                 {":1:", "integer", "num_observations", "'6.5'"}));
  EXPECT_TRUE(Rejected("word_header.txt", Join(Replace(1, "four 5 6")),
                 {":1:", "integer", "num_cameras", "'four'"}));
  EXPECT_TRUE(Rejected("overflow_header.txt", Join(Replace(1, "4 5 99999999999999999999")),
                 {":1:", "integer", "num_observations"}));
}

TEST(BalProblemLoad, HeaderTooFewNumbers) {
  EXPECT_TRUE(Rejected("short_header.txt", Join(Replace(1, "4 5")), {":1:", "header", "only 2"}));
}

TEST(BalProblemLoad, HeaderTooManyNumbers) {
  EXPECT_TRUE(Rejected("long_header.txt", Join(Replace(1, "4 5 6 7")), {":1:", "header", "'7'"}));
}

TEST(BalProblemLoad, HeaderClaimsMoreObservationsThanPresent) {
  // A plausible count, just too many: ends as a misread of the cameras.
  EXPECT_TRUE(Rejected("more_obs.txt", Join(Replace(1, "4 5 7")), {":8:", "observation 6"}));
}

TEST(BalProblemLoad, HugeHeaderCountDoesNotAllocate) {
  // Trusting the header would reserve storage for 2e9 observations. (How
  // fast the error comes is benchmarks/io_benchmark's BalHugeHeader.)
  rusage before;
  getrusage(RUSAGE_SELF, &before);
  EXPECT_TRUE(Rejected("huge.txt", "3 4 2000000000\n0 0 1 1\n",
                 {":2:", "observation 1", "end of file", "claims", "2000000000"}));
  rusage after;
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 100 * 1024) << "KiB of peak memory added";
}

TEST(BalProblemLoad, HugeHeaderCountInBz2DoesNotAllocate) {
  // The size of the decompressed text is unknown, so the loader must grow
  // its storage with the data instead of trusting the header.
  rusage before;
  getrusage(RUSAGE_SELF, &before);
  const std::string path = TempPath("huge.txt.bz2");
  WriteBz2(path, "2000000 2000000 2000000000\n0 0 1 1\n");
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  EXPECT_THAT(error, HasSubstr("huge.txt.bz2:2:"));
  EXPECT_THAT(error, HasSubstr("observation 1"));
  rusage after;
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 100 * 1024) << "KiB of peak memory added";
}

TEST(BalProblemLoad, HeaderCountsAtIntMax) {
  EXPECT_TRUE(Rejected("int_max.txt", "2147483647 2147483647 2147483647\n",
                 {":1:", "observation 0", "end of file", "2147483647"}));
  EXPECT_TRUE(Rejected("int_max_one_obs.txt", "2147483647 2147483647 2147483647\n1 2 3 4\n",
                 {":2:", "observation 1", "end of file"}));
}

TEST(BalProblemLoad, NegativeIndex) {
  EXPECT_TRUE(Rejected("negative_index.txt", Join(Replace(3, "-1 1 3.0e+01 -4.5")),
                 {":3:", "camera index -1", "observation 1", "negative"}));
  EXPECT_TRUE(Rejected("negative_point_index.txt", Join(Replace(3, "0 -2 3.0e+01 -4.5")),
                 {":3:", "point index -2", "observation 1", "negative"}));
}

TEST(BalProblemLoad, OutOfRangeCameraIndex) {
  EXPECT_TRUE(Rejected("bad_camera.txt", Join(Replace(5, "4 2 -8 9.5")),
                 {":5:", "camera index 4", "observation 3", "< 4"}));
}

TEST(BalProblemLoad, OutOfRangePointIndex) {
  EXPECT_TRUE(Rejected("bad_point.txt", Join(Replace(6, "2 5 10 -11")),
                 {":6:", "point index 5", "observation 4", "< 5"}));
}

TEST(BalProblemLoad, NonIntegerIndex) {
  EXPECT_TRUE(Rejected("float_index.txt", Join(Replace(2, "0.5 0 -1.5 2.25")),
                 {":2:", "observation 0", "'0.5'", "camera index"}));
}

TEST(BalProblemLoad, NonNumericToken) {
  EXPECT_TRUE(Rejected("abc.txt", Join(Replace(5, "1 2 abc 9.5")),
                 {"abc.txt:5: expected 4 numbers for observation 3 (camera point x y), got 'abc'"}));
  EXPECT_TRUE(Rejected("abc_camera.txt", Join(Replace(12, "1.0x")),
                 {":12:", "camera 0", "'1.0x'"}));
  EXPECT_TRUE(Rejected("abc_point.txt", Join(Replace(58, "--3")), {":58:", "point 4", "'--3'"}));
  // Unprintable bytes are escaped in the message.
  EXPECT_TRUE(Rejected("binary.txt", Join(Replace(45, std::string("1\x01", 2))),
                 {":45:", "point 0", "'1\\x01'"}));
}

TEST(BalProblemLoad, NaN) {
  EXPECT_TRUE(Rejected("nan_obs.txt", Join(Replace(5, "1 2 nan 9.5")),
                 {":5:", "finite", "observation 3", "'nan'"}));
  EXPECT_TRUE(Rejected("nan_camera.txt", Join(Replace(20, "NaN")), {":20:", "finite", "camera 1"}));
}

TEST(BalProblemLoad, Inf) {
  EXPECT_TRUE(Rejected("inf_point.txt", Join(Replace(46, "inf")),
                 {":46:", "finite", "point 0", "'inf'"}));
  EXPECT_TRUE(Rejected("minus_inf_obs.txt", Join(Replace(2, "0 0 -1.5 -Infinity")),
                 {":2:", "finite", "observation 0"}));
  EXPECT_TRUE(Rejected("overflow.txt", Join(Replace(30, "1e400")), {":30:", "finite", "camera 2"}));
}

TEST(BalProblemLoad, TinyNumbersAreFine) {
  const std::string path = TempPath("denormal.txt");
  WriteFile(path, Join(Replace(30, "1e-320")));
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  EXPECT_GT(problem.camera(2)[4], 0.0);
  EXPECT_LT(problem.camera(2)[4], 1e-300);
}

TEST(BalProblemLoad, TrailingGarbage) {
  std::vector<std::string> lines = GoodLines();
  lines.push_back("garbage");
  EXPECT_TRUE(Rejected("garbage.txt", Join(lines), {":59:", "end of file", "'garbage'"}));
  lines.back() = "0";
  EXPECT_TRUE(Rejected("extra_number.txt", Join(lines), {":59:", "end of file", "'0'"}));
}

TEST(BalProblemLoad, CorruptBz2) {
  const std::string good = TempPath("good_for_corruption.txt.bz2");
  WriteBz2(good, GoodText());
  std::string bytes = ReadFile(good);
  ASSERT_GT(bytes.size(), 100u);
  for (size_t i = bytes.size() / 2 - 4; i < bytes.size() / 2 + 4; ++i) bytes[i] ^= 0x5a;
  const std::string path = TempPath("corrupt.txt.bz2");
  WriteFile(path, bytes);
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  EXPECT_THAT(error, HasSubstr("corrupt.txt.bz2:"));
  EXPECT_THAT(error, HasSubstr("bzip2"));
  EXPECT_THAT(error, HasSubstr("corrupt"));
}

TEST(BalProblemLoad, TruncatedBz2) {
  const std::string good = TempPath("good_for_truncation.txt.bz2");
  WriteBz2(good, GoodText());
  const std::string bytes = ReadFile(good);
  const std::string path = TempPath("truncated.txt.bz2");
  WriteFile(path, bytes.substr(0, bytes.size() - 10));
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  EXPECT_THAT(error, HasSubstr("truncated.txt.bz2:"));
  EXPECT_THAT(error, HasSubstr("bzip2"));
}

TEST(BalProblemLoad, GarbageAfterBz2Stream) {
  const std::string path = TempPath("bz2_then_garbage.txt.bz2");
  WriteBz2(path, GoodText());
  {
    std::ofstream out(path, std::ios::binary | std::ios::app);
    out << "not bzip2 at all";
  }
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  EXPECT_THAT(error, HasSubstr("bz2_then_garbage.txt.bz2:"));
  EXPECT_THAT(error, HasSubstr("trailing data"));
}

TEST(BalProblemLoad, MalformedBz2ContentReportsLine) {
  const std::string path = TempPath("bad_content.txt.bz2");
  WriteBz2(path, Join(Replace(5, "1 2 abc 9.5")));
  BalProblem problem;
  std::string error;
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  EXPECT_THAT(error, HasSubstr("bad_content.txt.bz2:5: expected 4 numbers for observation 3"));
}

TEST(BalProblemLoad, NullErrorIsAllowed) {
  BalProblem problem;
  EXPECT_FALSE(BalProblem::Load(TempPath("missing_too.txt"), &problem, nullptr));
}

TEST(BalProblemLoad, FailureLeavesProblemUnchanged) {
  const std::string path = TempPath("good_again.txt");
  WriteFile(path, GoodText());
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(path, &problem, &error)) << error;
  WriteFile(path, Join(FirstLines(30)));
  EXPECT_FALSE(BalProblem::Load(path, &problem, &error));
  ExpectGood(problem);
}

// ---- writing --------------------------------------------------------------

TEST(BalProblemWrite, WriteBalRoundTripsExactly) {
  BalProblem problem(3, 4);
  const double awkward[] = {0.1, 1.0 / 3.0, -2.0 / 7.0, 1e-300, -1.2345678901234567e+200,
                            6.02214076e23, 4.9e-324, 0.0, -0.0};
  int n = 0;
  for (double& v : *problem.mutable_cameras()) v = awkward[n++ % 9] * (1 + n);
  for (double& v : *problem.mutable_points()) v = std::sqrt(2.0 + n++);
  problem.AddObservation(0, 0, 1.0 / 3.0, -0.1);
  problem.AddObservation(2, 3, 1e-7, 12345.678901234567);
  problem.AddObservation(1, 1, -0.0, std::acos(-1.0));
  const std::string path = TempPath("roundtrip.txt");
  std::string error;
  ASSERT_TRUE(problem.WriteBal(path, &error)) << error;
  BalProblem loaded;
  ASSERT_TRUE(BalProblem::Load(path, &loaded, &error)) << error;
  ExpectSame(problem, loaded);

  // And the good file survives Load -> WriteBal -> Load.
  const std::string good_path = TempPath("good_roundtrip_in.txt");
  WriteFile(good_path, GoodText());
  BalProblem good;
  ASSERT_TRUE(BalProblem::Load(good_path, &good, &error)) << error;
  const std::string out_path = TempPath("good_roundtrip_out.txt");
  ASSERT_TRUE(good.WriteBal(out_path, &error)) << error;
  BalProblem again;
  ASSERT_TRUE(BalProblem::Load(out_path, &again, &error)) << error;
  ExpectGood(again);
}

TEST(BalProblemWrite, WriteBalReportsUnwritablePath) {
  BalProblem problem(1, 1);
  std::string error;
  EXPECT_FALSE(problem.WriteBal(TempPath("no_such_dir/out.txt"), &error));
  EXPECT_THAT(error, HasSubstr("out.txt"));
}

TEST(BalProblemWrite, WritePly) {
  const std::string in = TempPath("good_for_ply.txt");
  WriteFile(in, GoodText());
  BalProblem problem;
  std::string error;
  ASSERT_TRUE(BalProblem::Load(in, &problem, &error)) << error;
  const std::string path = TempPath("cloud.ply");
  ASSERT_TRUE(problem.WritePly(path, &error)) << error;
  std::ifstream ply(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(ply, line)) lines.push_back(line);
  ASSERT_GE(lines.size(), 10u);
  EXPECT_EQ(lines[0], "ply");
  EXPECT_EQ(lines[1], "format ascii 1.0");
  EXPECT_THAT(lines, ::testing::Contains("element vertex 9"));
  EXPECT_THAT(lines, ::testing::Contains("end_header"));
  int green = 0, white = 0;
  for (const std::string& l : lines) {
    if (l.size() > 10 && l.substr(l.size() - 8) == " 0 255 0") ++green;
    if (l.size() > 12 && l.substr(l.size() - 12) == " 255 255 255") ++white;
  }
  EXPECT_EQ(green, 4);
  EXPECT_EQ(white, 5);
}

TEST(BalProblem, CameraCenter) {
  BalProblem problem(1, 0);
  double* camera = problem.mutable_camera(0);
  // A rotation of 90 degrees about z and a translation.
  camera[2] = std::acos(-1.0) / 2;
  camera[3] = 1.0;
  camera[4] = 2.0;
  camera[5] = 3.0;
  double c[3];
  problem.CameraCenter(0, c);
  // R c + t = 0 with R (x, y, z) = (-y, x, z).
  EXPECT_NEAR(-c[1] + 1.0, 0.0, 1e-12);
  EXPECT_NEAR(c[0] + 2.0, 0.0, 1e-12);
  EXPECT_NEAR(c[2] + 3.0, 0.0, 1e-12);
}

}  // namespace
}  // namespace bal
}  // namespace ceres_asker
