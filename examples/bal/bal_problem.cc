#include "examples/bal/bal_problem.h"

#include <bzlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "ceres/rotation.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace bal {
namespace {

// ---------------------------------------------------------------------------
// Byte sources: a plain file or a (possibly multi-stream) bzip2 file.

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // Reads up to n bytes into buf. Returns the number of bytes read, 0 at the
  // end of the data, or -1 on error (with *error set).
  virtual int Read(char* buf, int n, std::string* error) = 0;
};

class PlainSource final : public ByteSource {
 public:
  explicit PlainSource(std::FILE* file) : file_(file) {}
  int Read(char* buf, int n, std::string* error) override {
    const size_t got = std::fread(buf, 1, static_cast<size_t>(n), file_);
    if (got == 0 && std::ferror(file_)) {
      *error = std::string("read error: ") + std::strerror(errno);
      return -1;
    }
    return static_cast<int>(got);
  }

 private:
  std::FILE* file_;
};

const char* BzErrorName(int bzerror) {
  switch (bzerror) {
    case BZ_DATA_ERROR:
      return "data integrity error (BZ_DATA_ERROR): the .bz2 file is corrupt";
    case BZ_DATA_ERROR_MAGIC:
      return "not bzip2 data (BZ_DATA_ERROR_MAGIC)";
    case BZ_UNEXPECTED_EOF:
      return "compressed data ends unexpectedly (BZ_UNEXPECTED_EOF): the .bz2 "
             "file is truncated";
    case BZ_MEM_ERROR:
      return "out of memory (BZ_MEM_ERROR)";
    case BZ_IO_ERROR:
      return "read error (BZ_IO_ERROR)";
    case BZ_PARAM_ERROR:
      return "bad parameter (BZ_PARAM_ERROR)";
    case BZ_SEQUENCE_ERROR:
      return "sequence error (BZ_SEQUENCE_ERROR)";
    case BZ_CONFIG_ERROR:
      return "libbz2 is misconfigured (BZ_CONFIG_ERROR)";
    default:
      return "unknown libbz2 error";
  }
}

class Bz2Source final : public ByteSource {
 public:
  explicit Bz2Source(std::FILE* file) : file_(file) {}
  ~Bz2Source() override { Close(); }

  int Read(char* buf, int n, std::string* error) override {
    while (true) {
      if (done_) return 0;
      if (failed_) {
        *error = failure_;
        return -1;
      }
      if (bz_ == nullptr && !Open(error)) return -1;
      int bzerror = BZ_OK;
      const int got = BZ2_bzRead(&bzerror, bz_, buf, n);
      if (bzerror == BZ_OK) {
        if (got > 0) return got;
        continue;
      }
      if (bzerror == BZ_STREAM_END) {
        // Keep what libbz2 read past the end of this stream: it is the start
        // of the next stream of a concatenated (e.g. pbzip2) file.
        void* unused = nullptr;
        int num_unused = 0;
        int ignored = BZ_OK;
        BZ2_bzReadGetUnused(&ignored, bz_, &unused, &num_unused);
        if (ignored == BZ_OK && num_unused > 0) {
          unused_.assign(static_cast<char*>(unused),
                         static_cast<char*>(unused) + num_unused);
        } else {
          unused_.clear();
        }
        Close();
        ++num_streams_;
        if (unused_.empty()) {
          const int c = std::fgetc(file_);
          if (c == EOF) {
            done_ = true;
          } else {
            std::ungetc(c, file_);
          }
        }
        if (got > 0) return got;
        continue;
      }
      failed_ = true;
      failure_ = std::string("bzip2 decompression failed: ") +
                 (bzerror == BZ_DATA_ERROR_MAGIC && num_streams_ > 0
                      ? "trailing data after the last bzip2 stream is not "
                        "bzip2 data"
                      : BzErrorName(bzerror));
      if (bzerror == BZ_IO_ERROR) failure_ += std::string(": ") + std::strerror(errno);
      *error = failure_;
      return -1;
    }
  }

 private:
  bool Open(std::string* error) {
    int bzerror = BZ_OK;
    bz_ = BZ2_bzReadOpen(&bzerror, file_, /*verbosity=*/0, /*small=*/0,
                         unused_.empty() ? nullptr : unused_.data(),
                         static_cast<int>(unused_.size()));
    if (bzerror != BZ_OK) {
      if (bz_ != nullptr) Close();
      failed_ = true;
      failure_ = std::string("cannot start bzip2 decompression: ") +
                 BzErrorName(bzerror);
      *error = failure_;
      return false;
    }
    return true;
  }

  void Close() {
    if (bz_ != nullptr) {
      int ignored = BZ_OK;
      BZ2_bzReadClose(&ignored, bz_);
      bz_ = nullptr;
    }
  }

  std::FILE* file_;
  BZFILE* bz_ = nullptr;
  std::vector<char> unused_;
  int num_streams_ = 0;
  bool done_ = false;
  bool failed_ = false;
  std::string failure_;
};

// ---------------------------------------------------------------------------
// A whitespace tokenizer that knows the line number of every token.

struct Token {
  std::string text;  // At most kMaxTokenChars characters are kept.
  bool truncated = false;
  bool eof = false;
  int line = 0;
};

constexpr size_t kMaxTokenChars = 128;

inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
         c == '\f';
}

class Tokenizer {
 public:
  explicit Tokenizer(ByteSource* source) : source_(source), buffer_(1 << 16) {}

  // Reads the next token (or the end of the data) into *token. Returns false
  // on a read / decompression error, with *error set.
  bool Next(Token* token, std::string* error) {
    token->text.clear();
    token->truncated = false;
    token->eof = false;
    // Skip whitespace.
    while (true) {
      if (pos_ == end_ && !Fill(error)) return false;
      if (pos_ == end_) {
        token->eof = true;
        token->line = std::max(1, last_token_line_);
        return true;
      }
      const char c = buffer_[pos_];
      if (!IsSpace(c)) break;
      if (c == '\n') ++line_;
      ++pos_;
    }
    token->line = line_;
    last_token_line_ = line_;
    while (true) {
      if (pos_ == end_ && !Fill(error)) return false;
      if (pos_ == end_) return true;
      const char c = buffer_[pos_];
      if (IsSpace(c)) return true;
      if (token->text.size() < kMaxTokenChars) {
        token->text.push_back(c);
      } else {
        token->truncated = true;
      }
      ++pos_;
    }
  }

  // Reads (and discards) the rest of the data. Returns false if that hits a
  // read / decompression error.
  bool Drain(std::string* error) {
    while (true) {
      for (; pos_ < end_; ++pos_) {
        if (buffer_[pos_] == '\n') ++line_;
      }
      if (!Fill(error)) return false;
      if (pos_ == end_) return true;
    }
  }

  int line() const { return line_; }

 private:
  bool Fill(std::string* error) {
    if (at_end_) return true;
    pos_ = end_ = 0;
    const int got = source_->Read(buffer_.data(), static_cast<int>(buffer_.size()), error);
    if (got < 0) return false;
    if (got == 0) at_end_ = true;
    end_ = static_cast<size_t>(got);
    return true;
  }

  ByteSource* source_;
  std::vector<char> buffer_;
  size_t pos_ = 0;
  size_t end_ = 0;
  bool at_end_ = false;
  int line_ = 1;
  int last_token_line_ = 0;
};

// Quotes a token for an error message, escaping anything unprintable.
std::string Quote(const Token& token) {
  if (token.eof) return "end of file";
  std::string out = "'";
  for (unsigned char c : token.text) {
    if (c >= 0x20 && c < 0x7f && c != '\'' && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    }
  }
  if (token.truncated) out += "...";
  out += "'";
  return out;
}

// Full-token integer parse (an optional leading '+' is accepted).
bool ParseInt(const Token& token, int* value) {
  if (token.eof || token.truncated || token.text.empty()) return false;
  const char* begin = token.text.data();
  const char* end = begin + token.text.size();
  if (*begin == '+' && end - begin > 1 && begin[1] != '-') ++begin;
  long long v = 0;
  const auto result = std::from_chars(begin, end, v);
  if (result.ec != std::errc() || result.ptr != end) return false;
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) return false;
  *value = static_cast<int>(v);
  return true;
}

enum class DoubleStatus { kOk, kNotANumber, kNotFinite };

// Full-token floating point parse, independent of the C locale.
DoubleStatus ParseDouble(const Token& token, double* value) {
  if (token.eof || token.truncated || token.text.empty()) return DoubleStatus::kNotANumber;
  const char* begin = token.text.data();
  const char* end = begin + token.text.size();
  if (*begin == '+' && end - begin > 1 && begin[1] != '-') ++begin;
  double v = 0.0;
  const auto result = std::from_chars(begin, end, v, std::chars_format::general);
  if (result.ptr != end) return DoubleStatus::kNotANumber;
  if (result.ec == std::errc::result_out_of_range) {
    // Overflow (-> not finite) or underflow (a tiny number: accept it).
    const std::string copy(begin, end);
    char* parse_end = nullptr;
    v = std::strtod(copy.c_str(), &parse_end);
    if (!std::isfinite(v)) return DoubleStatus::kNotFinite;
  } else if (result.ec != std::errc()) {
    return DoubleStatus::kNotANumber;
  }
  if (!std::isfinite(v)) return DoubleStatus::kNotFinite;
  *value = v;
  return DoubleStatus::kOk;
}

std::string Str(long long v) { return std::to_string(v); }

}  // namespace

// ---------------------------------------------------------------------------

class BalParser {
 public:
  BalParser(const std::string& path, Tokenizer* tokenizer, bool compressed,
            long long file_size)
      : path_(path),
        tokenizer_(tokenizer),
        compressed_(compressed),
        file_size_(file_size) {}

  bool Parse(BalProblem* problem, std::string* error) {
    const bool ok = ParseBody(problem);
    if (!ok && !io_failed_ && compressed_) {
      // A damaged bzip2 block is only detected (by its CRC) after its text
      // has been handed out, so a parse error in a compressed file may really
      // be a corrupt file: check the rest of the stream to report that.
      std::string io_error;
      if (!tokenizer_->Drain(&io_error)) {
        message_ = At(tokenizer_->line()) + io_error +
                   " (detected after the text failed to parse: " + message_ + ")";
      }
    }
    if (!ok && error != nullptr) *error = message_;
    return ok;
  }

 private:
  std::string At(int line) const { return path_ + ":" + Str(line) + ": "; }

  bool Fail(int line, const std::string& what) {
    message_ = At(line) + what;
    return false;
  }

  // Reads the next token; on a read error records it and returns false.
  bool Next(Token* token) {
    std::string io_error;
    if (!tokenizer_->Next(token, &io_error)) {
      io_failed_ = true;
      message_ = At(tokenizer_->line()) + io_error;
      return false;
    }
    return true;
  }

  bool ParseBody(BalProblem* problem) {
    static const char* const kHeader =
        "header 'num_cameras num_points num_observations'";
    static const char* const kHeaderNames[3] = {"num_cameras", "num_points",
                                                "num_observations"};
    Token token;
    int counts[3] = {0, 0, 0};
    int header_line = 0;
    for (int i = 0; i < 3; ++i) {
      if (!Next(&token)) return false;
      if (token.eof) {
        return Fail(token.line, std::string("expected ") + kHeader + ", got end of file" +
                                    (i == 0 ? " (the file is empty)" : ""));
      }
      if (i == 0) header_line = token.line;
      if (token.line != header_line) {
        return Fail(header_line, std::string("expected 3 integers in the ") + kHeader +
                                     ", got only " + Str(i) + " on this line");
      }
      if (!ParseInt(token, &counts[i])) {
        return Fail(token.line, std::string("expected an integer for ") + kHeaderNames[i] +
                                    " in the " + kHeader + ", got " + Quote(token));
      }
      if (counts[i] <= 0) {
        return Fail(token.line, std::string(kHeaderNames[i]) + " in the " + kHeader +
                                    " must be positive, got " + Quote(token));
      }
    }
    const int num_cameras = counts[0];
    const int num_points = counts[1];
    const int num_observations = counts[2];
    // Never trust the header for allocations: reserve at most what the file
    // can hold (every number takes at least one character and a separator),
    // or, when the size of the text is unknown (compressed input), a modest
    // amount, and let the vectors grow with the data actually read.
    const bool size_known = !compressed_ && file_size_ >= 0;
    auto capped = [this, size_known](long long n, int numbers_per_item) {
      const long long cap = size_known ? file_size_ / (2LL * numbers_per_item) + 1 : 1LL << 16;
      return static_cast<size_t>(std::min(n, cap));
    };
    claim_ = " (the file ends early: the header on line " + Str(header_line) + " claims " +
             Str(num_cameras) + " cameras, " + Str(num_points) + " points and " +
             Str(num_observations) + " observations)";

    BalProblem result;
    const size_t observation_capacity = capped(num_observations, 4);
    result.camera_index_.reserve(observation_capacity);
    result.point_index_.reserve(observation_capacity);
    result.observations_.reserve(2 * observation_capacity);
    result.cameras_.reserve(BalProblem::kCameraSize *
                            capped(num_cameras, BalProblem::kCameraSize));
    result.points_.reserve(BalProblem::kPointSize * capped(num_points, BalProblem::kPointSize));

    // Observations: one per line, "camera_index point_index x y".
    static const char* const kObservationFields[4] = {"the camera index", "the point index",
                                                      "x", "y"};
    int previous_line = header_line;
    Token lookahead;
    bool have_lookahead = false;
    for (int k = 0; k < num_observations; ++k) {
      const std::string expected = "expected 4 numbers for observation " + Str(k) +
                                   " (camera point x y)";
      int line = 0;
      int indices[2] = {0, 0};
      double xy[2] = {0.0, 0.0};
      for (int f = 0; f < 4; ++f) {
        if (have_lookahead) {
          token = std::move(lookahead);
          have_lookahead = false;
        } else if (!Next(&token)) {
          return false;
        }
        if (token.eof) return Fail(token.line, expected + ", got end of file" + claim_);
        if (f == 0) {
          line = token.line;
          if (line == previous_line) {
            return Fail(line, k == 0 ? "expected the header to end after 3 integers, got " +
                                           Quote(token)
                                     : "expected 4 numbers for observation " +
                                           Str(k - 1) + " (camera point x y), got more: " +
                                           Quote(token));
          }
        } else if (token.line != line) {
          return Fail(line, expected + " on one line, got only " + Str(f));
        }
        if (f < 2) {
          if (!ParseInt(token, &indices[f])) {
            return Fail(line, expected + ", got " + Quote(token) + " for " +
                                  kObservationFields[f] + " (not an integer)");
          }
          const int limit = f == 0 ? num_cameras : num_points;
          if (indices[f] < 0 || indices[f] >= limit) {
            return Fail(line, std::string(f == 0 ? "camera" : "point") + " index " +
                                  Str(indices[f]) + " of observation " + Str(k) +
                                  " is out of range: expected 0 <= index < " + Str(limit) +
                                  (indices[f] < 0 ? " (negative index)" : ""));
          }
        } else {
          const DoubleStatus status = ParseDouble(token, &xy[f - 2]);
          if (status == DoubleStatus::kNotANumber) {
            return Fail(line, expected + ", got " + Quote(token) + " for " +
                                  kObservationFields[f] + " (not a number)");
          }
          if (status == DoubleStatus::kNotFinite) {
            return Fail(line, "expected a finite number for " +
                                  std::string(kObservationFields[f]) + " of observation " +
                                  Str(k) + ", got " + Quote(token));
          }
        }
      }
      previous_line = line;
      result.camera_index_.push_back(indices[0]);
      result.point_index_.push_back(indices[1]);
      result.observations_.push_back(xy[0]);
      result.observations_.push_back(xy[1]);
    }
    // Nothing more may follow the last observation on its line.
    if (!Next(&token)) return false;
    if (!token.eof && token.line == previous_line) {
      return Fail(token.line, "expected 4 numbers for observation " +
                                  Str(num_observations - 1) +
                                  " (camera point x y), got more: " + Quote(token));
    }
    have_lookahead = true;
    lookahead = std::move(token);

    // Cameras and points: any whitespace between the numbers.
    auto read_values = [&](int count, int size, const char* what, const char* layout,
                           std::vector<double>* values) {
      for (int i = 0; i < count; ++i) {
        for (int c = 0; c < size; ++c) {
          if (have_lookahead) {
            token = std::move(lookahead);
            have_lookahead = false;
          } else if (!Next(&token)) {
            return false;
          }
          const std::string expected = "expected " + Str(size) + " numbers for " + what +
                                       " " + Str(i) + " (" + layout + ")";
          if (token.eof) {
            return Fail(token.line, expected + ", got end of file after " + Str(c) + claim_);
          }
          double v = 0.0;
          const DoubleStatus status = ParseDouble(token, &v);
          if (status == DoubleStatus::kNotANumber) {
            return Fail(token.line, expected + ", got " + Quote(token) + " as number " +
                                        Str(c) + " (not a number)");
          }
          if (status == DoubleStatus::kNotFinite) {
            return Fail(token.line, "expected a finite number for " + std::string(what) +
                                        " " + Str(i) + " number " + Str(c) + " (" + layout +
                                        "), got " + Quote(token));
          }
          values->push_back(v);
        }
      }
      return true;
    };
    if (!read_values(num_cameras, BalProblem::kCameraSize, "camera",
                     "angle-axis[3] translation[3] f k1 k2", &result.cameras_)) {
      return false;
    }
    if (!read_values(num_points, BalProblem::kPointSize, "point", "x y z", &result.points_)) {
      return false;
    }
    if (have_lookahead) {
      token = std::move(lookahead);
      have_lookahead = false;
    } else if (!Next(&token)) {
      return false;
    }
    if (!token.eof) {
      return Fail(token.line, "expected end of file after the last point, got " + Quote(token));
    }
    *problem = std::move(result);
    return true;
  }

  const std::string& path_;
  Tokenizer* tokenizer_;
  bool compressed_;
  long long file_size_;
  bool io_failed_ = false;
  std::string message_;
  std::string claim_;
};

// ---------------------------------------------------------------------------

BalProblem::BalProblem(int num_cameras, int num_points)
    : cameras_(static_cast<size_t>(kCameraSize) * std::max(0, num_cameras), 0.0),
      points_(static_cast<size_t>(kPointSize) * std::max(0, num_points), 0.0) {}

int BalProblem::AddObservation(int camera_index, int point_index, double x, double y) {
  CHECK_GE(camera_index, 0);
  CHECK_LT(camera_index, num_cameras());
  CHECK_GE(point_index, 0);
  CHECK_LT(point_index, num_points());
  camera_index_.push_back(camera_index);
  point_index_.push_back(point_index);
  observations_.push_back(x);
  observations_.push_back(y);
  return num_observations() - 1;
}

void BalProblem::ReserveObservations(int num_observations) {
  const size_t n = static_cast<size_t>(std::max(0, num_observations));
  camera_index_.reserve(n);
  point_index_.reserve(n);
  observations_.reserve(2 * n);
}

void BalProblem::CameraCenter(int i, double center[3]) const {
  const double* c = camera(i);
  const double inverse_rotation[3] = {-c[0], -c[1], -c[2]};
  const double minus_t[3] = {-c[3], -c[4], -c[5]};
  ceres::AngleAxisRotatePoint(inverse_rotation, minus_t, center);
}

bool BalProblem::Load(const std::string& path, BalProblem* problem, std::string* error) {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = path + ": " + message;
    return false;
  };
  if (problem == nullptr) return fail("no output problem given");

  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_directory(status)) {
    return fail("cannot open file: it is a directory");
  }
  long long file_size = -1;
  if (!ec && std::filesystem::is_regular_file(status)) {
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec) file_size = static_cast<long long>(size);
  }

  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                        &std::fclose);
  if (file == nullptr) {
    return fail(std::string("cannot open file: ") + std::strerror(errno));
  }
  // Decide by the content: a bzip2 stream starts with "BZh" and a block size
  // digit '1'..'9'.
  char magic[4] = {0, 0, 0, 0};
  const size_t got = std::fread(magic, 1, sizeof(magic), file.get());
  if (got == 0 && std::ferror(file.get())) {
    return fail(std::string("read error: ") + std::strerror(errno));
  }
  const bool compressed = got == 4 && magic[0] == 'B' && magic[1] == 'Z' && magic[2] == 'h' &&
                          magic[3] >= '1' && magic[3] <= '9';
  if (std::fseek(file.get(), 0, SEEK_SET) != 0) {
    return fail(std::string("cannot seek: ") + std::strerror(errno));
  }

  std::unique_ptr<ByteSource> source;
  if (compressed) {
    source = std::make_unique<Bz2Source>(file.get());
  } else {
    source = std::make_unique<PlainSource>(file.get());
  }
  Tokenizer tokenizer(source.get());
  BalParser parser(path, &tokenizer, compressed, file_size);
  return parser.Parse(problem, error);
}

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

// Closes the file and reports write errors.
bool FinishWrite(const std::string& path, std::FILE* file, std::string* error) {
  const bool write_failed = std::ferror(file) != 0;
  const int saved_errno = errno;
  const bool close_failed = std::fclose(file) != 0;
  if (write_failed || close_failed) {
    if (error != nullptr) {
      *error = path + ": write error: " +
               std::strerror(write_failed ? saved_errno : errno);
    }
    return false;
  }
  return true;
}

}  // namespace

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Where WriteBal's text goes: a plain file, or a bzip2 stream on it. Text is
// collected in a 64 KiB buffer and handed to fwrite / BZ2_bzWrite when full,
// so memory stays constant whatever the size of the problem.
class TextSink {
 public:
  TextSink(std::FILE* file, bool compress) : file_(file), compress_(compress) {
    buffer_.reserve(kBufferSize);
  }
  ~TextSink() {
    if (bz_ != nullptr) {  // Only on an error path: Finish() closes it.
      // BZ2_bzWriteClose returns early, freeing nothing, while the FILE has
      // its error flag set (a full disk): clear it, the error is recorded.
      std::clearerr(file_);
      int ignored = BZ_OK;
      BZ2_bzWriteClose(&ignored, bz_, /*abandon=*/1, nullptr, nullptr);
    }
  }

  bool Open(std::string* error) {
    if (!compress_) return true;
    int bzerror = BZ_OK;
    bz_ = BZ2_bzWriteOpen(&bzerror, file_, /*blockSize100k=*/9, /*verbosity=*/0,
                          /*workFactor=*/0);
    if (bzerror != BZ_OK) {
      bz_ = nullptr;
      *error = std::string("cannot start bzip2 compression: ") + BzErrorName(bzerror);
      return false;
    }
    return true;
  }

  // printf-style append of one short record (at most kMaxRecord characters).
  template <typename... Args>
  void Printf(const char* format, Args... args) {
    if (failed_) return;
    char record[kMaxRecord];
    const int n = std::snprintf(record, sizeof(record), format, args...);
    CHECK(n >= 0 && n < kMaxRecord) << "BAL record too long";
    if (buffer_.size() + n > kBufferSize) Flush();
    buffer_.insert(buffer_.end(), record, record + n);
  }

  // Writes what is buffered and closes the bzip2 stream (not the file).
  bool Finish(std::string* error) {
    Flush();
    if (bz_ != nullptr && !failed_) {
      int bzerror = BZ_OK;
      BZ2_bzWriteClose(&bzerror, bz_, /*abandon=*/0, nullptr, nullptr);
      bz_ = nullptr;
      if (bzerror != BZ_OK) Fail(bzerror);
    }
    if (failed_) *error = failure_;
    return !failed_;
  }

 private:
  static constexpr size_t kBufferSize = 1 << 16;
  static constexpr int kMaxRecord = 256;

  void Flush() {
    if (failed_ || buffer_.empty()) return;
    if (compress_) {
      int bzerror = BZ_OK;
      BZ2_bzWrite(&bzerror, bz_, buffer_.data(), static_cast<int>(buffer_.size()));
      if (bzerror != BZ_OK) Fail(bzerror);
    } else if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
      failed_ = true;
      failure_ = std::string("write error: ") + std::strerror(errno);
    }
    buffer_.clear();
  }

  void Fail(int bzerror) {
    failed_ = true;
    failure_ = std::string("bzip2 compression failed: ") +
               (bzerror == BZ_IO_ERROR ? std::string("write error: ") + std::strerror(errno)
                                       : std::string(BzErrorName(bzerror)));
  }

  std::FILE* file_;
  bool compress_;
  BZFILE* bz_ = nullptr;
  std::vector<char> buffer_;
  bool failed_ = false;
  std::string failure_;
};

}  // namespace

bool BalProblem::WriteBal(const std::string& path, std::string* error) const {
  const bool compress = EndsWith(path, ".bz2");
  std::FILE* file = std::fopen(path.c_str(), compress ? "wb" : "w");
  if (file == nullptr) {
    if (error != nullptr) {
      *error = path + ": cannot open file for writing: " + std::strerror(errno);
    }
    return false;
  }
  std::string sink_error;
  bool ok = true;
  {
    TextSink sink(file, compress);
    ok = sink.Open(&sink_error);
    if (ok) {
      sink.Printf("%d %d %d\n", num_cameras(), num_points(), num_observations());
      for (int k = 0; k < num_observations(); ++k) {
        sink.Printf("%d %d %.17g %.17g\n", camera_index_[k], point_index_[k],
                    observations_[2 * static_cast<size_t>(k)],
                    observations_[2 * static_cast<size_t>(k) + 1]);
      }
      for (double v : cameras_) sink.Printf("%.17g\n", v);
      for (double v : points_) sink.Printf("%.17g\n", v);
      ok = sink.Finish(&sink_error);
    }
  }
  if (!ok) {
    std::fclose(file);
    if (error != nullptr) *error = path + ": " + sink_error;
    return false;
  }
  return FinishWrite(path, file, error);
}

bool BalProblem::WritePly(const std::string& path, std::string* error) const {
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) {
    if (error != nullptr) {
      *error = path + ": cannot open file for writing: " + std::strerror(errno);
    }
    return false;
  }
  std::fprintf(file,
               "ply\n"
               "format ascii 1.0\n"
               "element vertex %d\n"
               "property float x\n"
               "property float y\n"
               "property float z\n"
               "property uchar red\n"
               "property uchar green\n"
               "property uchar blue\n"
               "end_header\n",
               num_points() + num_cameras());
  for (int i = 0; i < num_cameras(); ++i) {
    double c[3];
    CameraCenter(i, c);
    std::fprintf(file, "%.9g %.9g %.9g 0 255 0\n", c[0], c[1], c[2]);
  }
  for (int j = 0; j < num_points(); ++j) {
    const double* p = point(j);
    std::fprintf(file, "%.9g %.9g %.9g 255 255 255\n", p[0], p[1], p[2]);
  }
  return FinishWrite(path, file, error);
}

}  // namespace bal
}  // namespace ceres_asker
