// Tests of the g2o reader and writer (examples/pose_graph/g2o_io.h) and of the
// chained-odometry guess (chained_odometry.h): every record type, ids without
// a VERTEX line, FIX, and every malformed input refused with file, line and
// what was expected.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "examples/pose_graph/chained_odometry.h"
#include "examples/pose_graph/g2o_io.h"
#include "examples/pose_graph/synthetic_graph.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "scoped_temp_dir.h"

namespace ceres_asker {
namespace pose_graph {
namespace {

using ::testing::HasSubstr;

constexpr char kInfo2d[] = " 100 0 0 100 0 1000";
constexpr char kInfo3d[] =
    " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4";

bool Parse(const std::string& text, PoseGraph* graph, std::string* error) {
  std::istringstream in(text);
  return ParseG2o(in, "test.g2o", graph, error);
}

std::string ParseError(const std::string& text) {
  PoseGraph graph;
  std::string error;
  EXPECT_FALSE(Parse(text, &graph, &error)) << "accepted:\n" << text;
  return error;
}

TEST(G2oReader, ReadsA2dGraphWithOdometryAndALoopClosure) {
  const std::string text = std::string("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0.5\n") +
                           "VERTEX_SE2 2 2 0 0\n\nEDGE_SE2 0 1 1 0 0.5" + kInfo2d +
                           "\nEDGE_SE2 1 2 1 0 -0.5" + kInfo2d + "\nEDGE_SE2 0 2 2 0 0" + kInfo2d +
                           "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  EXPECT_EQ(graph.dimension, 2);
  EXPECT_EQ(graph.NumPoses(), 3);
  ASSERT_EQ(graph.edges.size(), 3u);
  EXPECT_TRUE(graph.edges[0].is_odometry);
  EXPECT_TRUE(graph.edges[1].is_odometry);
  EXPECT_FALSE(graph.edges[2].is_odometry);
  EXPECT_EQ(graph.NumLoopClosures(), 1);
  EXPECT_EQ(graph.edges[2].line, 7);
  EXPECT_DOUBLE_EQ(graph.vertices.poses2d[1].theta, 0.5);
  EXPECT_DOUBLE_EQ(graph.edges[0].information(2, 2), 1000.0);
  EXPECT_DOUBLE_EQ(graph.edges[0].information(1, 0), 0.0);
}

TEST(G2oReader, ReadsA3dGraphAndNormalisesQuaternions) {
  const std::string text = std::string("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n") +
                           "VERTEX_SE3:QUAT 1 1 2 3 0 0 0 2\n" +
                           "EDGE_SE3:QUAT 0 1 1 2 3 0 0 0.6 0.8" + kInfo3d + "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  EXPECT_EQ(graph.dimension, 3);
  EXPECT_DOUBLE_EQ(graph.vertices.poses3d[1].q.w(), 1.0);
  EXPECT_DOUBLE_EQ(graph.edges[0].measurement3d.q.z(), 0.6);
  EXPECT_DOUBLE_EQ(graph.edges[0].information(3, 3), 4.0);
  EXPECT_DOUBLE_EQ(graph.edges[0].information(0, 0), 1.0);
}

TEST(G2oReader, UpperTriangleFillsBothHalves) {
  const std::string text =
      std::string("EDGE_SE2 0 1 1 0 0 10 1 2 20 3 30\n");
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  const Eigen::MatrixXd& info = graph.edges[0].information;
  EXPECT_EQ(info(0, 1), 1.0);
  EXPECT_EQ(info(1, 0), 1.0);
  EXPECT_EQ(info(0, 2), 2.0);
  EXPECT_EQ(info(2, 0), 2.0);
  EXPECT_EQ(info(1, 2), 3.0);
  EXPECT_EQ(info(2, 1), 3.0);
}

TEST(G2oReader, EdgesToIdsWithoutVerticesAreChainedFromOdometry) {
  // Only vertex 0 exists; 1 and 2 are known from the odometry alone.
  const std::string text = std::string("VERTEX_SE2 0 1 1 0\n") + "EDGE_SE2 0 1 1 0 1.5707963267948966" +
                           kInfo2d + "\nEDGE_SE2 2 1 -1 0 0" + kInfo2d + "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  ASSERT_EQ(graph.NumPoses(), 3);
  EXPECT_TRUE(graph.has_vertex[0]);
  EXPECT_FALSE(graph.has_vertex[1]);
  Trajectory guess;
  ASSERT_TRUE(ChainOdometry(graph, &guess, &error)) << error;
  // Pose 1: one metre ahead of (1, 1), turned left by 90°.
  EXPECT_NEAR(guess.poses2d[1].p.x(), 2.0, 1e-12);
  EXPECT_NEAR(guess.poses2d[1].p.y(), 1.0, 1e-12);
  EXPECT_NEAR(guess.poses2d[1].theta, M_PI / 2, 1e-12);
  // Pose 2: the edge 2 → 1 says 1 is one metre behind 2, so 2 is one metre
  // further along pose 1's heading (+y).
  EXPECT_NEAR(guess.poses2d[2].p.x(), 2.0, 1e-12);
  EXPECT_NEAR(guess.poses2d[2].p.y(), 2.0, 1e-12);
}

TEST(G2oReader, ChainingIgnoresTheFilesVertices) {
  const std::string text = std::string("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 5 5 1\n") +
                           "EDGE_SE2 0 1 1 0 0" + kInfo2d + "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  Trajectory guess;
  ASSERT_TRUE(ChainOdometry(graph, &guess, &error)) << error;
  EXPECT_NEAR(guess.poses2d[1].p.x(), 1.0, 1e-12);
  EXPECT_NEAR(guess.poses2d[1].p.y(), 0.0, 1e-12);
}

TEST(G2oReader, APoseWithNeitherVertexNorOdometryCannotBeGuessed) {
  const std::string text = std::string("VERTEX_SE2 0 0 0 0\n") + "EDGE_SE2 0 5 1 0 0" + kInfo2d +
                           "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  Trajectory guess;
  EXPECT_FALSE(ChainOdometry(graph, &guess, &error));
  EXPECT_THAT(error, HasSubstr("pose id 5 has no VERTEX line and no odometry edge from id 0"));
}

TEST(G2oReader, FixMarksPoses) {
  const std::string text = std::string("EDGE_SE2 0 1 1 0 0") + kInfo2d + "\nFIX 1\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  EXPECT_FALSE(graph.is_fixed[0]);
  EXPECT_TRUE(graph.is_fixed[1]);
}

TEST(G2oReader, RefusesUnknownRecordsWithFileAndLine) {
  EXPECT_THAT(ParseError("VERTEX_SE2 0 0 0 0\nVERTEX_XY 1 2 3\n"),
              HasSubstr("test.g2o:2: unknown record 'VERTEX_XY'; expected VERTEX_SE2, EDGE_SE2, "
                        "VERTEX_SE3:QUAT, EDGE_SE3:QUAT or FIX"));
}

TEST(G2oReader, RefusesAWrongNumberOfFields) {
  EXPECT_THAT(ParseError("EDGE_SE2 0 1 1 0 0 1 0 0\n"),
              HasSubstr("test.g2o:1: EDGE_SE2 expects 11 fields after the tag (2 id(s), 9 "
                        "numbers), got 8"));
  EXPECT_THAT(ParseError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0\n"),
              HasSubstr("test.g2o:1: VERTEX_SE3:QUAT expects 8 fields"));
}

TEST(G2oReader, RefusesNonNumbersAndBadIds) {
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 0 1 1 x 0") + kInfo2d + "\n"),
              HasSubstr("test.g2o:1: EDGE_SE2 field 4 'x' is not a finite number"));
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 0 -1 1 0 0") + kInfo2d + "\n"),
              HasSubstr("field 2 '-1' is not a non-negative integer id"));
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 0 1 nan 0 0") + kInfo2d + "\n"),
              HasSubstr("'nan' is not a finite number"));
}

TEST(G2oReader, RefusesMixing2dAnd3d) {
  EXPECT_THAT(ParseError(std::string("VERTEX_SE2 0 0 0 0\nVERTEX_SE3:QUAT 1 0 0 0 0 0 0 1\n")),
              HasSubstr("test.g2o:2: VERTEX_SE3:QUAT in a 2D graph (line 1 was 2D)"));
}

TEST(G2oReader, RefusesDuplicateVerticesAndSelfEdges) {
  EXPECT_THAT(ParseError("VERTEX_SE2 3 0 0 0\nVERTEX_SE2 3 1 0 0\n"),
              HasSubstr("test.g2o:2: vertex 3 was already defined on line 1"));
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 4 4 1 0 0") + kInfo2d + "\n"),
              HasSubstr("test.g2o:1: EDGE_SE2 joins vertex 4 to itself"));
}

TEST(G2oReader, RefusesInformationThatIsNotPositiveDefinite) {
  EXPECT_THAT(ParseError("EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n"),
              HasSubstr("test.g2o:1: the information matrix is not positive definite"));
}

TEST(G2oReader, RefusesZeroQuaternions) {
  EXPECT_THAT(ParseError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n"),
              HasSubstr("test.g2o:1: the quaternion (qx qy qz qw) is zero"));
}

// Found by tests/fuzz/g2o_reader_fuzzer (reproducers in
// tests/fuzz/g2o_crashes/): a component near the largest double made the
// norm overflow, and the quaternion came out as zero.
TEST(G2oReader, NormalisesQuaternionsWhoseNormOverflows) {
  const std::string text = std::string("EDGE_SE3:QUAT 0 1 1 0 0 1e308 0 1e308 1") + kInfo3d +
                           "\nVERTEX_SE3:QUAT 1 0 0 0 0 0 -1.5e308 1\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  const Eigen::Quaterniond& q = graph.edges[0].measurement3d.q;
  EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  EXPECT_NEAR(q.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q.z(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(graph.vertices.poses3d[1].q.z(), -1.0, 1e-15);
}

// Found by the fuzzer: such a quaternion has components below the smallest
// normal double, which the writer wrote and the reader then refused.
TEST(G2oReader, ReadsNumbersBelowTheSmallestNormalDoubleButNotBeyondTheLargest) {
  const std::string text = std::string("EDGE_SE2 0 1 1e-310 2.5e-320 0") + kInfo2d + "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  EXPECT_EQ(graph.edges[0].measurement2d.p.x(), 1e-310);
  EXPECT_EQ(graph.edges[0].measurement2d.p.y(), 2.5e-320);
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 0 1 1e309 0 0") + kInfo2d + "\n"),
              HasSubstr("test.g2o:1: EDGE_SE2 field 3 '1e309' is not a finite number"));
}

// Found by the fuzzer: atan2 returns −π for an angle of −π, outside the
// documented (−π, π].
TEST(G2oReader, AnglesOfMinusPiComeBackAsPi) {
  const std::string text = std::string("VERTEX_SE2 0 0 0 -3.141592653589793\n") +
                           "EDGE_SE2 0 1 1 0 -3.1415926535897931" + kInfo2d + "\n";
  PoseGraph graph;
  std::string error;
  ASSERT_TRUE(Parse(text, &graph, &error)) << error;
  EXPECT_EQ(graph.vertices.poses2d[0].theta, M_PI);
  EXPECT_EQ(graph.edges[0].measurement2d.theta, M_PI);
  EXPECT_EQ(NormalizeAngle(-M_PI), M_PI);
  EXPECT_EQ(NormalizeAngle(M_PI), M_PI);
  EXPECT_GT(NormalizeAngle(-3.0 * M_PI), -M_PI);  // −π + 3.7e-16 (−3π rounded)
}

TEST(G2oReader, RefusesAFileWithoutEdgesAndFixOfUnknownIds) {
  EXPECT_THAT(ParseError("VERTEX_SE2 0 0 0 0\n"), HasSubstr("test.g2o: no EDGE_SE2 or EDGE_SE3:QUAT"));
  EXPECT_THAT(ParseError(std::string("EDGE_SE2 0 1 1 0 0") + kInfo2d + "\nFIX 9\n"),
              HasSubstr("test.g2o:2: FIX names vertex 9"));
}

TEST(G2oReader, SaysWhichFileCannotBeOpened) {
  PoseGraph graph;
  std::string error;
  EXPECT_FALSE(ReadG2o("/nonexistent/graph.g2o", &graph, &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/graph.g2o: cannot open"));
}

void ExpectSameGraph(const PoseGraph& a, const PoseGraph& b) {
  ASSERT_EQ(a.NumPoses(), b.NumPoses());
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (size_t e = 0; e < a.edges.size(); ++e) {
    EXPECT_EQ(a.edges[e].from, b.edges[e].from);
    EXPECT_EQ(a.edges[e].to, b.edges[e].to);
    EXPECT_EQ(a.edges[e].is_odometry, b.edges[e].is_odometry);
    EXPECT_EQ(a.edges[e].information, b.edges[e].information);
    if (a.dimension == 2) {
      EXPECT_EQ(a.edges[e].measurement2d.p, b.edges[e].measurement2d.p);
      EXPECT_NEAR(a.edges[e].measurement2d.theta, b.edges[e].measurement2d.theta, 1e-15);
    } else {
      EXPECT_EQ(a.edges[e].measurement3d.p, b.edges[e].measurement3d.p);
      EXPECT_NEAR(a.edges[e].measurement3d.q.angularDistance(b.edges[e].measurement3d.q), 0.0,
                  1e-7);
    }
  }
}

TEST(G2oWriter, RoundTripsGeneratedGraphsAndTrajectories) {
  testing_util::ScopedTempDir dir("pose_graph_io_test");
  for (int dimension : {2, 3}) {
    SyntheticGraphOptions options;
    options.dimension = dimension;
    options.num_poses = 60;
    Trajectory truth;
    const PoseGraph graph = MakeSyntheticGraph(options, &truth);
    const std::string path = dir.path() + "/graph.g2o";
    std::string error;
    ASSERT_TRUE(WriteG2o(path, graph, truth, &error)) << error;
    PoseGraph back;
    ASSERT_TRUE(ReadG2o(path, &back, &error)) << error;
    ExpectSameGraph(graph, back);

    const std::string csv = dir.path() + "/trajectory.csv";
    ASSERT_TRUE(WriteTrajectoryCsv(csv, graph, truth, &error)) << error;
    Trajectory read;
    ASSERT_TRUE(ReadTrajectoryCsv(csv, graph, &read, &error)) << error;
    ASSERT_EQ(read.size(), truth.size());
    for (int k = 0; k < read.size(); ++k) {
      EXPECT_EQ(read.Position(k), truth.Position(k));
    }
  }
}

}  // namespace
}  // namespace pose_graph
}  // namespace ceres_asker
