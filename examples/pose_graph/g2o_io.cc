#include "examples/pose_graph/g2o_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <vector>

#include "Eigen/Cholesky"

namespace ceres_asker {
namespace pose_graph {
namespace {

struct RawEdge {
  int from_id = 0;
  int to_id = 0;
  Pose2d z2;
  Pose3d z3;
  Eigen::MatrixXd information;
  int line = 0;
};

std::string Where(const std::string& name, int line) {
  return name + ":" + std::to_string(line) + ": ";
}

// Strict number parsing: the whole token must be a finite number. A
// magnitude below the smallest normal double is kept as strtod rounds it
// (subnormal or 0; strtod reports ERANGE for it, but it is a finite number,
// and one the writer can produce, e.g. a quaternion's tiny component); one
// beyond the largest double is refused (strtod returns ±∞).
bool ParseDouble(const std::string& token, double* value) {
  if (token.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && std::isfinite(*value);
}

bool ParseInt(const std::string& token, int* value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(token.c_str(), &end, 10);
  if (end != token.c_str() + token.size() || errno == ERANGE || v < 0 || v > 2147483647L) {
    return false;
  }
  *value = static_cast<int>(v);
  return true;
}

// Reads the `count` fields after the tag: `num_ints` ids, then doubles.
bool ParseFields(const std::vector<std::string>& tokens, int num_ints, int num_doubles,
                 const std::string& where, std::vector<int>* ints, std::vector<double>* doubles,
                 std::string* error) {
  const int expected = num_ints + num_doubles;
  const int got = static_cast<int>(tokens.size()) - 1;
  if (got != expected) {
    *error = where + tokens[0] + " expects " + std::to_string(expected) +
             " fields after the tag (" + std::to_string(num_ints) + " id(s), " +
             std::to_string(num_doubles) + " numbers), got " + std::to_string(got);
    return false;
  }
  ints->resize(num_ints);
  doubles->resize(num_doubles);
  for (int k = 0; k < num_ints; ++k) {
    if (!ParseInt(tokens[1 + k], &(*ints)[k])) {
      *error = where + tokens[0] + " field " + std::to_string(1 + k) + " '" + tokens[1 + k] +
               "' is not a non-negative integer id";
      return false;
    }
  }
  for (int k = 0; k < num_doubles; ++k) {
    const std::string& t = tokens[1 + num_ints + k];
    if (!ParseDouble(t, &(*doubles)[k])) {
      *error = where + tokens[0] + " field " + std::to_string(1 + num_ints + k) + " '" + t +
               "' is not a finite number";
      return false;
    }
  }
  return true;
}

bool UpperTriangleToInformation(const double* upper, int n, const std::string& where,
                                Eigen::MatrixXd* information, std::string* error) {
  information->resize(n, n);
  int k = 0;
  for (int r = 0; r < n; ++r) {
    for (int c = r; c < n; ++c, ++k) {
      (*information)(r, c) = upper[k];
      (*information)(c, r) = upper[k];
    }
  }
  Eigen::LLT<Eigen::MatrixXd> llt(*information);
  if (llt.info() != Eigen::Success) {
    std::ostringstream diagonal;
    diagonal << information->diagonal().transpose();
    *error = where + "the information matrix is not positive definite (diagonal " +
             diagonal.str() + ")";
    return false;
  }
  return true;
}

bool MakeQuaternion(double x, double y, double z, double w, const std::string& where,
                    Eigen::Quaterniond* q, std::string* error) {
  // Divided by its largest |component| first: the plain norm of (1e308, 0,
  // 0, 1) overflows to ∞ and would normalise it to zero.
  const Eigen::Vector4d raw(x, y, z, w);
  const double largest = raw.cwiseAbs().maxCoeff();
  if (!(raw.stableNorm() > 1e-12)) {
    *error = where + "the quaternion (qx qy qz qw) is zero (norm below 1e-12)";
    return false;
  }
  const Eigen::Vector4d unit = (raw / largest).normalized();
  *q = Eigen::Quaterniond(unit[3], unit[0], unit[1], unit[2]);
  return true;
}

}  // namespace

bool ParseG2o(std::istream& in, const std::string& name, PoseGraph* graph, std::string* error) {
  std::map<int, Pose2d> vertices2d;
  std::map<int, Pose3d> vertices3d;
  std::map<int, int> vertex_lines;
  std::vector<RawEdge> edges;
  std::vector<std::pair<int, int>> fixes;  // id, line
  int dimension = 0;
  int dimension_line = 0;

  std::string text;
  int line = 0;
  std::vector<int> ints;
  std::vector<double> d;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream tokenizer(text);
    std::vector<std::string> tokens;
    for (std::string t; tokenizer >> t;) tokens.push_back(t);
    if (tokens.empty()) continue;
    const std::string where = Where(name, line);
    const std::string& tag = tokens[0];
    int record_dimension = 0;
    if (tag == "VERTEX_SE2" || tag == "EDGE_SE2") {
      record_dimension = 2;
    } else if (tag == "VERTEX_SE3:QUAT" || tag == "EDGE_SE3:QUAT") {
      record_dimension = 3;
    } else if (tag != "FIX") {
      *error = where + "unknown record '" + tag +
               "'; expected VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT, EDGE_SE3:QUAT or FIX";
      return false;
    }
    if (record_dimension != 0) {
      if (dimension == 0) {
        dimension = record_dimension;
        dimension_line = line;
      } else if (dimension != record_dimension) {
        *error = where + tag + " in a " + std::to_string(dimension) + "D graph (line " +
                 std::to_string(dimension_line) + " was " + std::to_string(dimension) +
                 "D); a file holds one kind";
        return false;
      }
    }

    if (tag == "FIX") {
      if (!ParseFields(tokens, 1, 0, where, &ints, &d, error)) return false;
      fixes.emplace_back(ints[0], line);
    } else if (tag == "VERTEX_SE2" || tag == "VERTEX_SE3:QUAT") {
      const bool is2d = tag == "VERTEX_SE2";
      if (!ParseFields(tokens, 1, is2d ? 3 : 7, where, &ints, &d, error)) return false;
      const int id = ints[0];
      if (vertex_lines.count(id) != 0) {
        *error = where + "vertex " + std::to_string(id) + " was already defined on line " +
                 std::to_string(vertex_lines[id]);
        return false;
      }
      vertex_lines[id] = line;
      if (is2d) {
        Pose2d pose;
        pose.p = Eigen::Vector2d(d[0], d[1]);
        pose.theta = NormalizeAngle(d[2]);
        vertices2d[id] = pose;
      } else {
        Pose3d pose;
        pose.p = Eigen::Vector3d(d[0], d[1], d[2]);
        if (!MakeQuaternion(d[3], d[4], d[5], d[6], where, &pose.q, error)) return false;
        vertices3d[id] = pose;
      }
    } else {
      const bool is2d = tag == "EDGE_SE2";
      const int n = is2d ? 3 : 6;
      const int num_pose = is2d ? 3 : 7;
      if (!ParseFields(tokens, 2, num_pose + n * (n + 1) / 2, where, &ints, &d, error)) {
        return false;
      }
      RawEdge e;
      e.from_id = ints[0];
      e.to_id = ints[1];
      e.line = line;
      if (e.from_id == e.to_id) {
        *error = where + tag + " joins vertex " + std::to_string(e.from_id) + " to itself";
        return false;
      }
      if (is2d) {
        e.z2.p = Eigen::Vector2d(d[0], d[1]);
        e.z2.theta = NormalizeAngle(d[2]);
      } else {
        e.z3.p = Eigen::Vector3d(d[0], d[1], d[2]);
        if (!MakeQuaternion(d[3], d[4], d[5], d[6], where, &e.z3.q, error)) return false;
      }
      if (!UpperTriangleToInformation(&d[num_pose], n, where, &e.information, error)) {
        return false;
      }
      edges.push_back(std::move(e));
    }
  }
  if (in.bad()) {
    *error = name + ": read error after line " + std::to_string(line);
    return false;
  }
  if (edges.empty()) {
    *error = name + ": no EDGE_SE2 or EDGE_SE3:QUAT record in " + std::to_string(line) +
             " lines; a pose graph needs edges";
    return false;
  }

  // Poses: every id seen in a vertex or an edge, in increasing order.
  std::map<int, int> index;
  for (const auto& [id, unused] : vertex_lines) index[id] = 0;
  for (const RawEdge& e : edges) {
    index[e.from_id] = 0;
    index[e.to_id] = 0;
  }
  PoseGraph result;
  result.dimension = dimension;
  result.vertices.dimension = dimension;
  for (auto& [id, k] : index) {
    k = static_cast<int>(result.ids.size());
    result.ids.push_back(id);
    result.has_vertex.push_back(vertex_lines.count(id) != 0);
    if (dimension == 2) {
      const auto it = vertices2d.find(id);
      result.vertices.poses2d.push_back(it == vertices2d.end() ? Pose2d() : it->second);
    } else {
      const auto it = vertices3d.find(id);
      result.vertices.poses3d.push_back(it == vertices3d.end() ? Pose3d() : it->second);
    }
  }
  result.is_fixed.assign(result.ids.size(), false);
  for (const auto& [id, fix_line] : fixes) {
    const auto it = index.find(id);
    if (it == index.end()) {
      *error = Where(name, fix_line) + "FIX names vertex " + std::to_string(id) +
               ", which no vertex or edge has";
      return false;
    }
    result.is_fixed[it->second] = true;
  }
  for (const RawEdge& raw : edges) {
    Edge e;
    e.from = index[raw.from_id];
    e.to = index[raw.to_id];
    e.measurement2d = raw.z2;
    e.measurement3d = raw.z3;
    e.information = raw.information;
    e.is_odometry = std::abs(static_cast<long>(raw.to_id) - raw.from_id) == 1;
    e.line = raw.line;
    result.edges.push_back(std::move(e));
  }
  *graph = std::move(result);
  return true;
}

bool ReadG2o(const std::string& path, PoseGraph* graph, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open for reading";
    return false;
  }
  return ParseG2o(in, path, graph, error);
}

namespace {

void WritePose(std::ostream& out, const Pose2d& p) {
  out << p.p.x() << ' ' << p.p.y() << ' ' << p.theta;
}
void WritePose(std::ostream& out, const Pose3d& p) {
  out << p.p.x() << ' ' << p.p.y() << ' ' << p.p.z() << ' ' << p.q.x() << ' ' << p.q.y() << ' '
      << p.q.z() << ' ' << p.q.w();
}

}  // namespace

bool WriteG2o(const std::string& path, const PoseGraph& graph, const Trajectory& vertices,
              std::string* error) {
  std::ofstream out(path);
  if (!out) {
    *error = path + ": cannot open for writing";
    return false;
  }
  out << std::setprecision(17);
  const bool is2d = graph.dimension == 2;
  for (int k = 0; k < graph.NumPoses(); ++k) {
    out << (is2d ? "VERTEX_SE2 " : "VERTEX_SE3:QUAT ") << graph.ids[k] << ' ';
    if (is2d) {
      WritePose(out, vertices.poses2d[k]);
    } else {
      WritePose(out, vertices.poses3d[k]);
    }
    out << '\n';
  }
  for (const Edge& e : graph.edges) {
    out << (is2d ? "EDGE_SE2 " : "EDGE_SE3:QUAT ") << graph.ids[e.from] << ' ' << graph.ids[e.to]
        << ' ';
    if (is2d) {
      WritePose(out, e.measurement2d);
    } else {
      WritePose(out, e.measurement3d);
    }
    for (int r = 0; r < e.information.rows(); ++r) {
      for (int c = r; c < e.information.cols(); ++c) out << ' ' << e.information(r, c);
    }
    out << '\n';
  }
  for (int k = 0; k < graph.NumPoses(); ++k) {
    if (graph.is_fixed[k]) out << "FIX " << graph.ids[k] << '\n';
  }
  out.flush();
  if (!out) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

bool WriteTrajectoryCsv(const std::string& path, const PoseGraph& graph,
                        const Trajectory& trajectory, std::string* error) {
  std::ofstream out(path);
  if (!out) {
    *error = path + ": cannot open for writing";
    return false;
  }
  out << std::setprecision(17);
  const bool is2d = graph.dimension == 2;
  out << (is2d ? "id,x,y,theta\n" : "id,x,y,z,qx,qy,qz,qw\n");
  for (int k = 0; k < trajectory.size(); ++k) {
    out << graph.ids[k];
    if (is2d) {
      const Pose2d& p = trajectory.poses2d[k];
      out << ',' << p.p.x() << ',' << p.p.y() << ',' << p.theta;
    } else {
      const Pose3d& p = trajectory.poses3d[k];
      out << ',' << p.p.x() << ',' << p.p.y() << ',' << p.p.z() << ',' << p.q.x() << ','
          << p.q.y() << ',' << p.q.z() << ',' << p.q.w();
    }
    out << '\n';
  }
  out.flush();
  if (!out) {
    *error = path + ": write failed";
    return false;
  }
  return true;
}

bool ReadTrajectoryCsv(const std::string& path, const PoseGraph& graph, Trajectory* trajectory,
                       std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open for reading";
    return false;
  }
  const bool is2d = graph.dimension == 2;
  const int fields = is2d ? 4 : 8;
  Trajectory t;
  t.dimension = graph.dimension;
  std::string text;
  std::getline(in, text);  // header
  int line = 1;
  while (std::getline(in, text)) {
    ++line;
    if (text.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(text);
    for (std::string token; std::getline(ss, token, ',');) {
      double x = 0.0;
      if (!ParseDouble(token, &x)) {
        *error = Where(path, line) + "'" + token + "' is not a finite number";
        return false;
      }
      v.push_back(x);
    }
    if (static_cast<int>(v.size()) != fields) {
      *error = Where(path, line) + "expected " + std::to_string(fields) + " fields, got " +
               std::to_string(v.size());
      return false;
    }
    const int k = t.size();
    if (k >= graph.NumPoses() || static_cast<int>(v[0]) != graph.ids[k]) {
      *error = Where(path, line) + "pose id " + std::to_string(static_cast<int>(v[0])) +
               " does not match the graph's pose " + std::to_string(k);
      return false;
    }
    if (is2d) {
      Pose2d p;
      p.p = Eigen::Vector2d(v[1], v[2]);
      p.theta = v[3];
      t.poses2d.push_back(p);
    } else {
      Pose3d p;
      p.p = Eigen::Vector3d(v[1], v[2], v[3]);
      p.q = Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized();
      t.poses3d.push_back(p);
    }
  }
  if (t.size() != graph.NumPoses()) {
    *error = path + ": " + std::to_string(t.size()) + " poses, the graph has " +
             std::to_string(graph.NumPoses());
    return false;
  }
  *trajectory = std::move(t);
  return true;
}

}  // namespace pose_graph
}  // namespace ceres_asker
