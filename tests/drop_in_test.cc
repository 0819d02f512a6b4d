// The drop-in Solve(ceres::Solver::Options, …) against plain ceres::Solve on
// the same programs: what a user who swaps the call must get.
#include <cmath>
#include <memory>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "ceres_asker/internal/kernel_convexity.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

// ---- Programs of the kind Ceres' own examples are -------------------------

// y = exp(m x + c), as in Ceres' curve-fitting tutorial (data made here).
struct ExponentialResidual {
  ExponentialResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* m, const T* c, T* r) const {
    r[0] = y - exp(m[0] * x + c[0]);
    return true;
  }
  double x, y;
};

// Distance of a point to a circle (centre, radius).
struct CircleResidual {
  CircleResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* centre, const T* radius, T* r) const {
    const T dx = x - centre[0], dy = y - centre[1];
    r[0] = sqrt(dx * dx + dy * dy) - radius[0];
    return true;
  }
  double x, y;
};

// A program: builds its problem into *problem over the parameters it owns.
class Program {
 public:
  virtual ~Program() = default;
  virtual void Build(ceres::Problem* problem) = 0;
};

class CurveFit final : public Program {
 public:
  // loss_scale <= 0: plain least squares; every tenth point is an outlier
  // when outliers is set.
  CurveFit(bool robust, bool outliers, double loss_scale = 0.5)
      : robust_(robust), outliers_(outliers), loss_scale_(loss_scale) {}
  void Build(ceres::Problem* problem) override {
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.2);
    for (int i = 0; i < 100; ++i) {
      const double x = 0.05 * i;
      double y = std::exp(0.3 * x + 0.1) + noise(rng);
      if (outliers_ && i % 10 == 0) y += 3.0;
      ceres::LossFunction* loss =
          robust_ ? new ceres::CauchyLoss(loss_scale_) : nullptr;
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<ExponentialResidual, 1, 1, 1>(
              new ExponentialResidual(x, y)),
          loss, &m_, &c_);
    }
  }
  double m_ = 0.0, c_ = 0.0;

 private:
  bool robust_, outliers_;
  double loss_scale_;
};

// Points on a circle with noise, every fifth replaced by clutter; the loss
// is made by make_loss (one object per block, as Ceres' example does).
class CircleFit final : public Program {
 public:
  explicit CircleFit(std::function<ceres::LossFunction*()> make_loss)
      : make_loss_(std::move(make_loss)) {}
  void Build(ceres::Problem* problem) override {
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.05);
    std::uniform_real_distribution<double> clutter(-3.0, 3.0);
    for (int i = 0; i < 100; ++i) {
      const double a = 0.0628 * i;
      double x = 1.0 + 2.0 * std::cos(a) + noise(rng);
      double y = 2.0 + 2.0 * std::sin(a) + noise(rng);
      if (i % 5 == 0) {
        x = clutter(rng);
        y = clutter(rng);
      }
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<CircleResidual, 1, 2, 1>(
              new CircleResidual(x, y)),
          make_loss_(), centre_, radius_);
    }
  }
  double centre_[2] = {0.5, -0.3};
  double radius_[1] = {1.5};

 private:
  std::function<ceres::LossFunction*()> make_loss_;
};

// Rosenbrock as a least-squares problem, a classic that needs rejected
// steps: r = (10 (y − x²), 1 − x).
struct RosenbrockResidual {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = 10.0 * (x[1] - x[0] * x[0]);
    r[1] = 1.0 - x[0];
    return true;
  }
};

// Plain blocks (Rosenbrock, minimum at x = (1, 1)) and robust blocks that
// pull x[0] towards 3 but cannot be evaluated beyond x[0] = 1.5 (a domain
// edge, as a log or a square root has): both solvers must refuse the steps
// that cross it.
class Mixed final : public Program {
 public:
  void Build(ceres::Problem* problem) override {
    problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<RosenbrockResidual, 2, 2>(
            new RosenbrockResidual),
        nullptr, x_);
    for (int i = 0; i < 20; ++i) {
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<Offset, 1, 2>(
              new Offset(3.0 + 0.01 * i)),
          new ceres::CauchyLoss(0.5), x_);
    }
  }
  struct Offset {
    explicit Offset(double t) : t(t) {}
    template <typename T>
    bool operator()(const T* x, T* r) const {
      if (x[0] > T(1.5)) return false;
      r[0] = x[0] - t;
      return true;
    }
    double t;
  };
  double x_[2] = {-1.2, 1.0};
};

// Runs the program twice, once through each Solve, from the same start.
struct Runs {
  ceres::Solver::Summary plain, drop_in;
};

template <typename P, typename... Args>
Runs SolveBoth(const ceres::Solver::Options& options, Args... args) {
  Runs runs;
  {
    P program(args...);
    ceres::Problem problem;
    program.Build(&problem);
    ceres::Solve(options, &problem, &runs.plain);
  }
  {
    P program(args...);
    ceres::Problem problem;
    program.Build(&problem);
    ceres_asker::Solve(options, &problem, &runs.drop_in);
  }
  return runs;
}

double RelativeDifference(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

// Fields a program may read that Ceres always fills; −1 or empty means the
// drop-in forgot one.
::testing::AssertionResult FilledAsCeresFillsIt(
    const ceres::Solver::Summary& s) {
  const std::string report = s.FullReport();
  if (std::regex_search(report, std::regex("(^|\\s)-1(\\s|$)"))) {
    return ::testing::AssertionFailure() << "FullReport has a -1:\n" << report;
  }
  if (s.num_effective_parameters <= 0 ||
      s.num_effective_parameters_reduced <= 0 || s.num_parameters <= 0 ||
      s.num_residuals <= 0 || s.num_residual_blocks <= 0) {
    return ::testing::AssertionFailure() << "sizes missing:\n" << report;
  }
  if (s.num_jacobian_evaluations <= 0 || s.num_linear_solves <= 0 ||
      s.num_residual_evaluations < 0 || s.postprocessor_time_in_seconds < 0.0 ||
      s.linear_solver_time_in_seconds < 0.0 ||
      s.jacobian_evaluation_time_in_seconds < 0.0 ||
      s.residual_evaluation_time_in_seconds < 0.0) {
    return ::testing::AssertionFailure() << "counts or times missing:\n"
                                         << report;
  }
  if (s.iterations.empty() || s.iterations[0].iteration != 0) {
    return ::testing::AssertionFailure() << "iterations[0] is not the start";
  }
  for (size_t k = 0; k < s.iterations.size(); ++k) {
    if (s.iterations[k].iteration != static_cast<int>(k)) {
      return ::testing::AssertionFailure()
             << "iterations[" << k << "] is numbered "
             << s.iterations[k].iteration;
    }
  }
  if (s.num_successful_steps + s.num_unsuccessful_steps !=
      static_cast<int>(s.iterations.size())) {
    return ::testing::AssertionFailure()
           << "successful " << s.num_successful_steps << " + unsuccessful "
           << s.num_unsuccessful_steps << " != " << s.iterations.size()
           << " iterations (Ceres counts iteration 0 as successful)";
  }
  if (s.initial_cost != s.iterations[0].cost) {
    return ::testing::AssertionFailure()
           << "initial_cost " << s.initial_cost << " but iterations[0].cost "
           << s.iterations[0].cost;
  }
  return ::testing::AssertionSuccess();
}

// ---- The kernel test that decides which problems are graduated ------------

TEST(KernelConvexity, ConvexLossesAreRecognised) {
  using internal::IsConvexKernel;
  EXPECT_TRUE(IsConvexKernel(ceres::TrivialLoss()));
  EXPECT_TRUE(IsConvexKernel(ceres::HuberLoss(0.3)));
  EXPECT_TRUE(IsConvexKernel(ceres::HuberLoss(1e4)));
  EXPECT_TRUE(IsConvexKernel(ceres::SoftLOneLoss(2.0)));
  EXPECT_TRUE(IsConvexKernel(ceres::TolerantLoss(1.0, 0.5)));
  EXPECT_TRUE(IsConvexKernel(ceres::ScaledLoss(
      new ceres::HuberLoss(1.0), 3.0, ceres::TAKE_OWNERSHIP)));
  EXPECT_FALSE(IsConvexKernel(ceres::CauchyLoss(1.0)));
  EXPECT_FALSE(IsConvexKernel(ceres::CauchyLoss(1e-3)));
  EXPECT_FALSE(IsConvexKernel(ceres::ArctanLoss(1.0)));
  EXPECT_FALSE(IsConvexKernel(SmoothTruncatedLoss(1.0)));
  EXPECT_FALSE(IsConvexKernel(ceres::ScaledLoss(
      new ceres::CauchyLoss(1.0), 0.5, ceres::TAKE_OWNERSHIP)));
}

TEST(KernelConvexity, OneNonConvexBlockAmongManyIsFound) {
  double x = 1.0;
  ceres::Problem problem;
  auto* cost = new ceres::AutoDiffCostFunction<Mixed::Offset, 1, 2>(
      new Mixed::Offset(0.0));
  double y[2] = {0.0, 0.0};
  ceres::Problem::Options o;
  for (int i = 0; i < 50; ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Mixed::Offset, 1, 2>(
            new Mixed::Offset(i)),
        new ceres::HuberLoss(1.0), y);
  }
  EXPECT_FALSE(internal::HasNonConvexKernel(problem));
  problem.AddResidualBlock(cost, new ceres::CauchyLoss(1.0), y);
  EXPECT_TRUE(internal::HasNonConvexKernel(problem));
  (void)x;
}

// ---- Plain least squares is plain Ceres -----------------------------------

TEST(DropIn, LeastSquaresEqualsCeres) {
  ceres::Solver::Options options;
  const Runs runs = SolveBoth<CurveFit>(options, false, false);
  EXPECT_EQ(runs.drop_in.termination_type, runs.plain.termination_type);
  EXPECT_LE(RelativeDifference(runs.drop_in.final_cost, runs.plain.final_cost),
            1e-9);
  EXPECT_EQ(runs.drop_in.iterations.size(), runs.plain.iterations.size());
  EXPECT_EQ(runs.drop_in.num_successful_steps, runs.plain.num_successful_steps);
  EXPECT_EQ(runs.drop_in.num_effective_parameters,
            runs.plain.num_effective_parameters);
  EXPECT_TRUE(FilledAsCeresFillsIt(runs.drop_in));
}

TEST(DropIn, RosenbrockNeedsRejectedStepsAndConverges) {
  ceres::Solver::Options options;
  options.max_num_iterations = 200;
  options.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Summary plain, drop_in;
  double a[2] = {-1.2, 1.0}, b[2] = {-1.2, 1.0};
  for (int k = 0; k < 2; ++k) {
    ceres::Problem problem;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RosenbrockResidual, 2, 2>(
            new RosenbrockResidual),
        nullptr, k == 0 ? a : b);
    if (k == 0) {
      ceres::Solve(options, &problem, &plain);
    } else {
      ceres_asker::Solve(options, &problem, &drop_in);
    }
  }
  EXPECT_EQ(drop_in.termination_type, ceres::CONVERGENCE);
  EXPECT_EQ(drop_in.termination_type, plain.termination_type);
  EXPECT_NEAR(b[0], 1.0, 1e-6);
  EXPECT_NEAR(b[1], 1.0, 1e-6);
  EXPECT_NEAR(b[0], a[0], 1e-12);
}

// Each of Ceres' tolerances stops a run with its own message, through the
// drop-in, on a problem that ASKER graduates.
TEST(DropIn, EachToleranceStopsWithItsOwnMessage) {
  struct Case {
    const char* name;
    std::function<void(ceres::Solver::Options*)> set;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"function", [](ceres::Solver::Options* o) {
         o->function_tolerance = 1e-3;
         o->gradient_tolerance = 0.0;
         o->parameter_tolerance = 0.0;
       }, "Function tolerance reached"},
      {"gradient", [](ceres::Solver::Options* o) {
         o->function_tolerance = 0.0;
         o->gradient_tolerance = 1e-2;
         o->parameter_tolerance = 0.0;
       }, "Gradient tolerance reached"},
      {"parameter", [](ceres::Solver::Options* o) {
         o->function_tolerance = 0.0;
         o->gradient_tolerance = 0.0;
         o->parameter_tolerance = 1e-3;
       }, "Parameter tolerance reached"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    ceres::Solver::Options options;
    // Few enough that the graduation stops at the budget (90 % of it) and
    // Ceres' part has real steps to take: started at a minimum, Ceres'
    // only test that can fire is the function tolerance (on a zero change).
    options.max_num_iterations = 20;
    c.set(&options);
    CircleFit fit([] { return new ceres::CauchyLoss(0.1); });
    ceres::Problem problem;
    fit.Build(&problem);
    ceres::Solver::Summary summary;
    ceres_asker::Solve(options, &problem, &summary);
    EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
    EXPECT_NE(summary.message.find(c.message), std::string::npos)
        << summary.message;
    EXPECT_NE(summary.message.find("ASKER graduated 100"), std::string::npos)
        << summary.message;
  }
}

// ---- Robust problems: fast where they are easy ----------------------------

TEST(DropIn, ConvexLossIsNoWorseThanCeres) {
  for (double scale : {0.1, 1.0}) {
    SCOPED_TRACE(scale);
    ceres::Solver::Options options;
    options.max_num_iterations = 10;
    Runs huber = SolveBoth<CircleFit>(
        options, std::function<ceres::LossFunction*()>(
                     [scale] { return new ceres::HuberLoss(scale); }));
    EXPECT_LE(huber.drop_in.final_cost, huber.plain.final_cost * 1.001);
    EXPECT_TRUE(FilledAsCeresFillsIt(huber.drop_in));
    Runs soft = SolveBoth<CircleFit>(
        options, std::function<ceres::LossFunction*()>([scale] {
          return new ceres::ScaledLoss(new ceres::SoftLOneLoss(scale), 2.0,
                                       ceres::TAKE_OWNERSHIP);
        }));
    EXPECT_LE(soft.drop_in.final_cost, soft.plain.final_cost * 1.001);
  }
}

TEST(DropIn, EasyRedescendingProblemsReachCeresCostQuickly) {
  ceres::Solver::Options options;
  options.max_num_iterations = 100;
  {
    SCOPED_TRACE("circle fit, Cauchy");
    Runs r = SolveBoth<CircleFit>(
        options, std::function<ceres::LossFunction*()>(
                     [] { return new ceres::CauchyLoss(0.1); }));
    ASSERT_EQ(r.plain.termination_type, ceres::CONVERGENCE);
    EXPECT_EQ(r.drop_in.termination_type, ceres::CONVERGENCE)
        << r.drop_in.message;
    EXPECT_LE(r.drop_in.final_cost,
              r.plain.final_cost * (1.0 + 1e-6));
    EXPECT_LE(r.drop_in.iterations.size(), 3 * r.plain.iterations.size())
        << r.drop_in.message;
    EXPECT_TRUE(FilledAsCeresFillsIt(r.drop_in));
  }
  {
    SCOPED_TRACE("robust curve fitting, Cauchy(0.5)");
    Runs r = SolveBoth<CurveFit>(options, true, true, 0.5);
    ASSERT_EQ(r.plain.termination_type, ceres::CONVERGENCE);
    EXPECT_EQ(r.drop_in.termination_type, ceres::CONVERGENCE)
        << r.drop_in.message;
    EXPECT_LE(r.drop_in.final_cost, r.plain.final_cost * (1.0 + 1e-6));
    EXPECT_LE(r.drop_in.iterations.size(), 3 * r.plain.iterations.size())
        << r.drop_in.message;
  }
}

// ITERATIVE_SCHUR (the native inexact step in the graduation, Ceres'
// conjugate gradients after it) ends where DENSE_SCHUR ends, and the
// merged Summary counts conjugate-gradient iterations as Ceres does.
TEST(DropIn, IterativeSchurEndsWhereDenseSchurEnds) {
  ceres::Solver::Options dense;
  dense.max_num_iterations = 100;
  dense.linear_solver_type = ceres::DENSE_SCHUR;
  ceres::Solver::Options iterative = dense;
  iterative.linear_solver_type = ceres::ITERATIVE_SCHUR;
  iterative.preconditioner_type = ceres::SCHUR_JACOBI;
  iterative.eta = 1e-6;
  auto loss = [] { return new ceres::CauchyLoss(0.1); };
  const Runs d = SolveBoth<CircleFit>(dense, std::function<ceres::LossFunction*()>(loss));
  const Runs i = SolveBoth<CircleFit>(iterative, std::function<ceres::LossFunction*()>(loss));
  ASSERT_EQ(i.drop_in.termination_type, ceres::CONVERGENCE) << i.drop_in.message;
  EXPECT_EQ(i.drop_in.linear_solver_type_used, ceres::ITERATIVE_SCHUR);
  EXPECT_NEAR(i.drop_in.final_cost, d.drop_in.final_cost, 1e-6 * d.drop_in.final_cost);
  EXPECT_LE(i.drop_in.final_cost, i.plain.final_cost * (1.0 + 1e-6));
  EXPECT_TRUE(FilledAsCeresFillsIt(i.drop_in));
  int cg = 0;
  for (size_t k = 1; k < i.drop_in.iterations.size(); ++k) {
    EXPECT_GE(i.drop_in.iterations[k].linear_solver_iterations, 1) << "iteration " << k;
    cg += i.drop_in.iterations[k].linear_solver_iterations;
  }
  EXPECT_GT(cg, static_cast<int>(i.drop_in.iterations.size()) - 1)
      << "some step needs more than one conjugate-gradient iteration";
}

// Robust and plain blocks together, with steps that are refused:
// the Summary adds up, and CONVERGENCE is Ceres' own.
TEST(DropIn, MixedProblemSummaryAddsUp) {
  ceres::Solver::Options options;
  options.max_num_iterations = 200;
  options.linear_solver_type = ceres::DENSE_QR;
  const Runs r = SolveBoth<Mixed>(options);
  EXPECT_TRUE(FilledAsCeresFillsIt(r.drop_in));
  EXPECT_EQ(r.drop_in.termination_type, ceres::CONVERGENCE)
      << r.drop_in.message;
  // Both stop on the function tolerance (1e-6 per step) in the same basin;
  // measured 6.157799 against 6.157777.
  EXPECT_LE(r.drop_in.final_cost, r.plain.final_cost * (1.0 + 1e-5));
  EXPECT_GT(r.drop_in.num_unsuccessful_steps, 0) << r.drop_in.FullReport();
  EXPECT_NE(r.drop_in.BriefReport().find("Ceres Solver Report"),
            std::string::npos);
}

// Bounds hold at the end and the drop-in is as successful as plain Ceres.
TEST(DropIn, BoundsAreRespected) {
  ceres::Solver::Options options;
  options.max_num_iterations = 100;
  Runs runs;
  const double upper = 1.95;
  for (int k = 0; k < 2; ++k) {
    CircleFit fit([] { return new ceres::CauchyLoss(0.1); });
    ceres::Problem problem;
    fit.Build(&problem);
    // The centre's y bound is active at the minimum (about 2.005 free).
    problem.SetParameterUpperBound(fit.centre_, 1, upper);
    problem.SetParameterLowerBound(fit.centre_, 0, 0.2);
    problem.SetParameterUpperBound(fit.radius_, 0, 2.2);
    if (k == 0) {
      ceres::Solve(options, &problem, &runs.plain);
    } else {
      ceres_asker::Solve(options, &problem, &runs.drop_in);
    }
    EXPECT_LE(fit.centre_[1], upper);
    EXPECT_GE(fit.centre_[0], 0.2);
    EXPECT_LE(fit.radius_[0], 2.2);
    EXPECT_NEAR(fit.centre_[1], upper, 1e-12);
  }
  EXPECT_EQ(runs.drop_in.termination_type, ceres::CONVERGENCE)
      << runs.drop_in.message;
  // Ceres' own projected steps end where the bounds stall them, a little
  // apart on the two paths (measured: 0.568138 against 0.568102, and
  // 0.568083 against 0.568069 with tolerances at 1e-15).
  EXPECT_LE(runs.drop_in.final_cost, runs.plain.final_cost * (1.0 + 1e-4));
}

// The user's callbacks see every iteration once, numbered as the Summary
// numbers them, across both parts.
TEST(DropIn, CallbacksSeeOneIterationSequence) {
  struct Recorder final : public ceres::IterationCallback {
    ceres::CallbackReturnType operator()(
        const ceres::IterationSummary& s) override {
      seen.push_back(s.iteration);
      return ceres::SOLVER_CONTINUE;
    }
    std::vector<int> seen;
  } recorder;
  ceres::Solver::Options options;
  options.callbacks.push_back(&recorder);
  CurveFit fit(true, true);
  ceres::Problem problem;
  fit.Build(&problem);
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  ASSERT_EQ(recorder.seen.size(), summary.iterations.size());
  for (size_t k = 0; k < recorder.seen.size(); ++k) {
    EXPECT_EQ(recorder.seen[k], static_cast<int>(k));
  }
}

// A callback that stops the run: its termination, not Ceres'.
TEST(DropIn, CallbackTerminationStands) {
  struct StopAt final : public ceres::IterationCallback {
    ceres::CallbackReturnType operator()(
        const ceres::IterationSummary& s) override {
      return s.iteration == 3 ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                              : ceres::SOLVER_CONTINUE;
    }
  } stop;
  ceres::Solver::Options options;
  options.callbacks.push_back(&stop);
  CurveFit fit(true, true);
  ceres::Problem problem;
  fit.Build(&problem);
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::USER_SUCCESS) << summary.message;
  EXPECT_EQ(summary.iterations.size(), 4u);
}

// A callback's SOLVER_ABORT, in the graduation or in the Ceres part: the
// problem holds the best iterate of the whole run (Ceres' own abort would
// leave the start of its part), reported as Ceres reports an abort.
TEST(DropIn, AnAbortInEitherPartLeavesTheBestIterate) {
  struct AbortAt final : public ceres::IterationCallback {
    explicit AbortAt(int k) : k(k) {}
    ceres::CallbackReturnType operator()(
        const ceres::IterationSummary& s) override {
      return s.iteration == k ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
    }
    int k;
  };
  ceres::Solver::Options options;
  options.max_num_iterations = 60;
  options.function_tolerance = 1e-12;  // a Ceres part of several iterations
  ceres::Solver::Summary full;
  {
    CurveFit fit(true, true);
    ceres::Problem problem;
    fit.Build(&problem);
    ceres_asker::Solve(options, &problem, &full);
  }
  int graduated = -1;
  const std::string marker = "graduated ";
  const size_t at = full.message.find(" for ", full.message.find(marker));
  ASSERT_NE(at, std::string::npos) << full.message;
  graduated = std::stoi(full.message.substr(at + 5));
  const int total = static_cast<int>(full.iterations.size()) - 1;
  ASSERT_GE(total - graduated, 3) << full.message;
  for (int k : {2, graduated + 2}) {
    AbortAt abort(k);
    ceres::Solver::Options o = options;
    o.callbacks.push_back(&abort);
    CurveFit fit(true, true);
    ceres::Problem problem;
    fit.Build(&problem);
    ceres::Solver::Summary summary;
    ceres_asker::Solve(o, &problem, &summary);
    EXPECT_EQ(summary.termination_type, ceres::USER_FAILURE) << k << summary.message;
    ASSERT_EQ(summary.iterations.size(), static_cast<size_t>(k + 1)) << k;
    double best = summary.iterations[0].cost;
    for (const auto& it : summary.iterations) best = std::min(best, it.cost);
    double cost = 0.0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr,
                     nullptr);
    EXPECT_NEAR(cost, best, 1e-12 * best) << k;
    EXPECT_NEAR(summary.final_cost, best, 1e-12 * best) << k;
    // In the Ceres part: below where that part started.
    if (k > graduated) {
      EXPECT_LT(cost, summary.iterations[graduated].cost) << k;
    }
  }
}

// Options Ceres refuses are refused the same way, with Ceres' message.
TEST(DropIn, InvalidOptionsAreCeresErrors) {
  ceres::Solver::Options options;
  options.max_num_iterations = -1;
  CurveFit fit(true, true);
  ceres::Problem problem;
  fit.Build(&problem);
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_NE(summary.message.find("max_num_iterations"), std::string::npos)
      << summary.message;
  EXPECT_EQ(fit.m_, 0.0);
}

// A preconditioner CGNR cannot take passes Ceres 2.1's IsValid and then
// CHECK-fails in ceres::Solve; the drop-in reports it as an invalid option.
TEST(DropIn, APreconditionerTheSolverCannotTakeIsAFailureNotACrash) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::CGNR;
  options.preconditioner_type = ceres::SCHUR_JACOBI;
  CurveFit fit(true, true);
  ceres::Problem problem;
  fit.Build(&problem);
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_NE(summary.message.find("SCHUR_JACOBI does not go with CGNR"), std::string::npos)
      << summary.message;
  EXPECT_EQ(fit.m_, 0.0);
}

// check_gradients finds a wrong Jacobian before the graduation uses it, and
// ends the run as Ceres does, parameters untouched.
TEST(DropIn, CheckGradientsFindsAWrongJacobian) {
  struct WrongJacobian final : public ceres::SizedCostFunction<1, 1> {
    bool Evaluate(double const* const* p, double* r,
                  double** J) const override {
      r[0] = p[0][0] * p[0][0] - 2.0;
      if (J != nullptr && J[0] != nullptr) J[0][0] = 3.0 * p[0][0];  // 2x
      return true;
    }
  };
  double x = 3.0;
  ceres::Problem problem;
  problem.AddResidualBlock(new WrongJacobian, new ceres::CauchyLoss(1.0), &x);
  ceres::Solver::Options options;
  options.check_gradients = true;
  ceres::Solver::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_NE(summary.message.find("Gradient"), std::string::npos)
      << summary.message;
  EXPECT_EQ(x, 3.0);
}

// The GradientProblem form of ceres::Solve swaps too, and changes nothing.
TEST(DropIn, GradientProblemIsCeresItself) {
  struct Rosenbrock final : public ceres::FirstOrderFunction {
    bool Evaluate(const double* x, double* cost,
                  double* gradient) const override {
      cost[0] = (1.0 - x[0]) * (1.0 - x[0]) +
                100.0 * (x[1] - x[0] * x[0]) * (x[1] - x[0] * x[0]);
      if (gradient != nullptr) {
        gradient[0] = -2.0 * (1.0 - x[0]) -
                      400.0 * (x[1] - x[0] * x[0]) * x[0];
        gradient[1] = 200.0 * (x[1] - x[0] * x[0]);
      }
      return true;
    }
    int NumParameters() const override { return 2; }
  };
  ceres::GradientProblem problem(new Rosenbrock);
  ceres::GradientProblemSolver::Options options;
  double a[2] = {-1.2, 1.0}, b[2] = {-1.2, 1.0};
  ceres::GradientProblemSolver::Summary plain, drop_in;
  ceres::Solve(options, problem, a, &plain);
  ceres_asker::Solve(options, problem, b, &drop_in);
  EXPECT_EQ(drop_in.termination_type, plain.termination_type);
  EXPECT_EQ(drop_in.final_cost, plain.final_cost);
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[1], b[1]);
  EXPECT_NEAR(b[0], 1.0, 1e-6);
}

// ---- The method itself: with nothing left to graduate, it is LM ----------

// A rejected step at h = 0 raises λ and the run goes on; it is never a
// convergence (the stall the drop-in issue found).
TEST(AskerWithoutScales, RejectedStepRaisesLambda) {
  double x[2] = {-1.2, 1.0};
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<RosenbrockResidual, 2, 2>(
          new RosenbrockResidual),
      nullptr, x);
  Options options;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.initial_lambda = 1e-5;
  options.min_lambda = 1e-9;
  Summary summary;
  ceres_asker::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  EXPECT_NEAR(x[0], 1.0, 1e-5);
  EXPECT_NEAR(x[1], 1.0, 1e-5);
  ASSERT_GT(summary.num_rejected_steps, 0);
  EXPECT_EQ(summary.num_restoration_steps, 0);
  for (size_t k = 1; k + 1 < summary.iterations.size(); ++k) {
    if (summary.iterations[k].step_kind == StepKind::kRejected) {
      EXPECT_GT(summary.iterations[k + 1].lambda, summary.iterations[k].lambda)
          << "iteration " << k;
    }
  }
  // Convergence follows a kept step, or λ so large that no step is left.
  if (summary.iterations.back().step_kind != StepKind::kCooperative) {
    EXPECT_NE(summary.message.find("No step decreases the cost"),
              std::string::npos)
        << summary.message;
    EXPECT_GT(summary.iterations.back().lambda, 1e15);
  }
}

}  // namespace
}  // namespace ceres_asker
