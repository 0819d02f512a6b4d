// Reading and writing pose graphs in g2o's text format.
//
// Records read (one per line, tokens separated by white space; blank lines are
// skipped):
//   VERTEX_SE2 id x y θ
//   EDGE_SE2 i j dx dy dθ I11 I12 I13 I22 I23 I33          (upper triangle)
//   VERTEX_SE3:QUAT id x y z qx qy qz qw
//   EDGE_SE3:QUAT i j dx dy dz dqx dqy dqz dqw I11 … I66  (21, upper triangle,
//                                                         translation first)
//   FIX id
// Numbers: any token strtod reads whole to a finite double (subnormals
// included; beyond ±DBL_MAX is refused). Quaternions are normalised.
// Anything else — another record type, a missing or non-numeric field, 2D and
// 3D records in one file, a duplicate vertex, an edge from a pose to itself,
// an information matrix that is not positive definite, a zero quaternion —
// is refused with the file, the line and what was expected.
//
// Ids need not be contiguous and an edge may name an id that has no VERTEX
// line: the poses are all ids seen, in increasing order. Odometry is an edge
// between consecutive ids.
#ifndef CERES_ASKER_EXAMPLES_POSE_GRAPH_G2O_IO_H_
#define CERES_ASKER_EXAMPLES_POSE_GRAPH_G2O_IO_H_

#include <istream>
#include <string>

#include "examples/pose_graph/pose_graph.h"

namespace ceres_asker {
namespace pose_graph {

// Parses g2o text from `in`; `name` is used in messages ("name:line: …").
// False with *error on the first problem; *graph is then unspecified.
bool ParseG2o(std::istream& in, const std::string& name, PoseGraph* graph, std::string* error);
bool ReadG2o(const std::string& path, PoseGraph* graph, std::string* error);

// Writes the graph with `vertices` as its VERTEX lines (e.g. the initial
// guess), every edge and a FIX line for every fixed pose, with 17 significant
// digits so that reading it back gives the same numbers.
bool WriteG2o(const std::string& path, const PoseGraph& graph, const Trajectory& vertices,
              std::string* error);

// One line per pose: "id,x,y,theta" (2D) or "id,x,y,z,qx,qy,qz,qw" (3D),
// after a header line. The benchmark reads these.
bool WriteTrajectoryCsv(const std::string& path, const PoseGraph& graph,
                        const Trajectory& trajectory, std::string* error);
bool ReadTrajectoryCsv(const std::string& path, const PoseGraph& graph, Trajectory* trajectory,
                       std::string* error);

}  // namespace pose_graph
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_POSE_GRAPH_G2O_IO_H_
