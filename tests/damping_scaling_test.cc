// Options::damping_scaling: with kJacobianColumnNorms the steps do not
// depend on the units the parameters are in (Moré's scaling), with the
// paper's λI they do; what cannot take it fails with a clear message.
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

using ::testing::HasSubstr;

// A robust fit in chosen units: the residual of observation k sees
// a = unit_a · (parameter a) and b = unit_b · (parameter b), so a problem
// with units (1e3, 1e-2) is the one with units (1, 1) in other coordinates.
// y = a x + b, 30 % of the points on another line; with a point block each
// (eliminate_points), the observations are y_k = a x_k + b + p_j for the
// point j = k / 3, a small BA-like structure the Schur path eliminates.
struct Fit {
  struct Residual {
    double x, y, unit_a, unit_b, unit_p;
    template <typename T>
    bool operator()(const T* a, const T* b, const T* p, T* r) const {
      // A little non-linearity, so that the steps are not just IRLS on a
      // linear model.
      const T slope = T(unit_a) * a[0];
      r[0] = slope * T(x) + T(0.05) * slope * slope + T(unit_b) * b[0] +
             T(unit_p) * p[0] - T(y);
      return true;
    }
  };
  struct PointPrior {  // keeps each point's offset near 0
    double unit_p;
    template <typename T>
    bool operator()(const T* p, T* r) const {
      r[0] = T(10.0 * unit_p) * p[0];
      return true;
    }
  };

  Fit(double unit_a, double unit_b, double unit_p, bool eliminate_points)
      : unit_a(unit_a), unit_b(unit_b), unit_p(unit_p) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> x(-3.0, 3.0);
    std::normal_distribution<double> noise(0.0, 0.02);
    const int n = 120;
    points.assign(n / 3, 0.0);
    for (int k = 0; k < n; ++k) {
      const double xk = x(rng);
      const bool outlier = k % 10 < 3;
      const double a_true = outlier ? -1.0 : 2.0, b_true = outlier ? 3.0 : 0.5;
      const double y = a_true * xk + 0.05 * a_true * a_true + b_true + noise(rng);
      double* p = eliminate_points ? &points[k / 3] : &unused;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Residual, 1, 1, 1, 1>(
              new Residual{xk, y, unit_a, unit_b, unit_p}),
          &loss, &a, &b, p);
    }
    if (eliminate_points) {
      for (double& p : points) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<PointPrior, 1, 1>(new PointPrior{unit_p}),
            nullptr, &p);
      }
    } else {
      problem.SetParameterBlockConstant(&unused);
    }
    // The start, in each problem's own units: a = 0.5, b = 2 physically.
    a = 0.5 / unit_a;
    b = 2.0 / unit_b;
  }

  double unit_a, unit_b, unit_p;
  double a = 0.0, b = 0.0, unused = 0.0;
  std::vector<double> points;
  SmoothTruncatedLoss loss{0.3};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
};

struct Outcome {
  Summary summary;
  double a, b;  // physical units
  std::vector<double> points;
};

Outcome SolveFit(Fit* fit, Method method, DampingScaling scaling,
                 ceres::LinearSolverType linear_solver) {
  Options options;
  options.method = method;
  options.damping_scaling = scaling;
  options.max_num_iterations = 60;
  options.solver_options.linear_solver_type = linear_solver;
  Outcome out;
  Solve(options, &fit->problem, &out.summary);
  out.a = fit->unit_a * fit->a;
  out.b = fit->unit_b * fit->b;
  for (double p : fit->points) out.points.push_back(fit->unit_p * p);
  return out;
}

double RelativeDifference(double u, double v) {
  return std::abs(u - v) / std::max(1.0, std::max(std::abs(u), std::abs(v)));
}

struct Case {
  Method method;
  bool eliminate_points;
  ceres::LinearSolverType linear_solver;
};

class DampingScalingTest : public ::testing::TestWithParam<Case> {};

// Whether two runs' per-iteration costs agree to tolerance.
bool SameTrace(const Summary& u, const Summary& v, double tolerance) {
  if (u.iterations.size() != v.iterations.size()) return false;
  for (size_t k = 0; k < u.iterations.size(); ++k) {
    if (RelativeDifference(u.iterations[k].cost, v.iterations[k].cost) > tolerance) {
      return false;
    }
  }
  return true;
}

// The fit in units (1, 1, 1) and in units (1e3, 1e-3, 1e2), each solved
// with the given damping.
std::pair<Outcome, Outcome> SolveInBothUnits(const Case& c, DampingScaling scaling) {
  Fit plain(1.0, 1.0, 1.0, c.eliminate_points);
  Fit scaled(1e3, 1e-3, 1e2, c.eliminate_points);
  return {SolveFit(&plain, c.method, scaling, c.linear_solver),
          SolveFit(&scaled, c.method, scaling, c.linear_solver)};
}

TEST_P(DampingScalingTest, StepsDoNotDependOnTheParametersUnits) {
  const Case c = GetParam();
  // Conjugate gradients stop at a residual measured in the problem's own
  // coordinates, so the inexact steps agree only to about their tolerance.
  const bool inexact = c.linear_solver == ceres::ITERATIVE_SCHUR;
  const double tolerance = inexact ? 1e-4 : 1e-7;
  const auto [u, s] = SolveInBothUnits(c, DampingScaling::kJacobianColumnNorms);
  ASSERT_TRUE(u.summary.IsSolutionUsable()) << u.summary.message;
  EXPECT_NE(u.summary.termination_type, ceres::FAILURE) << u.summary.message;
  EXPECT_EQ(u.summary.iterations.size(), s.summary.iterations.size());
  EXPECT_EQ(u.summary.termination_type, s.summary.termination_type);
  EXPECT_TRUE(SameTrace(u.summary, s.summary, tolerance));
  EXPECT_LT(RelativeDifference(u.a, s.a), tolerance) << u.a << " " << s.a;
  EXPECT_LT(RelativeDifference(u.b, s.b), tolerance) << u.b << " " << s.b;
  for (size_t j = 0; j < u.points.size(); ++j) {
    EXPECT_LT(RelativeDifference(u.points[j], s.points[j]), tolerance) << "point " << j;
  }
  // The inlier line, not the outliers' (a = 2, b = 0.5).
  if (c.method == Method::kAsker) {
    EXPECT_NEAR(u.a, 2.0, 0.05);
    EXPECT_NEAR(u.b, 0.5, 0.1);
  }

  // With λI the same two problems are solved differently: what the test
  // above would see if the scaling were not applied.
  const auto [ui, si] = SolveInBothUnits(c, DampingScaling::kIdentity);
  EXPECT_FALSE(SameTrace(ui.summary, si.summary, 1e-4))
      << "λI gave the same run in both units";
}

INSTANTIATE_TEST_SUITE_P(
    MethodsAndSolvers, DampingScalingTest,
    ::testing::Values(Case{Method::kAsker, false, ceres::DENSE_NORMAL_CHOLESKY},
                      Case{Method::kAsker, false, ceres::SPARSE_NORMAL_CHOLESKY},
                      Case{Method::kAsker, true, ceres::SPARSE_SCHUR},
                      Case{Method::kAsker, true, ceres::ITERATIVE_SCHUR},
                      Case{Method::kIrls, true, ceres::SPARSE_SCHUR}),
    [](const ::testing::TestParamInfo<Case>& info) {
      return std::string(MethodToString(info.param.method)) + "_" +
             ceres::LinearSolverTypeToString(info.param.linear_solver);
    });

TEST(DampingScaling, ReportSaysWhichDamping) {
  Fit fit(1.0, 1.0, 1.0, false);
  const Outcome o = SolveFit(&fit, Method::kAsker, DampingScaling::kJacobianColumnNorms,
                             ceres::DENSE_NORMAL_CHOLESKY);
  EXPECT_THAT(o.summary.FullReport(), HasSubstr("lambda diag(max column norms^2)"));
  EXPECT_EQ(o.summary.damping_scaling, DampingScaling::kJacobianColumnNorms);
}

TEST(DampingScaling, RefusedWhereCeresSolvesTheSteps) {
  Options options;
  options.damping_scaling = DampingScaling::kJacobianColumnNorms;
  std::string error;
  options.step_linear_solver = StepLinearSolver::kCeres;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("Options::damping_scaling = jacobian_column_norms"));
  options.step_linear_solver = StepLinearSolver::kNative;
  options.scale_handling = ScaleHandling::kExplicitBlocks;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("kExplicitBlocks"));
  options.scale_handling = ScaleHandling::kEliminated;
  EXPECT_TRUE(options.IsValid(&error)) << error;
}

TEST(DampingScaling, ALinearSolverOnlyCeresHasFailsClearlyAndLeavesTheProblem) {
  Fit fit(1.0, 1.0, 1.0, false);
  const double a0 = fit.a, b0 = fit.b;
  const Outcome o = SolveFit(&fit, Method::kAsker, DampingScaling::kJacobianColumnNorms,
                             ceres::DENSE_QR);
  EXPECT_EQ(o.summary.termination_type, ceres::FAILURE);
  EXPECT_THAT(o.summary.message, HasSubstr("needs the native step solver"));
  EXPECT_EQ(fit.a, a0);
  EXPECT_EQ(fit.b, b0);
}

}  // namespace
}  // namespace ceres_asker
