// libFuzzer target for the g2o reader, ParseG2o (examples/pose_graph/g2o_io.h).
//
// Each input is parsed from memory as the text of a file named "fuzz.g2o".
// ParseG2o must never crash, abort, leak or hit undefined behaviour (the
// build uses ASan + UBSan), and it must keep its documented contract. Every
// violation below calls Die(), which libFuzzer reports as a crash with the
// input saved:
//
//   * failure: *error is set and names the file and the line: it starts
//     with "fuzz.g2o:L: " where L is a line of the input that holds a
//     record (not blank), or it is one of the two whole-file errors, which
//     start with "fuzz.g2o: " (no edge in the file; a read error);
//   * success: dimension 2 or 3; ids strictly increasing and non-negative;
//     every per-pose array the size of ids; at least one edge, each between
//     two distinct poses in range, with is_odometry exactly when the file's
//     ids differ by one and its line a record line of the input; every
//     value finite; angles in (−π, π]; quaternions of unit norm;
//     information matrices symmetric positive definite with a finite
//     Cholesky factor (the problem whitens every residual by it); the
//     chained-odometry guess (ChainOdometry) either fails with a message or
//     has one pose per id;
//   * the graph round-trips: WriteG2o (to a file in a private temporary
//     directory) then ReadG2o gives the same graph, to 1e-12 (the reader
//     normalises angles and quaternions once more);
//   * one input in four (by a hash of the bytes, so a reproducer takes the
//     same path): the same text with "\r\n" line ends gives the same result
//     and the same message (a carriage return is white space to the reader).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "Eigen/Cholesky"
#include "examples/pose_graph/chained_odometry.h"
#include "examples/pose_graph/g2o_io.h"
#include "tests/fuzz/fuzz_temp_dir.h"

using ceres_asker::pose_graph::ChainOdometry;
using ceres_asker::pose_graph::Edge;
using ceres_asker::pose_graph::ParseG2o;
using ceres_asker::pose_graph::PoseGraph;
using ceres_asker::pose_graph::ReadG2o;
using ceres_asker::pose_graph::Trajectory;
using ceres_asker::pose_graph::WriteG2o;

namespace {

constexpr char kName[] = "fuzz.g2o";

std::string g_dir;
std::string g_roundtrip_path;

[[noreturn]] void Die(const char* what, const std::string& detail = std::string()) {
  std::fprintf(stderr, "g2o_reader_fuzzer: CONTRACT VIOLATION: %s%s%s\n", what,
               detail.empty() ? "" : ": ", detail.c_str());
  std::abort();
}

void RemoveTempFiles() {
  std::remove(g_roundtrip_path.c_str());
  if (!g_dir.empty()) rmdir(g_dir.c_str());
}

// The input's lines as std::getline splits them (on '\n' only).
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Whether line `number` (1-based) exists and holds a token, by the reader's
// own rule (operator>> on a string, i.e. std::isspace separates tokens).
bool IsRecordLine(const std::vector<std::string>& lines, long number) {
  if (number < 1 || number > static_cast<long>(lines.size())) return false;
  std::istringstream tokens(lines[number - 1]);
  std::string first;
  return static_cast<bool>(tokens >> first);
}

void CheckFailure(const std::string& error, const std::vector<std::string>& lines) {
  if (error.empty()) Die("ParseG2o failed without a message");
  const std::string prefix = std::string(kName) + ":";
  if (error.compare(0, prefix.size(), prefix) != 0) {
    Die("the error message does not start with the file name", error);
  }
  const std::string rest = error.substr(prefix.size());
  if (rest.compare(0, 4, " no ") == 0 || rest.compare(0, 12, " read error ") == 0) return;
  size_t digits = 0;
  while (digits < rest.size() && digits < 10 && rest[digits] >= '0' && rest[digits] <= '9') {
    ++digits;
  }
  if (digits == 0 || rest.compare(digits, 2, ": ") != 0) {
    Die("the error message does not name a line (\"file:line: \")", error);
  }
  const long line = std::strtol(rest.substr(0, digits).c_str(), nullptr, 10);
  if (!IsRecordLine(lines, line)) {
    Die("the error message names a line that is not a record of the input", error);
  }
}

bool Finite(const Eigen::MatrixXd& m) { return m.allFinite(); }

bool AngleInRange(double theta) { return theta > -M_PI && theta <= M_PI; }

bool UnitQuaternion(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= 1e-12;
}

void CheckTrajectory(const Trajectory& t, int dimension, int n, const char* what) {
  if (t.dimension != dimension || t.size() != n) Die(what, "wrong dimension or size");
  if (dimension == 2) {
    if (!t.poses3d.empty()) Die(what, "a 2D trajectory holds 3D poses");
    for (const auto& p : t.poses2d) {
      if (!p.p.allFinite() || !std::isfinite(p.theta)) Die(what, "a non-finite pose");
      if (!AngleInRange(p.theta)) Die(what, "an angle outside (-pi, pi]");
    }
  } else {
    if (!t.poses2d.empty()) Die(what, "a 3D trajectory holds 2D poses");
    for (const auto& p : t.poses3d) {
      if (!p.p.allFinite()) Die(what, "a non-finite position");
      if (!UnitQuaternion(p.q)) Die(what, "a quaternion that is not of unit norm");
    }
  }
}

void CheckSuccess(const PoseGraph& g, const std::vector<std::string>& lines) {
  if (g.dimension != 2 && g.dimension != 3) Die("dimension is not 2 or 3");
  const int n = g.NumPoses();
  if (n < 2) Die("a graph with edges has fewer than two poses");
  if (g.has_vertex.size() != static_cast<size_t>(n) || g.is_fixed.size() != static_cast<size_t>(n)) {
    Die("has_vertex or is_fixed is not one per pose");
  }
  for (int k = 0; k < n; ++k) {
    if (g.ids[k] < 0 || (k > 0 && g.ids[k] <= g.ids[k - 1])) {
      Die("ids are not non-negative and strictly increasing");
    }
  }
  CheckTrajectory(g.vertices, g.dimension, n, "vertices");
  if (g.edges.empty()) Die("a loaded graph has no edge");
  const int dof = g.dimension == 2 ? 3 : 6;
  for (const Edge& e : g.edges) {
    if (e.from < 0 || e.from >= n || e.to < 0 || e.to >= n || e.from == e.to) {
      Die("an edge's poses are out of range or equal");
    }
    const bool consecutive = std::abs(static_cast<long>(g.ids[e.to]) - g.ids[e.from]) == 1;
    if (e.is_odometry != consecutive) Die("is_odometry is not 'the ids differ by one'");
    if (e.is_outlier) Die("the reader marked an edge as an added outlier");
    if (!IsRecordLine(lines, e.line)) Die("an edge's line is not a record of the input");
    if (g.dimension == 2) {
      if (!e.measurement2d.p.allFinite() || !AngleInRange(e.measurement2d.theta)) {
        Die("a 2D measurement is not finite or its angle is outside (-pi, pi]");
      }
    } else if (!e.measurement3d.p.allFinite() || !UnitQuaternion(e.measurement3d.q)) {
      Die("a 3D measurement is not finite or its quaternion not of unit norm");
    }
    if (e.information.rows() != dof || e.information.cols() != dof || !Finite(e.information)) {
      Die("an information matrix has the wrong size or a non-finite entry");
    }
    if (!(e.information - e.information.transpose()).isZero(0.0)) {
      Die("an information matrix is not symmetric");
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(e.information);
    const Eigen::MatrixXd u = llt.matrixU();
    if (llt.info() != Eigen::Success || !Finite(u) || !(u.diagonal().array() > 0.0).all()) {
      Die("an information matrix has no finite Cholesky factor with a positive diagonal");
    }
  }
  Trajectory guess;
  std::string error;
  if (ChainOdometry(g, &guess, &error)) {
    if (guess.dimension != g.dimension || guess.size() != n) {
      Die("ChainOdometry's guess has the wrong dimension or size");
    }
  } else if (error.empty()) {
    Die("ChainOdometry failed without a message");
  }
}

bool Near(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(a)); }

bool NearPoses(const Trajectory& a, const Trajectory& b) {
  if (a.dimension != b.dimension || a.size() != b.size()) return false;
  for (int k = 0; k < a.size(); ++k) {
    if (a.dimension == 2) {
      const auto &p = a.poses2d[k], &q = b.poses2d[k];
      // θ near ±π may come back on the other side of the cut.
      const double dtheta = std::remainder(p.theta - q.theta, 2.0 * M_PI);
      if (!Near(p.p.x(), q.p.x()) || !Near(p.p.y(), q.p.y()) || std::abs(dtheta) > 1e-12) {
        return false;
      }
    } else {
      const auto &p = a.poses3d[k], &q = b.poses3d[k];
      for (int i = 0; i < 3; ++i) {
        if (!Near(p.p[i], q.p[i])) return false;
      }
      for (int i = 0; i < 4; ++i) {
        if (!Near(p.q.coeffs()[i], q.q.coeffs()[i])) return false;
      }
    }
  }
  return true;
}

void CheckRoundTrip(const PoseGraph& g) {
  std::string error;
  if (!WriteG2o(g_roundtrip_path, g, g.vertices, &error)) Die("WriteG2o failed", error);
  PoseGraph back;
  if (!ReadG2o(g_roundtrip_path, &back, &error)) Die("ReadG2o of WriteG2o's output failed", error);
  if (back.dimension != g.dimension || back.ids != g.ids || back.is_fixed != g.is_fixed ||
      back.edges.size() != g.edges.size()) {
    Die("WriteG2o + ReadG2o changed the ids, FIX lines or edges");
  }
  // Every pose gets a VERTEX line (identity where it had none).
  if (!NearPoses(back.vertices, g.vertices)) Die("WriteG2o + ReadG2o changed a vertex");
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const Edge &a = g.edges[k], &b = back.edges[k];
    Trajectory za, zb;
    za.dimension = zb.dimension = g.dimension;
    if (g.dimension == 2) {
      za.poses2d = {a.measurement2d};
      zb.poses2d = {b.measurement2d};
    } else {
      za.poses3d = {a.measurement3d};
      zb.poses3d = {b.measurement3d};
    }
    if (a.from != b.from || a.to != b.to || a.is_odometry != b.is_odometry ||
        !NearPoses(za, zb) || a.information != b.information) {
      Die("WriteG2o + ReadG2o changed an edge", std::to_string(k));
    }
  }
}

bool Parse(const std::string& text, PoseGraph* graph, std::string* error) {
  std::istringstream in(text);
  return ParseG2o(in, kName, graph, error);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  const std::string templ =
      ceres_asker_fuzz::TempRoot("G2O_FUZZ_TMPDIR") + "/g2o_reader_fuzzer.XXXXXX";
  g_dir = ceres_asker_fuzz::MakeTempDir(templ);
  if (g_dir.empty()) Die("mkdtemp failed", templ);
  g_roundtrip_path = g_dir + "/roundtrip.g2o";
  std::atexit(RemoveTempFiles);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (g_dir.empty()) LLVMFuzzerInitialize(nullptr, nullptr);
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::vector<std::string> lines = Lines(text);

  // A sentinel the failure path may leave in any state (the header says
  // "unspecified"), so only the message is checked then.
  PoseGraph graph;
  std::string error;
  const bool ok = Parse(text, &graph, &error);
  if (ok) {
    CheckSuccess(graph, lines);
    CheckRoundTrip(graph);
  } else {
    CheckFailure(error, lines);
  }

  uint32_t hash = 2166136261u;  // FNV-1a
  for (size_t k = 0; k < size; ++k) hash = (hash ^ data[k]) * 16777619u;
  if (hash % 4 == 0) {
    std::string crlf;
    crlf.reserve(size + size / 8 + 1);
    for (char c : text) {
      if (c == '\n') crlf += '\r';
      crlf += c;
    }
    PoseGraph again;
    std::string again_error;
    const bool again_ok = Parse(crlf, &again, &again_error);
    if (again_ok != ok) Die("CRLF line ends changed whether the text loads", error + again_error);
    if (!ok && again_error != error) {
      Die("CRLF line ends changed the error message", error + " vs " + again_error);
    }
    if (ok && (again.ids != graph.ids || again.edges.size() != graph.edges.size() ||
               !NearPoses(again.vertices, graph.vertices))) {
      Die("CRLF line ends changed the graph");
    }
  }
  return 0;
}
