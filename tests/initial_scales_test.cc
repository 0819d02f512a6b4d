// Options::initial_weight_floor: a block the widened kernel gives no weight
// starts with a scale that gives it some. (That this lets ASKER leave a
// start that is a stationary point of f at the paper's s0 is tested on a
// generated 3-D pose graph: PoseGraphWithoutOutliers in
// pose_graph_robust_test.cc.)
#include <cmath>
#include <string>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

// x_{j} − x_{i} − d, scaled by w (a whitened 1-d "edge").
struct Edge {
  Edge(double d, double w) : d(d), w(w) {}
  template <typename T>
  bool operator()(const T* xi, const T* xj, T* r) const {
    r[0] = w * (xj[0] - xi[0] - d);
    return true;
  }
  double d, w;
};

// A 1-d pose chain started from its odometry (x_i = 10 i: every odometry
// residual 0) with one loop closure saying x_5 = x_0, 50 away: beyond 26 τ,
// so at s0 = 5 it has weight 0.
struct Chain {
  double x[6];
  SmoothTruncatedLoss loss{1.0};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  Chain() {
    for (int i = 0; i < 6; ++i) x[i] = 10.0 * i;
    for (int i = 0; i < 5; ++i) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Edge, 1, 1, 1>(new Edge(10.0, 0.001)),
          nullptr, &x[i], &x[i + 1]);
    }
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Edge, 1, 1, 1>(new Edge(0.0, 1.0)),
        &loss, &x[0], &x[5]);
    problem.SetParameterBlockConstant(&x[0]);
  }
};

TEST(InitialScales, ABlockBeyondTheWidenedKernelStartsWhereItWeighsHalf) {
  for (double floor : {0.0, 0.5, 0.25}) {
    SCOPED_TRACE(floor);
    Chain chain;
    Options options;
    options.initial_weight_floor = floor;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 1;
    Summary summary;
    Solve(options, &chain.problem, &summary);
    ASSERT_FALSE(summary.iterations.empty()) << summary.message;
    if (floor == 0.0) {
      // The paper: s0 = 5 for every block, the loop closure at weight 0.
      EXPECT_EQ(summary.num_raised_initial_scales, 0);
      EXPECT_DOUBLE_EQ(summary.iterations[0].h, 25.0);
      continue;
    }
    EXPECT_EQ(summary.num_raised_initial_scales, 1);
    // The truncated kernel's weight 1 − t²/τ² equals `floor` at
    // t = r/σ = τ √(1 − floor): σ = r / √(1 − floor), h = s² = σ − 1.
    const double sigma = 50.0 / std::sqrt(1.0 - floor);
    EXPECT_NEAR(summary.iterations[0].h, sigma - 1.0, 1e-9 * sigma);
  }
}

// A block the widened kernel already weighs is left at initial_scale.
TEST(InitialScales, BlocksWithinTheWidenedKernelKeepInitialScale) {
  Chain chain;
  chain.x[5] = 10.0;  // loop closure residual 10 < 26 τ
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 1;
  Summary summary;
  Solve(options, &chain.problem, &summary);
  EXPECT_EQ(summary.num_raised_initial_scales, 0);
  ASSERT_EQ(summary.iterations.size(), 2u);
  // h at the start: one robust block at s0 = 5.
  EXPECT_DOUBLE_EQ(summary.iterations[0].h, 25.0);
}

// A kernel whose weight dips to 0 on [3.5, 3.8) and is 1 elsewhere below
// 10 (not monotone): the loop closure's 50² / 26² = 3.70 at s0 = 5 is in
// the dip. The weight's level argument found once for the kernel (about
// 10) gives no σ above σ0 with the floor's weight, so the block falls back
// to a bisection of its own, which ends at the dip's lower edge.
class DipLoss final : public ceres::LossFunction {
 public:
  void Evaluate(double z, double rho[3]) const override {
    const bool in_dip = (z >= 3.5 && z < 3.8) || z >= 10.0;
    rho[0] = z;  // only the weight matters to the start
    rho[1] = in_dip ? 0.0 : 1.0;
    rho[2] = 0.0;
  }
};

TEST(InitialScales, AKernelWhoseWeightIsNotMonotoneGetsABisectionOfItsOwn) {
  DipLoss dip;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  double x0 = 0.0, x5 = 50.0;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Edge, 1, 1, 1>(new Edge(0.0, 1.0)), &dip, &x0,
      &x5);
  problem.SetParameterBlockConstant(&x0);
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 1;
  Summary summary;
  Solve(options, &problem, &summary);
  ASSERT_FALSE(summary.iterations.empty()) << summary.message;
  EXPECT_EQ(summary.num_raised_initial_scales, 1);
  const double sigma = 50.0 / std::sqrt(3.5);  // 50² / σ² = 3.5
  EXPECT_NEAR(summary.iterations[0].h, sigma - 1.0, 1e-9 * sigma);
}

TEST(InitialScales, FloorOutsideItsRangeIsRefused) {
  for (double bad : {-0.1, 1.0, std::nan("")}) {
    Options options;
    options.initial_weight_floor = bad;
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << bad;
    EXPECT_NE(error.find("initial_weight_floor"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace ceres_asker
