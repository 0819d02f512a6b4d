// What Solve promises about the caller's problem: structure, ownership,
// constant blocks, manifolds and bounds untouched; only values change, to
// the best iterate; degenerate problems end with a clear message.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "ceres_asker/ceres_asker.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

using ::testing::HasSubstr;

// Rotates a by the quaternion q, translates by t and compares with b.
struct RigidResidual {
  RigidResidual(const double* a, const double* b) {
    for (int k = 0; k < 3; ++k) { a_[k] = a[k]; b_[k] = b[k]; }
  }
  template <typename T>
  bool operator()(const T* q, const T* t, const T* scale, T* r) const {
    T a[3] = {T(a_[0]), T(a_[1]), T(a_[2])}, p[3];
    ceres::QuaternionRotatePoint(q, a, p);
    for (int k = 0; k < 3; ++k) r[k] = scale[0] * p[k] + t[k] - T(b_[k]);
    return true;
  }
  double a_[3], b_[3];
};

struct TranslationPrior {
  template <typename T>
  bool operator()(const T* t, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = T(0.1) * (t[k] - T(0.5));
    return true;
  }
};

struct MixedProblem {
  double q[4] = {1.0, 0.1, -0.05, 0.02};
  double t[3] = {0.0, 0.0, 0.0};
  double scale[1] = {1.0};  // constant
  ceres::CauchyLoss cauchy{0.5};
  SmoothTruncatedLoss truncated{1.0};
  ceres::QuaternionManifold manifold;
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  std::vector<ceres::ResidualBlockId> ids;

  MixedProblem() {
    const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= qn;
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0.0, 1.0);
    const double true_q[4] = {0.9, 0.3, 0.2, -0.1};
    const double norm = std::sqrt(0.81 + 0.09 + 0.04 + 0.01);
    double tq[4];
    for (int k = 0; k < 4; ++k) tq[k] = true_q[k] / norm;
    for (int i = 0; i < 30; ++i) {
      double a[3] = {n(rng), n(rng), n(rng)}, b[3];
      ceres::QuaternionRotatePoint(tq, a, b);
      for (int k = 0; k < 3; ++k) b[k] += 0.4 + 0.01 * n(rng);
      if (i % 6 == 0) b[0] += 8.0;  // outliers
      ids.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigidResidual, 3, 4, 3, 1>(
              new RigidResidual(a, b)),
          i % 2 ? static_cast<ceres::LossFunction*>(&cauchy) : &truncated, q, t,
          scale));
    }
    ids.push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<TranslationPrior, 3, 3>(
            new TranslationPrior),
        nullptr, t));
    problem.SetManifold(q, &manifold);
    problem.SetParameterBlockConstant(scale);
    problem.SetParameterUpperBound(t, 0, 0.35);  // active at the optimum
    problem.SetParameterLowerBound(t, 1, -1.0);
  }
};

TEST(Invariants, MixedProblemKeepsItsStructureAndOnlyValuesChange) {
  MixedProblem m;
  std::vector<const ceres::CostFunction*> costs;
  std::vector<const ceres::LossFunction*> losses;
  for (auto id : m.ids) {
    costs.push_back(m.problem.GetCostFunctionForResidualBlock(id));
    losses.push_back(m.problem.GetLossFunctionForResidualBlock(id));
  }
  double initial_cost = 0.0;
  m.problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr,
                     nullptr, nullptr);
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Summary summary;
  Solve(options, &m.problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;

  EXPECT_EQ(m.problem.NumResidualBlocks(), static_cast<int>(m.ids.size()));
  EXPECT_EQ(m.problem.NumParameterBlocks(), 3);
  std::vector<ceres::ResidualBlockId> ids;
  m.problem.GetResidualBlocks(&ids);
  ASSERT_EQ(ids, m.ids);
  for (size_t k = 0; k < ids.size(); ++k) {
    EXPECT_EQ(m.problem.GetCostFunctionForResidualBlock(ids[k]), costs[k]);
    EXPECT_EQ(m.problem.GetLossFunctionForResidualBlock(ids[k]), losses[k]);
  }
  EXPECT_EQ(m.problem.GetManifold(m.q), &m.manifold);
  EXPECT_TRUE(m.problem.IsParameterBlockConstant(m.scale));
  EXPECT_EQ(m.scale[0], 1.0);
  EXPECT_EQ(m.problem.GetParameterUpperBound(m.t, 0), 0.35);
  EXPECT_LE(m.t[0], 0.35);
  EXPECT_GE(m.t[1], -1.0);
  // The quaternion stayed on its manifold.
  const double qn = std::sqrt(m.q[0] * m.q[0] + m.q[1] * m.q[1] +
                              m.q[2] * m.q[2] + m.q[3] * m.q[3]);
  EXPECT_NEAR(qn, 1.0, 1e-12);

  // final_cost is the cost of what is in the problem, as Ceres computes it.
  double cost = 0.0;
  m.problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr,
                     nullptr, nullptr);
  EXPECT_EQ(summary.final_cost, cost);
  EXPECT_NEAR(summary.initial_cost, initial_cost, 1e-12 * initial_cost);
  EXPECT_LT(summary.final_cost, 0.5 * summary.initial_cost);
  // ... and it is the lowest Ψ of the run.
  for (const IterationRecord& r : summary.iterations) {
    EXPECT_GE(r.cost, summary.final_cost * (1 - 1e-12));
  }
  EXPECT_EQ(summary.num_robust_residual_blocks, 30);
  ASSERT_EQ(summary.robust_blocks.size(), 30u);
  // The gross outliers end with a smaller weight than the inliers.
  double outlier_weight = 0, inlier_weight = 0;
  for (int i = 0; i < 30; ++i) {
    (i % 6 == 0 ? outlier_weight : inlier_weight) += summary.robust_blocks[i].weight;
  }
  EXPECT_LT(outlier_weight / 5, 0.5 * inlier_weight / 25);
}

TEST(Invariants, SolveTwiceStartsWhereTheFirstEnded) {
  MixedProblem m;
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Summary first, second;
  Solve(options, &m.problem, &first);
  ASSERT_TRUE(first.IsSolutionUsable()) << first.message;
  Solve(options, &m.problem, &second);
  ASSERT_TRUE(second.IsSolutionUsable()) << second.message;
  EXPECT_NEAR(second.initial_cost, first.final_cost, 1e-12 * first.final_cost);
  EXPECT_LE(second.final_cost, first.final_cost);
}

TEST(Invariants, DropInFillsTheCeresSummary) {
  MixedProblem m;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 30;
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &m.problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  double cost = 0.0;
  m.problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr,
                     nullptr, nullptr);
  EXPECT_EQ(summary.final_cost, cost);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  EXPECT_GE(summary.iterations.size(), 2u);
  EXPECT_LE(summary.iterations.size(), 31u);
  EXPECT_THAT(summary.message, HasSubstr("ASKER"));
  EXPECT_EQ(summary.num_residual_blocks, 31);
}

struct Identity {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - 2.0;
    return true;
  }
};

TEST(Degenerate, NoResidualBlocks) {
  ceres::Problem problem;
  double x = 1.0;
  problem.AddParameterBlock(&x, 1);
  Summary summary;
  Solve(Options(), &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE);
  EXPECT_THAT(summary.message, HasSubstr("no residual blocks"));
  EXPECT_EQ(x, 1.0);
}

TEST(Degenerate, EverythingConstant) {
  ceres::Problem problem;
  double x = 1.0;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Identity, 1, 1>(new Identity),
      new ceres::HuberLoss(1.0), &x);
  problem.SetParameterBlockConstant(&x);
  Summary summary;
  Solve(Options(), &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE);
  EXPECT_THAT(summary.message, HasSubstr("constant"));
  EXPECT_EQ(summary.initial_cost, 0.5);
  EXPECT_EQ(x, 1.0);
}

TEST(Degenerate, NoRobustBlockRunsAsDampedGaussNewton) {
  ceres::Problem problem;
  double x = 1.0;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Identity, 1, 1>(new Identity), nullptr,
      &x);
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Summary summary;
  Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_THAT(summary.message, HasSubstr("No residual block has a loss function"));
  EXPECT_NEAR(x, 2.0, 1e-6);
}

TEST(Degenerate, NonFiniteInitialParametersAreReportedBeforeAnyWork) {
  ceres::Problem problem;
  double x = std::numeric_limits<double>::quiet_NaN();
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Identity, 1, 1>(new Identity),
      new ceres::HuberLoss(1.0), &x);
  Summary summary;
  Solve(Options(), &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_THAT(summary.message, HasSubstr("Parameter block 0"));
  EXPECT_THAT(summary.message, HasSubstr("non-finite value at index 0"));
  EXPECT_TRUE(std::isnan(x));
}

class FailsAtStart : public ceres::SizedCostFunction<1, 1> {
 public:
  bool Evaluate(double const* const*, double*, double**) const override {
    return false;
  }
};

TEST(Degenerate, UnevaluableStartEndsWithFailureAndUntouchedParameters) {
  ceres::Problem problem;
  double x = 4.0;
  problem.AddResidualBlock(new FailsAtStart, new ceres::HuberLoss(1.0), &x);
  Summary summary;
  Solve(Options(), &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_THAT(summary.message, HasSubstr("initial point cannot be evaluated"));
  EXPECT_THAT(summary.message, HasSubstr("residual block 0"));
  EXPECT_EQ(x, 4.0);
}

// Fails (returns false) wherever x > 1.5: trial points there must be
// refused, never end up in the result.
class FailsBeyond : public ceres::SizedCostFunction<1, 1> {
 public:
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    if (p[0][0] > 1.5) return false;
    r[0] = p[0][0] - 3.0;
    if (J != nullptr && J[0] != nullptr) J[0][0] = 1.0;
    return true;
  }
};

TEST(Invariants, TrialPointsThatCannotBeEvaluatedAreRefused) {
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo}) {
    ceres::Problem problem;
    double x = 0.0;
    problem.AddResidualBlock(new FailsBeyond, new ceres::HuberLoss(1.0), &x);
    Options options;
    options.method = method;
    options.max_num_iterations = 30;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    Summary summary;
    Solve(options, &problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << MethodToString(method) << summary.message;
    EXPECT_TRUE(std::isfinite(x));
    EXPECT_LE(x, 1.5) << MethodToString(method);
    EXPECT_TRUE(std::isfinite(summary.final_cost));
  }
}

class AbortAt : public IterationCallback {
 public:
  explicit AbortAt(int k) : k_(k) {}
  ceres::CallbackReturnType operator()(const IterationRecord& r) override {
    return r.iteration == k_ ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
 private:
  int k_;
};

// Every method, plain Ceres included (whose own SOLVER_ABORT would leave
// the start in the problem): the best iterate, the cost the problem has
// there, and one message.
TEST(Invariants, CallbackAbortLeavesTheBestIterateWithAnExactMessage) {
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo,
                        Method::kMhq, Method::kCeres}) {
    MixedProblem m;
    Options options;
    options.method = method;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    AbortAt abort(3);
    options.callbacks.push_back(&abort);
    Summary summary;
    Solve(options, &m.problem, &summary);
    const std::string what = MethodToString(method);
    EXPECT_EQ(summary.termination_type, ceres::USER_FAILURE) << what;
    EXPECT_EQ(summary.message, "User callback returned SOLVER_ABORT at iteration 3.")
        << what;
    EXPECT_TRUE(summary.IsSolutionUsable()) << what;
    EXPECT_EQ(summary.iterations.size(), 4u) << what;
    double best = summary.iterations[0].cost;
    for (const auto& r : summary.iterations) best = std::min(best, r.cost);
    EXPECT_LT(best, summary.iterations[0].cost) << what;
    EXPECT_NEAR(summary.final_cost, best, 1e-12 * best) << what;
    double cost = 0.0;
    m.problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr,
                       nullptr);
    EXPECT_NEAR(cost, best, 1e-12 * best) << what;
  }
}

}  // namespace
}  // namespace ceres_asker
