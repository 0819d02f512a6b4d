// The problem's EvaluationCallback (ceres::Problem::Options::
// evaluation_callback) is told before every pass over the cost functions,
// as ceres::Solve tells it, so that cost functions that read what it
// prepared see the point they are evaluated at.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"
#include "tests/line_residual.h"

namespace ceres_asker {
namespace {

// What the callback prepares: the line's parameters as they were at the
// last PrepareForEvaluation, and whether Jacobians were announced.
struct Prepared {
  const double* ab = nullptr;  // the parameter block
  double a = 0.0, b = 0.0;
  bool jacobians = false;
  int calls = 0;
  // Counted by the cost functions, on every thread of the solve.
  std::atomic<int> stale{0};  // evaluations at a point not prepared
  std::atomic<int> unannounced_jacobians{0};
};

class PrepareLine final : public ceres::EvaluationCallback {
 public:
  explicit PrepareLine(Prepared* prepared) : prepared_(prepared) {}
  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_point*/) override {
    prepared_->a = prepared_->ab[0];
    prepared_->b = prepared_->ab[1];
    prepared_->jacobians = evaluate_jacobians;
    ++prepared_->calls;
  }

 private:
  Prepared* prepared_;
};

// r = a x + b − y with a and b taken from the callback's copy, as a cost
// function sharing precomputed state would; it counts the evaluations whose
// parameters differ from that copy (the callback was not told).
class SharedLineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  SharedLineResidual(double x, double y, Prepared* prepared)
      : x_(x), y_(y), prepared_(prepared) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    if (p[0][0] != prepared_->a || p[0][1] != prepared_->b) ++prepared_->stale;
    if (J != nullptr && J[0] != nullptr && !prepared_->jacobians) {
      ++prepared_->unannounced_jacobians;
    }
    testing_util::EvaluateLine(x_, y_, prepared_->a, prepared_->b, r, J);
    return true;
  }

 private:
  double x_, y_;
  Prepared* prepared_;
};

// The same residual from the parameters themselves.
class LineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  LineResidual(double x, double y) : x_(x), y_(y) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    testing_util::EvaluateLine(x_, y_, p[0][0], p[0][1], r, J);
    return true;
  }

 private:
  double x_, y_;
};

// y = 0.5 x − 2 on 40 points, every fourth one 3 above the line.
struct LineFit {
  double ab[2] = {0.0, 0.0};
  Prepared prepared;
  PrepareLine callback{&prepared};
  ceres::Problem problem;

  explicit LineFit(bool shared)
      : problem([this, shared] {
          ceres::Problem::Options options;
          if (shared) options.evaluation_callback = &callback;
          return options;
        }()) {
    prepared.ab = ab;
    for (int i = 0; i < 40; ++i) {
      const double x = -2.0 + 4.0 * i / 39.0;
      const double y = 0.5 * x - 2.0 + (i % 4 == 1 ? 3.0 : 0.0);
      ceres::CostFunction* cost = shared
          ? static_cast<ceres::CostFunction*>(new SharedLineResidual(x, y, &prepared))
          : new LineResidual(x, y);
      problem.AddResidualBlock(cost, new ceres::CauchyLoss(0.5), ab);
    }
  }
};

struct Case {
  Method method;
  StepLinearSolver step_solver;
  ScaleHandling scales;
  int threads;
};

class EvaluationCallbackTest : public ::testing::TestWithParam<Case> {};

TEST_P(EvaluationCallbackTest, IsToldBeforeEveryPassAndGivesTheDirectResult) {
  const Case c = GetParam();
  Options options;
  options.method = c.method;
  options.step_linear_solver = c.step_solver;
  options.scale_handling = c.scales;
  options.solver_options.num_threads = c.threads;
  options.max_num_iterations = 40;

  LineFit shared(true);
  Summary shared_summary;
  Solve(options, &shared.problem, &shared_summary);
  LineFit direct(false);
  Summary direct_summary;
  Solve(options, &direct.problem, &direct_summary);

  ASSERT_TRUE(shared_summary.IsSolutionUsable()) << shared_summary.message;
  EXPECT_GT(shared.prepared.calls, 0);
  EXPECT_EQ(shared.prepared.stale, 0);
  EXPECT_EQ(shared.prepared.unannounced_jacobians, 0);
  // The callback changes nothing the solver computes.
  EXPECT_EQ(shared.ab[0], direct.ab[0]);
  EXPECT_EQ(shared.ab[1], direct.ab[1]);
  EXPECT_EQ(shared_summary.final_cost, direct_summary.final_cost);
  EXPECT_EQ(shared_summary.iterations.size(), direct_summary.iterations.size());
}

INSTANTIATE_TEST_SUITE_P(
    EveryMethod, EvaluationCallbackTest,
    ::testing::Values(
        Case{Method::kAsker, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1},
        Case{Method::kAsker, StepLinearSolver::kNative, ScaleHandling::kEliminated, 2},
        Case{Method::kAsker, StepLinearSolver::kCeres, ScaleHandling::kEliminated, 1},
        Case{Method::kAsker, StepLinearSolver::kCeres, ScaleHandling::kExplicitBlocks, 1},
        Case{Method::kIrls, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1},
        Case{Method::kGnc, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1},
        Case{Method::kLmMoo, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1},
        Case{Method::kMhq, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1},
        Case{Method::kCeres, StepLinearSolver::kNative, ScaleHandling::kEliminated, 1}));

TEST(EvaluationCallbackDropIn, IsToldAsCeresTellsIt) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 40;
  LineFit shared(true);
  ceres::Solver::Summary shared_summary;
  ceres_asker::Solve(options, &shared.problem, &shared_summary);
  LineFit direct(false);
  ceres::Solver::Summary direct_summary;
  ceres_asker::Solve(options, &direct.problem, &direct_summary);

  ASSERT_TRUE(shared_summary.IsSolutionUsable()) << shared_summary.message;
  EXPECT_EQ(shared.prepared.stale, 0);
  EXPECT_EQ(shared.prepared.unannounced_jacobians, 0);
  EXPECT_EQ(shared.ab[0], direct.ab[0]);
  EXPECT_EQ(shared.ab[1], direct.ab[1]);
  // It found the line through the inliers, not the start.
  EXPECT_NEAR(shared.ab[0], 0.5, 0.05);
  EXPECT_NEAR(shared.ab[1], -2.0, 0.05);
}

// A rotation fitted to pairs b_i = R a_i, a fifth of them wrong, on
// QuaternionManifold: every block is on a manifold, so the block that tells
// the callback is too.
struct RotationFit {
  double q[4] = {1.0, 0.0, 0.0, 0.0};
  double prepared_q[4] = {0.0, 0.0, 0.0, 0.0};
  int stale = 0;

  class Callback final : public ceres::EvaluationCallback {
   public:
    explicit Callback(RotationFit* fit) : fit_(fit) {}
    void PrepareForEvaluation(bool, bool) override {
      std::copy(fit_->q, fit_->q + 4, fit_->prepared_q);
    }

   private:
    RotationFit* fit_;
  } callback{this};

  struct Residual {
    double a[3], b[3];
    RotationFit* fit;
    static double ValueOf(double x) { return x; }
    template <typename J>
    static double ValueOf(const J& x) { return x.a; }
    template <typename T>
    bool operator()(const T* q, T* r) const {
      for (int k = 0; k < 4; ++k) {
        if (ValueOf(q[k]) != fit->prepared_q[k]) {
          ++fit->stale;
          break;
        }
      }
      const T a_t[3] = {T(a[0]), T(a[1]), T(a[2])};
      T rotated[3];
      ceres::QuaternionRotatePoint(q, a_t, rotated);
      for (int k = 0; k < 3; ++k) r[k] = rotated[k] - T(b[k]);
      return true;
    }
  };

  ceres::Problem problem;
  RotationFit()
      : problem([this] {
          ceres::Problem::Options options;
          options.evaluation_callback = &callback;
          return options;
        }()) {
    const double truth[4] = {std::cos(0.4), std::sin(0.4) * 0.6, std::sin(0.4) * 0.8, 0.0};
    for (int i = 0; i < 30; ++i) {
      Residual* residual = new Residual;
      residual->fit = this;
      residual->a[0] = std::cos(0.7 * i);
      residual->a[1] = std::sin(0.7 * i);
      residual->a[2] = 0.1 * (i % 7) - 0.3;
      ceres::QuaternionRotatePoint(truth, residual->a, residual->b);
      if (i % 5 == 3) residual->b[2] += 2.0;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Residual, 3, 4>(residual),
          new ceres::CauchyLoss(0.2), q);
    }
    problem.SetManifold(q, new ceres::QuaternionManifold);
  }
};

TEST(EvaluationCallbackOnManifolds, IsToldWhenEveryBlockIsOnAManifold) {
  for (Method method : {Method::kAsker, Method::kIrls}) {
    SCOPED_TRACE(MethodToString(method));
    RotationFit fit;
    Options options;
    options.method = method;
    Summary summary;
    Solve(options, &fit.problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_EQ(fit.stale, 0);
    EXPECT_NEAR(fit.q[0], std::cos(0.4), 1e-3);  // Cauchy leaves 1.4e-4
  }
}

// Euclidean in 2-d, except that it has no PlusJacobian once x[0] > 0.3:
// it returns false, or (nan) true with a NaN in the matrix.
class PickyManifold final : public ceres::Manifold {
 public:
  explicit PickyManifold(bool nan) : nan_(nan) {}
  int AmbientSize() const override { return 2; }
  int TangentSize() const override { return 2; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    x_plus_delta[0] = x[0] + delta[0];
    x_plus_delta[1] = x[1] + delta[1];
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    jacobian[0] = jacobian[3] = 1.0;
    jacobian[1] = jacobian[2] = 0.0;
    if (x[0] <= 0.3) return true;
    jacobian[1] = std::numeric_limits<double>::quiet_NaN();
    return nan_;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    y_minus_x[0] = y[0] - x[0];
    y_minus_x[1] = y[1] - x[1];
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    jacobian[0] = jacobian[3] = 1.0;
    jacobian[1] = jacobian[2] = 0.0;
    return true;
  }

 private:
  bool nan_;
};

TEST(EvaluationCallbackOnManifolds, AManifoldWithoutPlusJacobianEndsNoRunAbnormally) {
  // Problem::EvaluateResidualBlock CHECK-fails where a manifold's
  // PlusJacobian fails; ceres_asker must refuse such a point instead (as
  // Ceres' own evaluator does) and never abort. The line fit's slope
  // wants 0.5, beyond where this manifold works.
  for (bool nan : {false, true}) {
    SCOPED_TRACE(nan ? "PlusJacobian writes a NaN" : "PlusJacobian returns false");
    LineFit fit(true);
    fit.problem.SetManifold(fit.ab, new PickyManifold(nan));
    Options options;
    Summary summary;
    Solve(options, &fit.problem, &summary);
    EXPECT_LE(fit.ab[0], 0.3);
    EXPECT_GT(fit.ab[0], 0.2) << "it moved towards 0.5 as far as it could";
    EXPECT_TRUE(std::isfinite(summary.final_cost));
    EXPECT_LT(summary.final_cost, summary.initial_cost);
    EXPECT_EQ(fit.prepared.stale, 0);
  }
}

// c − 1: a block on no manifold, which is then the one that tells the
// callback, so that the picky manifold is met only by the pass itself.
struct OffsetResidual {
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = c[0] - T(1.0);
    return true;
  }
};

TEST(EvaluationCallbackOnManifolds, AManifoldWithoutPlusJacobianElsewhereIsRefusedToo) {
  // Ceres' evaluator refuses a point where any manifold's PlusJacobian is
  // not valid (false, non-finite or unwritten), not only the telling
  // block's: before, a NaN in it was taken, and ASKER ended at a = 0.5003
  // "usable" where Ceres stops at 0.3.
  for (Method method : {Method::kAsker, Method::kIrls}) {
    SCOPED_TRACE(MethodToString(method));
    LineFit fit(true);
    fit.problem.SetManifold(fit.ab, new PickyManifold(/*nan=*/true));
    double c = 0.0;
    fit.problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<OffsetResidual, 1, 1>(new OffsetResidual), nullptr, &c);
    Options options;
    options.method = method;
    Summary summary;
    Solve(options, &fit.problem, &summary);
    EXPECT_LE(fit.ab[0], 0.3);
    EXPECT_GT(fit.ab[0], 0.2);
    EXPECT_TRUE(std::isfinite(summary.final_cost));
  }
}

// r = a x + b − y, writing its Jacobian whenever it is asked for one at all
// (J != nullptr), without looking at J[0]: correct under Ceres, which never
// passes a null entry for a block that is not constant.
class TrustingLineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  TrustingLineResidual(double x, double y) : x_(x), y_(y) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = p[0][0] * x_ + p[0][1] - y_;
    if (J != nullptr) {
      J[0][0] = x_;
      J[0][1] = 1.0;
    }
    return true;
  }

 private:
  double x_, y_;
};

TEST(EvaluationCallbackTelling, NeverHandsANullJacobianForAFreeBlock) {
  // On a manifold and off one: the telling call is made either way.
  for (bool on_manifold : {false, true}) {
    SCOPED_TRACE(on_manifold ? "on a manifold" : "on none");
    double ab[2] = {0.0, 0.0};
    ceres::Problem problem;
    for (int i = 0; i < 40; ++i) {
      const double x = -2.0 + 4.0 * i / 39.0;
      problem.AddResidualBlock(
          new TrustingLineResidual(x, 0.5 * x - 2.0 + (i % 4 == 1 ? 3.0 : 0.0)),
          new ceres::CauchyLoss(0.5), ab);
    }
    if (on_manifold) problem.SetManifold(ab, new ceres::EuclideanManifold<2>);
    Options options;
    Summary summary;
    Solve(options, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_NEAR(ab[0], 0.5, 0.05);
  }
}

}  // namespace
}  // namespace ceres_asker
