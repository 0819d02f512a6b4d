// Tests of the pose-graph problem (examples/pose_graph/problem_builder.h,
// edge_residuals.h, angle_manifold.h): the whitening against a hand
// computation, the manifold updates, the gauge, which edges are robust and at
// which threshold.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>

#include "ceres/manifold.h"
#include "ceres/problem.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "examples/pose_graph/angle_manifold.h"
#include "examples/pose_graph/chained_odometry.h"
#include "examples/pose_graph/edge_residuals.h"
#include "examples/pose_graph/outliers.h"
#include "examples/pose_graph/problem_builder.h"
#include "examples/pose_graph/runner.h"
#include "examples/pose_graph/synthetic_graph.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace pose_graph {
namespace {

TEST(EdgeResidual, WhitenedSquaredNormIsTheMahalanobisError2d) {
  // Pose a at (1, 2) heading 90°, pose b at (1, 5) heading 100°: in a's frame
  // b is 3 m straight ahead (x = 3, y = 0) and turned by 10°.
  const double p_a[2] = {1.0, 2.0};
  const double theta_a[1] = {M_PI / 2};
  const double p_b[2] = {1.0, 5.0};
  const double theta_b[1] = {M_PI / 2 + 10.0 * M_PI / 180.0};
  Pose2d z;
  z.p = Eigen::Vector2d(2.5, 0.5);
  z.theta = 0.0;
  Eigen::Matrix3d information;
  information << 4, 1, 0.5, 1, 3, 0.2, 0.5, 0.2, 2;
  const Edge2dResidual residual(z, information);
  double r[3];
  ASSERT_TRUE(residual(p_a, theta_a, p_b, theta_b, r));
  // By hand: e = (3 − 2.5, 0 − 0.5, 10°) = (0.5, −0.5, 0.174533).
  const Eigen::Vector3d e(0.5, -0.5, 10.0 * M_PI / 180.0);
  const double mahalanobis = e.dot(information * e);
  EXPECT_NEAR(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], mahalanobis, 1e-12);
  // The factor is upper triangular: the last residual depends on e(2) alone.
  const Eigen::MatrixXd u = SqrtInformation(information);
  EXPECT_EQ(u(1, 0), 0.0);
  EXPECT_NEAR(r[2], u(2, 2) * e(2), 1e-12);
  EXPECT_NEAR((u.transpose() * u - information).norm(), 0.0, 1e-12);
}

TEST(EdgeResidual, AnglesWrapAroundInTheResidual2d) {
  const double p[2] = {0.0, 0.0};
  const double theta_a[1] = {M_PI - 0.01};
  const double theta_b[1] = {-M_PI + 0.01};
  Pose2d z;  // identity
  const Edge2dResidual residual(z, Eigen::Matrix3d::Identity());
  double r[3];
  ASSERT_TRUE(residual(p, theta_a, p, theta_b, r));
  EXPECT_NEAR(r[2], 0.02, 1e-12);
}

TEST(EdgeResidual, WhitenedSquaredNormIsTheMahalanobisError3d) {
  // b is a rotated by 0.2 rad about z and moved by (1, 2, 3) in a's frame;
  // the measurement says 0.15 rad and (1, 2, 2.5).
  const Eigen::Quaterniond q_a(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d p_a(0.5, -1.0, 2.0);
  const Eigen::Quaterniond q_rel(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d t_rel(1.0, 2.0, 3.0);
  const Eigen::Quaterniond q_b = q_a * q_rel;
  const Eigen::Vector3d p_b = p_a + q_a * t_rel;
  Pose3d z;
  z.p = Eigen::Vector3d(1.0, 2.0, 2.5);
  z.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitZ()));
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
  information(0, 0) = 9.0;
  information(2, 2) = 4.0;
  information(2, 5) = information(5, 2) = 1.0;
  information(5, 5) = 100.0;
  const Edge3dResidual residual(z, information);
  double r[6];
  ASSERT_TRUE(residual(p_a.data(), q_a.coeffs().data(), p_b.data(), q_b.coeffs().data(), r));
  // By hand: translation error (0, 0, 0.5); rotation error 2 vec(Δq) with
  // Δq = 0.05 rad about −z, i.e. (0, 0, −2 sin(0.025)).
  Eigen::Matrix<double, 6, 1> e;
  e << 0.0, 0.0, 0.5, 0.0, 0.0, -2.0 * std::sin(0.025);
  double sum = 0.0;
  for (double v : r) sum += v * v;
  EXPECT_NEAR(sum, e.dot(information * e), 1e-12);
}

// The written-out Jacobians against automatic differentiation of the same
// residual, in all 14 ambient coordinates: at random poses and edges, off the
// unit sphere (Ceres evaluates there too: a trial point's quaternion before
// the manifold normalises it, and the ambient derivatives are what it
// projects), and on both sides of the Δ.w sign flip.
TEST(EdgeResidual, WrittenOutJacobiansAreTheAutomaticOnes3d) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto random_quaternion = [&]() {
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    return q.normalized();
  };
  int flipped = 0, unflipped = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Pose3d z;
    z.p = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    z.q = random_quaternion();
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Random();
    const Eigen::Matrix<double, 6, 6> information =
        a * a.transpose() + Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Vector3d p_a(normal(rng), normal(rng), normal(rng));
    Eigen::Vector3d p_b(normal(rng), normal(rng), normal(rng));
    Eigen::Quaterniond q_a = random_quaternion();
    Eigen::Quaterniond q_b = random_quaternion();
    if (trial % 3 == 1) {  // off the unit sphere
      q_a.coeffs() *= 1.3;
      q_b.coeffs() *= 0.8;
    }
    const double* parameters[4] = {p_a.data(), q_a.coeffs().data(), p_b.data(),
                                   q_b.coeffs().data()};
    std::unique_ptr<ceres::CostFunction> automatic(Edge3dResidual::Create(z, information));
    const Edge3dCostFunction written(z, information);
    double r_auto[6], r_written[6];
    double j_auto[4][24], j_written[4][24];
    double* ja[4] = {j_auto[0], j_auto[1], j_auto[2], j_auto[3]};
    double* jw[4] = {j_written[0], j_written[1], j_written[2], j_written[3]};
    ASSERT_TRUE(automatic->Evaluate(parameters, r_auto, ja));
    ASSERT_TRUE(written.Evaluate(parameters, r_written, jw));
    double scale = 1.0;
    for (double v : r_auto) scale = std::max(scale, std::abs(v));
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(r_written[k], r_auto[k], 1e-12 * scale) << trial;
    const int sizes[4] = {3, 4, 3, 4};
    for (int b = 0; b < 4; ++b) {
      double jscale = 1.0;
      for (int k = 0; k < 6 * sizes[b]; ++k) jscale = std::max(jscale, std::abs(j_auto[b][k]));
      for (int k = 0; k < 6 * sizes[b]; ++k) {
        EXPECT_NEAR(j_written[b][k], j_auto[b][k], 1e-12 * jscale)
            << "trial " << trial << " block " << b << " entry " << k;
      }
    }
    // Residuals only, and a Jacobian asked for some blocks alone.
    double r_only[6];
    ASSERT_TRUE(written.Evaluate(parameters, r_only, nullptr));
    for (int k = 0; k < 6; ++k) EXPECT_EQ(r_only[k], r_written[k]);
    double j_one[24];
    double* some[4] = {nullptr, nullptr, nullptr, j_one};
    ASSERT_TRUE(written.Evaluate(parameters, r_only, some));
    for (int k = 0; k < 24; ++k) EXPECT_EQ(j_one[k], j_written[3][k]);
    const Eigen::Quaterniond delta = z.q * (q_a.conjugate() * q_b).conjugate();
    (delta.w() < 0.0 ? flipped : unflipped) += 1;
  }
  // Both branches of the sign were exercised.
  EXPECT_GT(flipped, 20);
  EXPECT_GT(unflipped, 20);
}

// The problem builder uses the written-out edge: its Jacobian, as Ceres
// evaluates it through the manifolds, is the automatic one's.
TEST(PoseGraphProblem, Uses3dEdgesWithTheAutomaticJacobian) {
  SyntheticGraphOptions options;
  options.dimension = 3;
  options.num_poses = 60;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kCauchy,
                                     RobustEdges::kLoopClosures, &error);
  ASSERT_NE(pg, nullptr) << error;
  ASSERT_EQ(pg->residual_blocks().size(), graph.edges.size());
  ceres::Problem* problem = pg->problem();
  // Ceres' evaluation (manifolds applied) against the same problem built
  // with the automatic edge, block by block.
  ceres::Problem automatic;
  std::vector<ceres::ResidualBlockId> automatic_blocks;
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    const ceres::ResidualBlockId id = pg->residual_blocks()[e];
    EXPECT_NE(dynamic_cast<const Edge3dCostFunction*>(problem->GetCostFunctionForResidualBlock(id)),
              nullptr)
        << "edge " << e;
    std::vector<double*> blocks;
    problem->GetParameterBlocksForResidualBlock(id, &blocks);
    for (double* b : blocks) {
      if (automatic.HasParameterBlock(b)) continue;
      const int size = problem->ParameterBlockSize(b);
      automatic.AddParameterBlock(b, size,
                                  size == 4 ? new ceres::EigenQuaternionManifold : nullptr);
      if (problem->IsParameterBlockConstant(b)) automatic.SetParameterBlockConstant(b);
    }
    automatic_blocks.push_back(automatic.AddResidualBlock(
        Edge3dResidual::Create(graph.edges[e].measurement3d, graph.edges[e].information), nullptr,
        blocks));
  }
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.residual_blocks = pg->residual_blocks();
  evaluate.apply_loss_function = false;
  std::vector<double> r_written, r_automatic;
  ceres::CRSMatrix j_written, j_automatic;
  // At the graph's vertices (the truth; the measurements are noisy, so the
  // residuals are not zero).
  ASSERT_TRUE(problem->Evaluate(evaluate, nullptr, &r_written, nullptr, &j_written));
  evaluate.residual_blocks = automatic_blocks;
  ASSERT_TRUE(automatic.Evaluate(evaluate, nullptr, &r_automatic, nullptr, &j_automatic));
  ASSERT_EQ(r_written.size(), r_automatic.size());
  for (size_t k = 0; k < r_written.size(); ++k) EXPECT_NEAR(r_written[k], r_automatic[k], 1e-10);
  ASSERT_EQ(j_written.values.size(), j_automatic.values.size());
  EXPECT_EQ(j_written.cols, j_automatic.cols);
  for (size_t k = 0; k < j_written.values.size(); ++k) {
    EXPECT_NEAR(j_written.values[k], j_automatic.values[k], 1e-9) << "entry " << k;
  }
}

TEST(AngleManifold, PlusNormalisesAndMinusTakesTheShortestTurn) {
  const AngleManifold manifold;
  double x = M_PI - 0.1;
  double delta = 0.3;
  double y = 0.0;
  ASSERT_TRUE(manifold.Plus(&x, &delta, &y));
  EXPECT_NEAR(y, -M_PI + 0.2, 1e-12);
  double back = 0.0;
  ASSERT_TRUE(manifold.Minus(&y, &x, &back));
  EXPECT_NEAR(back, 0.3, 1e-12);
  double jacobian = 0.0;
  ASSERT_TRUE(manifold.PlusJacobian(&x, &jacobian));
  EXPECT_EQ(jacobian, 1.0);
  ASSERT_TRUE(manifold.MinusJacobian(&x, &jacobian));
  EXPECT_EQ(jacobian, 1.0);
  // Many turns away still lands in (−π, π].
  delta = 20.0 * M_PI + 0.5;
  ASSERT_TRUE(manifold.Plus(&x, &delta, &y));
  EXPECT_NEAR(y, NormalizeAngle(M_PI - 0.1 + 0.5), 1e-9);
  EXPECT_LE(std::abs(y), M_PI);
}

PoseGraph SmallGraph(int dimension) {
  SyntheticGraphOptions options;
  options.dimension = dimension;
  options.num_poses = 80;
  return MakeSyntheticGraph(options, nullptr);
}

TEST(PoseGraphProblem, HoldsPoseZeroAndUsesTheManifolds) {
  for (int dimension : {2, 3}) {
    const PoseGraph graph = SmallGraph(dimension);
    std::string error;
    auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kSmoothTruncated,
                                       RobustEdges::kLoopClosures, &error);
    ASSERT_NE(pg, nullptr) << error;
    ceres::Problem* problem = pg->problem();
    EXPECT_EQ(problem->NumResidualBlocks(), static_cast<int>(graph.edges.size()));
    EXPECT_TRUE(problem->IsParameterBlockConstant(pg->position(0)));
    EXPECT_TRUE(problem->IsParameterBlockConstant(pg->orientation(0)));
    EXPECT_FALSE(problem->IsParameterBlockConstant(pg->position(1)));
    const ceres::Manifold* manifold = problem->GetManifold(pg->orientation(1));
    ASSERT_NE(manifold, nullptr);
    EXPECT_EQ(manifold->TangentSize(), dimension == 2 ? 1 : 3);
    if (dimension == 3) {
      EXPECT_NE(dynamic_cast<const ceres::EigenQuaternionManifold*>(manifold), nullptr);
      // Ceres' quaternion manifolds take δ to [cos|δ|, sin|δ| δ/|δ|] ⊗ q, a
      // rotation by 2|δ| (quaternion_manifold.h): a tangent step of 0.1
      // turns the orientation by 0.2 rad.
      const double* q = pg->orientation(1);
      const double delta[3] = {0.1, 0.0, 0.0};
      double moved[4];
      ASSERT_TRUE(manifold->Plus(q, delta, moved));
      const Eigen::Quaterniond before = Eigen::Map<const Eigen::Quaterniond>(q);
      const Eigen::Quaterniond after = Eigen::Map<const Eigen::Quaterniond>(moved);
      EXPECT_NEAR(before.angularDistance(after), 0.2, 1e-12);
      EXPECT_NEAR(after.norm(), 1.0, 1e-12);
    } else {
      EXPECT_NE(dynamic_cast<const AngleManifold*>(manifold), nullptr);
    }
  }
}

TEST(PoseGraphProblem, FixLinesHoldPosesToo) {
  PoseGraph graph = SmallGraph(2);
  graph.is_fixed[5] = true;
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kNone,
                                     RobustEdges::kLoopClosures, &error);
  ASSERT_NE(pg, nullptr) << error;
  EXPECT_TRUE(pg->problem()->IsParameterBlockConstant(pg->position(5)));
  EXPECT_FALSE(pg->problem()->IsParameterBlockConstant(pg->position(4)));
}

TEST(PoseGraphProblem, LoopClosuresAreRobustAtTheChiSquareThreshold) {
  EXPECT_NEAR(InlierThreshold(2) * InlierThreshold(2), 11.34, 0.005);
  EXPECT_NEAR(InlierThreshold(3) * InlierThreshold(3), 16.81, 0.005);
  for (RobustEdges mode : {RobustEdges::kLoopClosures, RobustEdges::kAll}) {
    // 80 poses of the 3-D walk close no loop; 200 close several.
    SyntheticGraphOptions options;
    options.dimension = 3;
    options.num_poses = 200;
    const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
    std::string error;
    auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kSmoothTruncated, mode,
                                       &error);
    ASSERT_NE(pg, nullptr) << error;
    int robust = 0;
    for (size_t e = 0; e < graph.edges.size(); ++e) {
      const bool expected = mode == RobustEdges::kAll || !graph.edges[e].is_odometry;
      EXPECT_EQ(pg->is_robust(static_cast<int>(e)), expected) << "edge " << e;
      const ceres::LossFunction* loss = pg->problem()->GetLossFunctionForResidualBlock(
          pg->residual_blocks()[e]);
      EXPECT_EQ(loss != nullptr, expected);
      if (loss != nullptr) {
        const auto* truncated = dynamic_cast<const SmoothTruncatedLoss*>(loss);
        ASSERT_NE(truncated, nullptr);
        EXPECT_DOUBLE_EQ(truncated->tau(), std::sqrt(kChiSquare99Dof6));
      }
      robust += expected ? 1 : 0;
    }
    EXPECT_GT(robust, 0);
  }
}

// The problem of a generated 200-pose graph of that dimension under the
// rule: its τ is `expected`, and every loop closure (and nothing else) has a
// SmoothTruncatedLoss with that τ.
::testing::AssertionResult EveryLoopClosureHasTheRulesThreshold(int dimension, ThresholdRule rule,
                                                                double expected) {
  SyntheticGraphOptions options;
  options.dimension = dimension;
  options.num_poses = 200;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kSmoothTruncated,
                                     RobustEdges::kLoopClosures, rule, &error);
  if (pg == nullptr) return ::testing::AssertionFailure() << error;
  if (pg->tau() != expected) {
    return ::testing::AssertionFailure() << "tau " << pg->tau() << " != " << expected;
  }
  int checked = 0;
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    const auto* truncated = dynamic_cast<const SmoothTruncatedLoss*>(
        pg->problem()->GetLossFunctionForResidualBlock(pg->residual_blocks()[e]));
    if (truncated == nullptr) continue;
    if (truncated->tau() != expected) {
      return ::testing::AssertionFailure() << "edge " << e << ": tau " << truncated->tau();
    }
    ++checked;
  }
  if (checked != graph.NumLoopClosures()) {
    return ::testing::AssertionFailure()
           << checked << " robust edges, " << graph.NumLoopClosures() << " loop closures";
  }
  return ::testing::AssertionSuccess();
}

TEST(PoseGraphProblem, TheConvexRuleTriplesTheSquaredThresholdForEveryKernelWithAScale) {
  EXPECT_DOUBLE_EQ(InlierThreshold(2, ThresholdRule::kConvexChiSquare99),
                   std::sqrt(3.0 * kChiSquare99Dof3));
  EXPECT_DOUBLE_EQ(InlierThreshold(3, ThresholdRule::kConvexChiSquare99),
                   std::sqrt(3.0 * kChiSquare99Dof6));
  ThresholdRule rule = ThresholdRule::kChiSquare99;
  ASSERT_TRUE(StringToThresholdRule("convex_chi2_99", &rule));
  EXPECT_EQ(rule, ThresholdRule::kConvexChiSquare99);
  ASSERT_TRUE(StringToThresholdRule("chi2_99", &rule));
  EXPECT_EQ(rule, ThresholdRule::kChiSquare99);
  EXPECT_FALSE(StringToThresholdRule("chi2", &rule));

  EXPECT_TRUE(EveryLoopClosureHasTheRulesThreshold(2, ThresholdRule::kConvexChiSquare99,
                                                   std::sqrt(3.0 * kChiSquare99Dof3)));
}

TEST(PoseGraphProblem, TheTlsRuleDoublesTheSquaredThreshold) {
  // τ²/4 (the smooth truncated kernel's cap) = χ²/2 (truncated least
  // squares' cap at the χ² threshold): τ² = 2·χ².
  for (int dimension : {2, 3}) {
    const double chi2 = dimension == 2 ? kChiSquare99Dof3 : kChiSquare99Dof6;
    const double tau = InlierThreshold(dimension, ThresholdRule::kTlsChiSquare99);
    EXPECT_DOUBLE_EQ(tau, std::sqrt(2.0 * chi2));
    EXPECT_NEAR(tau * tau / 4.0, chi2 / 2.0, 1e-12);
  }
  ThresholdRule rule = ThresholdRule::kChiSquare99;
  ASSERT_TRUE(StringToThresholdRule("tls_chi2_99", &rule));
  EXPECT_EQ(rule, ThresholdRule::kTlsChiSquare99);
  ASSERT_TRUE(StringToThresholdRule("convex_chi2_99", &rule));
  EXPECT_EQ(rule, ThresholdRule::kConvexChiSquare99);
  EXPECT_FALSE(StringToThresholdRule("tls", &rule));
  EXPECT_FALSE(StringToThresholdRule("tls_chi2_99 ", &rule));

  EXPECT_TRUE(EveryLoopClosureHasTheRulesThreshold(3, ThresholdRule::kTlsChiSquare99,
                                                   std::sqrt(2.0 * kChiSquare99Dof6)));
}

TEST(PoseGraphProblem, HeldStartWidthScaleKeepsTheChiSquareRulesStartWidth) {
  // By hand: s₀ = sqrt(26/√2 − 1) and sqrt(26/√3 − 1).
  EXPECT_NEAR(HeldStartWidthScale(ThresholdRule::kTlsChiSquare99, 5.0), 4.16951, 1e-5);
  EXPECT_NEAR(HeldStartWidthScale(ThresholdRule::kConvexChiSquare99, 5.0), 3.74314, 1e-5);
  EXPECT_DOUBLE_EQ(HeldStartWidthScale(ThresholdRule::kChiSquare99, 5.0), 5.0);
  // The width itself, (1 + s₀²)·τ, in both dimensions and for another s₀.
  for (ThresholdRule rule : {ThresholdRule::kChiSquare99, ThresholdRule::kTlsChiSquare99,
                             ThresholdRule::kConvexChiSquare99}) {
    for (int dimension : {2, 3}) {
      for (double s0 : {1.0, 5.0, 10.0}) {
        const double s = HeldStartWidthScale(rule, s0);
        EXPECT_NEAR((1.0 + s * s) * InlierThreshold(dimension, rule),
                    (1.0 + s0 * s0) * InlierThreshold(dimension), 1e-12 * (1.0 + s0 * s0));
      }
    }
  }
  // A χ² start narrower than the rule's own τ cannot be held: s₀ = 0.
  EXPECT_EQ(HeldStartWidthScale(ThresholdRule::kConvexChiSquare99, 0.5), 0.0);
}

TEST(RunMethod, HoldStartWidthSetsAskersInitialScale) {
  SyntheticGraphOptions options;
  options.num_poses = 80;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  RunOptions run;
  run.method = PoseGraphMethod::kAsker;
  run.max_num_iterations = 1;
  run.threshold_rule = ThresholdRule::kTlsChiSquare99;
  std::string error;
  RunResult result;
  ASSERT_TRUE(RunMethod(graph, graph.vertices, run, &result, &error)) << error;
  EXPECT_DOUBLE_EQ(result.initial_scale, Options().initial_scale);
  run.asker_hold_start_width = true;
  ASSERT_TRUE(RunMethod(graph, graph.vertices, run, &result, &error)) << error;
  EXPECT_DOUBLE_EQ(result.initial_scale,
                   HeldStartWidthScale(ThresholdRule::kTlsChiSquare99, Options().initial_scale));
  run.asker_initial_scale = 3.0;
  ASSERT_TRUE(RunMethod(graph, graph.vertices, run, &result, &error)) << error;
  EXPECT_DOUBLE_EQ(result.initial_scale, HeldStartWidthScale(ThresholdRule::kTlsChiSquare99, 3.0));
  // The data-driven s₀ (negative) and a held width contradict each other.
  run.asker_initial_scale = -1.0;
  EXPECT_FALSE(RunMethod(graph, graph.vertices, run, &result, &error));
}

// RunOptions::asker_initial_weight_floor reaches ASKER: from the chained
// start of a 3-D walk (loop closures far beyond the widened kernel) the
// default floor raises scales, a floor of 0 raises none, and a value the
// library refuses is an error naming it.
TEST(RunMethod, InitialWeightFloorReachesAsker) {
  SyntheticGraphOptions options;
  options.dimension = 3;
  options.num_poses = 200;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  Trajectory start;
  std::string error;
  ASSERT_TRUE(ChainOdometry(graph, &start, &error)) << error;
  RunOptions run;
  run.method = PoseGraphMethod::kAsker;
  run.max_num_iterations = 1;
  RunResult result;
  ASSERT_TRUE(RunMethod(graph, start, run, &result, &error)) << error;
  EXPECT_DOUBLE_EQ(result.initial_weight_floor, Options().initial_weight_floor);
  EXPECT_GT(result.summary.num_raised_initial_scales, 0);
  run.asker_initial_weight_floor = 0.0;
  ASSERT_TRUE(RunMethod(graph, start, run, &result, &error)) << error;
  EXPECT_EQ(result.initial_weight_floor, 0.0);
  EXPECT_EQ(result.summary.num_raised_initial_scales, 0);
  run.asker_initial_weight_floor = 1.5;
  EXPECT_FALSE(RunMethod(graph, start, run, &result, &error));
  EXPECT_NE(error.find("initial_weight_floor"), std::string::npos) << error;
}

TEST(PoseGraphProblem, OdometryBlocksAreTheChainBetweenConsecutiveIds) {
  SyntheticGraphOptions options;
  options.num_poses = 200;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kSmoothTruncated,
                                     RobustEdges::kLoopClosures, &error);
  ASSERT_NE(pg, nullptr) << error;
  const std::vector<ceres::ResidualBlockId> odometry = pg->OdometryBlocks();
  std::vector<ceres::ResidualBlockId> expected;
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    if (graph.edges[e].is_odometry) expected.push_back(pg->residual_blocks()[e]);
  }
  EXPECT_EQ(odometry, expected);
  // A chain: one edge per pose after the first.
  EXPECT_EQ(static_cast<int>(odometry.size()), graph.NumPoses() - 1);
}

// The large-graph setting of docs/POSE_GRAPH.md: CGNR preconditioned by a
// SUBSET (the odometry chain, with or without the local edges) must reach
// the optimum the sparse Cholesky reaches, for plain least squares and for
// a robust kernel on the Ceres path.
TEST(RunMethod, CgnrWithTheSubsetReachesTheSparseCholeskyOptimum) {
  SyntheticGraphOptions options;
  options.num_poses = 300;
  const PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  Trajectory start;
  std::string error;
  ASSERT_TRUE(ChainOdometry(graph, &start, &error)) << error;
  for (PoseGraphMethod method : {PoseGraphMethod::kLeastSquares, PoseGraphMethod::kCeresCauchy}) {
    RunOptions direct;
    direct.method = method;
    RunResult a;
    ASSERT_TRUE(RunMethod(graph, start, direct, &a, &error)) << error;
    EXPECT_EQ(a.termination_type, ceres::CONVERGENCE) << PoseGraphMethodToString(method);
    // The chain alone, the default local band, and every edge.
    for (int gap : {1, RunOptions().subset_max_index_gap, graph.NumPoses()}) {
      RunOptions iterative = direct;
      iterative.linear_solver_type = ceres::CGNR;
      iterative.preconditioner_type = ceres::SUBSET;
      iterative.subset_max_index_gap = gap;
      RunResult b;
      ASSERT_TRUE(RunMethod(graph, start, iterative, &b, &error)) << error;
      EXPECT_NEAR(b.final_cost, a.final_cost, 1e-3 * a.final_cost)
          << PoseGraphMethodToString(method) << ", gap " << gap << ": " << b.message;
      EXPECT_EQ(b.step_linear_solver_used, "ceres");
    }
  }
}

// A generated walk with the literature's outliers added (uniform, seed 1).
PoseGraph WalkWithOutliers(int num_poses, double fraction) {
  SyntheticGraphOptions options;
  options.num_poses = num_poses;
  PoseGraph graph = MakeSyntheticGraph(options, nullptr);
  OutlierOptions outliers;
  outliers.fraction = fraction;
  std::string error;
  EXPECT_TRUE(AddOutlierLoopClosures(outliers, &graph, &error)) << error;
  return graph;
}

// The SUBSET preconditioner's blocks: the odometry and exactly the edges
// spanning at most the gap, outliers included when they are that short.
TEST(PoseGraphProblem, SubsetBlocksAreTheOdometryAndTheEdgesWithinTheGap) {
  const PoseGraph graph = WalkWithOutliers(300, 0.5);
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, graph.vertices, Kernel::kSmoothTruncated,
                                     RobustEdges::kLoopClosures, &error);
  ASSERT_NE(pg, nullptr) << error;
  EXPECT_EQ(pg->SubsetBlocks(0), pg->OdometryBlocks());
  EXPECT_EQ(pg->SubsetBlocks(1), pg->OdometryBlocks());
  for (int gap : {2, 20, 100}) {
    std::vector<ceres::ResidualBlockId> expected;
    int loop_closures = 0;
    for (size_t e = 0; e < graph.edges.size(); ++e) {
      const Edge& edge = graph.edges[e];
      const bool local = std::abs(edge.to - edge.from) <= gap;
      if (edge.is_odometry || local) expected.push_back(pg->residual_blocks()[e]);
      if (!edge.is_odometry && local) ++loop_closures;
    }
    EXPECT_EQ(pg->SubsetBlocks(gap), expected) << "gap " << gap;
    if (gap == 100) EXPECT_GT(loop_closures, 0) << "the graph has no short loop closure to test";
  }
  EXPECT_EQ(pg->SubsetBlocks(graph.NumPoses()).size(), graph.edges.size());
}

// The subset reaches the linear solver: with every edge in it the
// preconditioner is the whole normal matrix and CG needs about one
// iteration per step, far fewer than with the chain alone.
TEST(RunMethod, AWiderSubsetNeedsFewerConjugateGradientIterations) {
  const PoseGraph graph = WalkWithOutliers(300, 0.3);
  std::string error;
  Trajectory start;
  ASSERT_TRUE(ChainOdometry(graph, &start, &error)) << error;
  RunOptions run;
  run.method = PoseGraphMethod::kAsker;
  run.linear_solver_type = ceres::CGNR;
  run.preconditioner_type = ceres::SUBSET;
  run.eta = 0.01;
  run.max_num_iterations = 10;
  run.subset_max_index_gap = 1;
  RunResult chain, all;
  ASSERT_TRUE(RunMethod(graph, start, run, &chain, &error)) << error;
  run.subset_max_index_gap = graph.NumPoses();
  ASSERT_TRUE(RunMethod(graph, start, run, &all, &error)) << error;
  EXPECT_EQ(all.step_linear_solver_used, "native");
  ASSERT_GT(all.summary.num_linear_solves, 0);
  EXPECT_LE(all.summary.num_linear_solver_iterations, 2 * all.summary.num_linear_solves);
  EXPECT_LT(4 * all.summary.num_linear_solver_iterations,
            chain.summary.num_linear_solver_iterations);
}

TEST(PoseGraphProblem, ResidualsAtTheTruthAreTheMeasurementNoise) {
  // With the truth as the parameters, ‖r‖² of each edge is its noise's χ²,
  // χ²(3) in 2D: its mean over many edges is about 3, and hardly any exceed
  // the 99 % threshold.
  SyntheticGraphOptions options;
  options.num_poses = 400;
  Trajectory truth;
  const PoseGraph graph = MakeSyntheticGraph(options, &truth);
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, truth, Kernel::kNone, RobustEdges::kLoopClosures,
                                     &error);
  ASSERT_NE(pg, nullptr) << error;
  double sum = 0.0;
  int beyond = 0;
  const std::vector<double> norms = pg->ResidualNorms();
  for (double n : norms) {
    sum += n * n;
    beyond += n > InlierThreshold(2) ? 1 : 0;
  }
  EXPECT_NEAR(sum / norms.size(), 3.0, 0.3);
  EXPECT_LT(beyond, 0.03 * norms.size());
}

TEST(PoseGraphProblem, RefusesATrajectoryOfTheWrongSize) {
  const PoseGraph graph = SmallGraph(2);
  Trajectory wrong;
  wrong.dimension = 2;
  wrong.poses2d.resize(3);
  std::string error;
  EXPECT_EQ(PoseGraphProblem::Create(graph, wrong, Kernel::kNone, RobustEdges::kAll, &error),
            nullptr);
  EXPECT_NE(error.find("the initial trajectory has 3 poses"), std::string::npos) << error;
}

}  // namespace
}  // namespace pose_graph
}  // namespace ceres_asker
