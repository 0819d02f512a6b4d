// Bounds on parameters, with Ceres' semantics, on ASKER's native path and
// its Ceres-steps path: the start projected onto the box, every trial
// projected as Ceres' ParameterBlock::Plus projects it, and Ceres'
// feasibility errors for an empty box or a constant block outside its box.
#include <cmath>
#include <random>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

// y = a x + b with 30 % gross outliers, robust with the smooth truncated
// kernel; the true slope is 2, and a bound a ≤ 1.5 is active at the
// solution.
struct LineResidual {
  LineResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = y - (a[0] * x + b[0]);
    return true;
  }
  double x, y;
};

struct Line {
  double a = 0.0, b = 0.0;
  SmoothTruncatedLoss loss{0.5};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  Line(double a0, double b0, double upper_a) : a(a0), b(b0) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (int i = 0; i < 60; ++i) {
      const double x = -3.0 + 0.1 * i;
      const double y = i % 10 < 3 ? u(rng) * 4.0 : 2.0 * x + 1.0 + noise(rng);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<LineResidual, 1, 1, 1>(new LineResidual(x, y)),
          &loss, &a, &b);
    }
    problem.SetParameterUpperBound(&a, 0, upper_a);
  }
};

Options AskerOptions(StepLinearSolver step) {
  Options o;
  o.max_num_iterations = 60;
  o.step_linear_solver = step;
  o.solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  return o;
}

TEST(Bounds, NativeAndCeresStepsAgreeAndRespectAnActiveBound) {
  Line native(0.5, 0.0, 1.5), shadow(0.5, 0.0, 1.5);
  Summary ns, cs;
  Solve(AskerOptions(StepLinearSolver::kNative), &native.problem, &ns);
  Solve(AskerOptions(StepLinearSolver::kCeres), &shadow.problem, &cs);
  EXPECT_EQ(ns.step_linear_solver_used, StepLinearSolver::kNative);
  EXPECT_EQ(cs.step_linear_solver_used, StepLinearSolver::kCeres);
  EXPECT_LE(native.a, 1.5);
  EXPECT_EQ(native.a, 1.5) << "the bound is active at the solution";
  EXPECT_NEAR(native.a, shadow.a, 1e-9);
  EXPECT_NEAR(native.b, shadow.b, 1e-9);
  EXPECT_NEAR(ns.final_cost, cs.final_cost, 1e-9 * cs.final_cost);
  ASSERT_EQ(ns.iterations.size(), cs.iterations.size());
  // The constrained optimum for the inliers: plain Ceres from the same
  // start ends at the same bounded point.
  Line ceres_line(0.5, 0.0, 1.5);
  ceres::Solver::Options co;
  co.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  co.max_num_iterations = 200;
  ceres::Solver::Summary csum;
  ceres::Solve(co, &ceres_line.problem, &csum);
  EXPECT_EQ(ceres_line.a, 1.5);
  EXPECT_LE(ns.final_cost, csum.final_cost * (1.0 + 1e-6));
}

TEST(Bounds, AnInfeasibleStartIsProjectedAsCeresProjectsIt) {
  for (StepLinearSolver step : {StepLinearSolver::kNative, StepLinearSolver::kCeres}) {
    Line asker(2.5, 1.0, 1.5);  // a starts above its upper bound
    Line ceres_line(2.5, 1.0, 1.5);
    Summary s;
    Solve(AskerOptions(step), &asker.problem, &s);
    ceres::Solver::Options co;
    co.max_num_iterations = 0;  // evaluates the start only
    ceres::Solver::Summary cs;
    ceres::Solve(co, &ceres_line.problem, &cs);
    EXPECT_NEAR(s.initial_cost, cs.initial_cost, 1e-12 * cs.initial_cost)
        << StepLinearSolverToString(step);
    EXPECT_LE(asker.a, 1.5);
    EXPECT_NE(s.termination_type, ceres::FAILURE) << s.message;
  }
}

TEST(Bounds, AnEmptyBoxIsAnErrorAndTheParametersAreUnchanged) {
  Line line(0.5, 0.25, 1.5);
  line.problem.SetParameterLowerBound(&line.b, 0, 2.0);
  line.problem.SetParameterUpperBound(&line.b, 0, 2.0);
  Summary s;
  Solve(AskerOptions(StepLinearSolver::kNative), &line.problem, &s);
  EXPECT_EQ(s.termination_type, ceres::FAILURE);
  EXPECT_NE(s.message.find("empty box"), std::string::npos) << s.message;
  EXPECT_EQ(line.a, 0.5);
  EXPECT_EQ(line.b, 0.25);
}

TEST(Bounds, AConstantBlockOutsideItsBoxIsAnError) {
  Line line(0.5, 0.25, 1.5);
  line.problem.SetParameterLowerBound(&line.b, 0, 1.0);
  line.problem.SetParameterBlockConstant(&line.b);
  Summary s;
  Solve(AskerOptions(StepLinearSolver::kNative), &line.problem, &s);
  EXPECT_EQ(s.termination_type, ceres::FAILURE);
  EXPECT_NE(s.message.find("outside its bounds"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("value 0.25"), std::string::npos) << s.message;
  EXPECT_EQ(line.a, 0.5);
}

}  // namespace
}  // namespace ceres_asker
