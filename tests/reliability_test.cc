// Reliability: what Solve does when things go wrong or run side by side.
//
//   NanResiduals.*      cost functions that return true with NaN residuals
//                       (and Jacobians) at some trial points: every method,
//                       explicit scale blocks and the ceres-style drop-in end
//                       usable, finite, at a point where the cost is finite.
//   TimeLimit.*         a tiny max_solver_time_in_seconds on a slow problem.
//   Repeatability.*     the same problem from the same start gives the same
//                       bits, with 1 and with 2 threads.
//   Concurrency.*       four std::threads solving their own problems at the
//                       same time give the sequential result bit for bit.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "ceres_asker/ceres_asker.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/line_residual.h"

namespace ceres_asker {
namespace {

using ::testing::StartsWith;

constexpr Method kRobustMethods[] = {Method::kAsker, Method::kIrls, Method::kGnc,
                                     Method::kLmMoo};

double ProblemCost(ceres::Problem* problem) {
  double cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr,
                                nullptr, nullptr));
  return cost;
}

uint64_t Bits(double x) {
  uint64_t u;
  std::memcpy(&u, &x, sizeof(u));
  return u;
}

// ---------------------------------------------------------------------------
// A robust line fit y = a x + b whose cost function returns *true* with NaN
// residuals (and NaN Jacobians) at some points:
//   kRegion:    wherever a > 1.5. The optimum (a = 2) lies beyond, so every
//               method keeps proposing steps into the NaN region.
//   kScattered: at every third distinct point the solver evaluates (the 2nd,
//               5th, 8th, ...; never the start), and only in every fifth
//               residual block there. Whether a point is NaN is remembered,
//               so it is a function of the point: a point evaluated again
//               (a linearisation after an accepted trial) gives the same.

//   kJacobianRegion: the residuals are finite everywhere, only the
//               Jacobians are NaN where a > 1.5: a point there can be
//               judged but not linearised.

enum class NanMode { kRegion, kScattered, kJacobianRegion };

constexpr double kNanRegionStart = 1.5;

struct NanCounter {
  std::atomic<int> nan_evaluations{0};
  std::mutex mutex;
  std::map<std::pair<uint64_t, uint64_t>, bool> is_nan_point;

  bool IsScatteredNanPoint(double a, double b) {
    std::lock_guard<std::mutex> lock(mutex);
    const auto key = std::make_pair(Bits(a), Bits(b));
    auto it = is_nan_point.find(key);
    if (it == is_nan_point.end()) {
      const bool nan = is_nan_point.size() % 3 == 1;
      it = is_nan_point.emplace(key, nan).first;
    }
    return it->second;
  }
};

class NanLineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  NanLineResidual(double x, double y, int index, NanMode mode, NanCounter* counter)
      : x_(x), y_(y), index_(index), mode_(mode), counter_(counter) {}

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double a = p[0][0], b = p[0][1];
    if (mode_ == NanMode::kJacobianRegion) {
      r[0] = a * x_ + b - y_;
      if (J != nullptr && J[0] != nullptr) {
        const bool nan = a > kNanRegionStart;
        if (nan) counter_->nan_evaluations.fetch_add(1, std::memory_order_relaxed);
        J[0][0] = nan ? std::numeric_limits<double>::quiet_NaN() : x_;
        J[0][1] = nan ? std::numeric_limits<double>::quiet_NaN() : 1.0;
      }
      return true;
    }
    if (IsNanPoint(a, b)) {
      counter_->nan_evaluations.fetch_add(1, std::memory_order_relaxed);
      r[0] = std::numeric_limits<double>::quiet_NaN();
      if (J != nullptr && J[0] != nullptr) {
        J[0][0] = J[0][1] = std::numeric_limits<double>::quiet_NaN();
      }
      return true;  // not false: the NaN must be caught by the solver
    }
    r[0] = a * x_ + b - y_;
    if (J != nullptr && J[0] != nullptr) {
      J[0][0] = x_;
      J[0][1] = 1.0;
    }
    return true;
  }

 private:
  bool IsNanPoint(double a, double b) const {
    if (mode_ == NanMode::kRegion) return a > kNanRegionStart;
    // Decided for every block, so that the order of the points is the
    // order in which the solver visits them.
    const bool nan_point = counter_->IsScatteredNanPoint(a, b);
    return nan_point && index_ % 5 == 0;
  }

  double x_, y_;
  int index_;
  NanMode mode_;
  NanCounter* counter_;
};

struct NanLineProblem {
  double ab[2] = {0.0, 0.0};
  NanCounter counter;
  ceres::Problem problem;

  explicit NanLineProblem(NanMode mode) {
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.05);
    const int n = 40;
    for (int i = 0; i < n; ++i) {
      const double x = -2.0 + 4.0 * i / (n - 1);
      double y = 2.0 * x + 1.0 + noise(rng);
      if (i % 4 == 1) y += 6.0 + i % 3;  // 25 % gross outliers
      ceres::LossFunction* loss =
          i % 2 ? static_cast<ceres::LossFunction*>(new ceres::CauchyLoss(0.5))
                : new ceres::HuberLoss(0.5);
      problem.AddResidualBlock(new NanLineResidual(x, y, i, mode, &counter), loss, ab);
    }
  }
};

Options NanOptions(Method method) {
  Options options;
  options.method = method;
  options.max_num_iterations = 30;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  return options;
}

// What every run on a NaN problem must end with.
void ExpectUsableAndFinite(NanLineProblem& m, const Summary& summary, NanMode mode,
                           const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_TRUE(summary.IsSolutionUsable())
      << ceres::TerminationTypeToString(summary.termination_type) << ": "
      << summary.message;
  EXPECT_TRUE(std::isfinite(m.ab[0]) && std::isfinite(m.ab[1]))
      << m.ab[0] << " " << m.ab[1];
  EXPECT_TRUE(std::isfinite(summary.initial_cost));
  EXPECT_TRUE(std::isfinite(summary.final_cost)) << summary.final_cost;
  // The returned point is one where the cost is finite, and it is the
  // reported one.
  const double cost = ProblemCost(&m.problem);
  EXPECT_TRUE(std::isfinite(cost));
  EXPECT_EQ(summary.final_cost, cost);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  ASSERT_FALSE(summary.iterations.empty());
  for (const IterationRecord& r : summary.iterations) {
    EXPECT_TRUE(std::isfinite(r.cost)) << "iteration " << r.iteration;
    EXPECT_TRUE(std::isfinite(r.best_cost)) << "iteration " << r.iteration;
  }
  if (mode != NanMode::kScattered) EXPECT_LE(m.ab[0], kNanRegionStart);
  // The NaN path was really taken.
  EXPECT_GT(m.counter.nan_evaluations.load(), 0);
}

TEST(NanResiduals, EveryMethodEndsUsableAndFiniteInTheNanRegionProblem) {
  for (Method method : kRobustMethods) {
    NanLineProblem m(NanMode::kRegion);
    Summary summary;
    Solve(NanOptions(method), &m.problem, &summary);
    ExpectUsableAndFinite(m, summary, NanMode::kRegion, MethodToString(method));
    // It got close to the best it can do, a = 1.5.
    EXPECT_GT(m.ab[0], 1.0) << MethodToString(method);
  }
}

TEST(NanResiduals, EveryMethodEndsUsableAndFiniteWithScatteredNanPoints) {
  for (Method method : kRobustMethods) {
    NanLineProblem m(NanMode::kScattered);
    Summary summary;
    Solve(NanOptions(method), &m.problem, &summary);
    ExpectUsableAndFinite(m, summary, NanMode::kScattered, MethodToString(method));
    EXPECT_TRUE(summary.IsSolutionUsable()) << MethodToString(method);
  }
}

// A point whose Jacobian is not finite cannot be a linearisation point: the
// methods must not move there (a trial evaluated with its Jacobians is
// refused; one evaluated without them and kept is linearised at once, and
// refused when that fails), and nothing non-finite reaches the result.
TEST(NanJacobians, EveryMethodStaysWhereItCanLinearise) {
  for (Method method : kRobustMethods) {
    SCOPED_TRACE(MethodToString(method));
    NanLineProblem m(NanMode::kJacobianRegion);
    Summary summary;
    Solve(NanOptions(method), &m.problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable())
        << ceres::TerminationTypeToString(summary.termination_type) << ": "
        << summary.message;
    EXPECT_TRUE(std::isfinite(m.ab[0]) && std::isfinite(m.ab[1]));
    EXPECT_LE(m.ab[0], kNanRegionStart);
    EXPECT_GT(m.ab[0], 1.0);
    EXPECT_EQ(summary.final_cost, ProblemCost(&m.problem));
    EXPECT_LT(summary.final_cost, summary.initial_cost);
    EXPECT_GT(m.counter.nan_evaluations.load(), 0);
  }
}

TEST(NanResiduals, ExplicitScaleBlocksSurvive) {
  for (NanMode mode : {NanMode::kRegion, NanMode::kScattered, NanMode::kJacobianRegion}) {
    NanLineProblem m(mode);
    Options options = NanOptions(Method::kAsker);
    options.scale_handling = ScaleHandling::kExplicitBlocks;
    Summary summary;
    Solve(options, &m.problem, &summary);
    EXPECT_EQ(summary.scale_handling, ScaleHandling::kExplicitBlocks);
    ExpectUsableAndFinite(m, summary, mode,
                          mode == NanMode::kRegion      ? "explicit, region"
                          : mode == NanMode::kScattered ? "explicit, scattered"
                                                        : "explicit, Jacobian region");
  }
}

TEST(NanResiduals, CeresStyleDropInSurvives) {
  for (NanMode mode : {NanMode::kRegion, NanMode::kScattered}) {
    SCOPED_TRACE(mode == NanMode::kRegion ? "region" : "scattered");
    NanLineProblem m(mode);
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 30;
    ceres::Solver::Summary summary;
    ceres_asker::Solve(options, &m.problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_TRUE(std::isfinite(m.ab[0]) && std::isfinite(m.ab[1]));
    EXPECT_TRUE(std::isfinite(summary.final_cost));
    EXPECT_EQ(summary.final_cost, ProblemCost(&m.problem));
    EXPECT_LT(summary.final_cost, summary.initial_cost);
    for (const ceres::IterationSummary& s : summary.iterations) {
      EXPECT_TRUE(std::isfinite(s.cost)) << "iteration " << s.iteration;
    }
    if (mode == NanMode::kRegion) EXPECT_LE(m.ab[0], kNanRegionStart);
    EXPECT_GT(m.counter.nan_evaluations.load(), 0);
  }
}

// ---------------------------------------------------------------------------
// A slow problem (each residual evaluation sleeps) and a tiny time limit.

class SleepyLineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  SleepyLineResidual(double x, double y, std::atomic<int>* calls)
      : x_(x), y_(y), calls_(calls) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    ++*calls_;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    testing_util::EvaluateLine(x_, y_, p[0][0], p[0][1], r, J);
    return true;
  }

 private:
  double x_, y_;
  std::atomic<int>* calls_;
};

struct SleepyProblem {
  double ab[2] = {-1.0, 3.0};
  std::atomic<int> calls{0};  // of the cost functions, each sleeping >= 100 µs
  ceres::Problem problem;
  SleepyProblem() {
    const int n = 20;
    for (int i = 0; i < n; ++i) {
      const double x = -1.0 + 2.0 * i / (n - 1);
      double y = 0.5 * x - 2.0;
      if (i % 5 == 2) y += 4.0;
      problem.AddResidualBlock(new SleepyLineResidual(x, y, &calls), new ceres::CauchyLoss(0.3), ab);
    }
  }
};

TEST(TimeLimit, TinyLimitEndsUsableWithTheBestIterate) {
  // One evaluation of the 20 blocks sleeps >= 2 ms, so 50 ms allow a few
  // iterations and never 1000.
  constexpr double kLimit = 0.05;
  constexpr int kMaxIterations = 1000;
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo,
                        Method::kCeres}) {
    SCOPED_TRACE(MethodToString(method));
    SleepyProblem m;
    Options options;
    options.method = method;
    options.max_num_iterations = kMaxIterations;
    options.max_solver_time_in_seconds = kLimit;
    // Never stop for convergence before the time is up.
    options.function_tolerance = 0.0;
    options.solver_options.function_tolerance = 0.0;
    options.solver_options.gradient_tolerance = 0.0;
    options.solver_options.parameter_tolerance = 0.0;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    Summary summary;
    Solve(options, &m.problem, &summary);

    EXPECT_EQ(summary.termination_type, ceres::NO_CONVERGENCE) << summary.message;
    EXPECT_THAT(summary.message, StartsWith("Maximum solver time reached"));
    EXPECT_TRUE(summary.IsSolutionUsable());
    // At least one step was taken, so "the best iterate" means something.
    ASSERT_GE(summary.iterations.size(), 2u);
    EXPECT_LT(summary.iterations.size(), static_cast<size_t>(kMaxIterations) + 1);
    // It stopped soon after the limit, counted without a clock: every cost
    // function call sleeps >= 100 µs on the solve's one thread, so more than
    // 5 500 calls would mean the solve ran on 0.5 s past the limit, in its
    // iterations or outside them. A slow machine only lowers the count.
    EXPECT_LE(m.calls.load(), static_cast<int>((kLimit + 0.5) / 1e-4));

    EXPECT_TRUE(std::isfinite(m.ab[0]) && std::isfinite(m.ab[1]));
    double best = summary.iterations[0].cost;
    for (const IterationRecord& r : summary.iterations) best = std::min(best, r.cost);
    EXPECT_EQ(summary.final_cost, best);
    EXPECT_EQ(summary.final_cost, ProblemCost(&m.problem));
    EXPECT_LE(summary.final_cost, summary.initial_cost);
  }
}

// ---------------------------------------------------------------------------
// A small bundle adjustment problem: 5 cameras (angle-axis, translation),
// 60 points, every point seen by every camera, 15 % gross outliers.

struct Projection {
  Projection(double u, double v) : u_(u), v_(v) {}
  template <typename T>
  bool operator()(const T* camera, const T* point, T* r) const {
    T p[3];
    ceres::AngleAxisRotatePoint(camera, point, p);
    for (int k = 0; k < 3; ++k) p[k] += camera[3 + k];
    r[0] = T(500.0) * p[0] / p[2] - T(u_);
    r[1] = T(500.0) * p[1] / p[2] - T(v_);
    return true;
  }
  double u_, v_;
};

struct SmallBundle {
  static constexpr int kCameras = 5;
  static constexpr int kPoints = 60;
  // All parameters in one array, cameras first or points first: the same
  // problem at different addresses (Ceres lists parameter blocks by
  // address).
  std::vector<double> storage;
  double* cameras = nullptr;
  double* points = nullptr;
  SmoothTruncatedLoss loss{3.0};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};

  explicit SmallBundle(bool points_first = false)
      : storage(6 * kCameras + 3 * kPoints) {
    cameras = storage.data() + (points_first ? 3 * kPoints : 0);
    points = storage.data() + (points_first ? 0 : 6 * kCameras);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.5);
    std::vector<double> true_cameras(6 * kCameras), true_points(3 * kPoints);
    for (int i = 0; i < kCameras; ++i) {
      double* c = &true_cameras[6 * i];
      c[0] = 0.05 * unit(rng);
      c[1] = 0.1 * (i - 2);
      c[2] = 0.05 * unit(rng);
      c[3] = 0.5 * (i - 2);
      c[4] = 0.2 * unit(rng);
      c[5] = 8.0;
    }
    for (double& x : true_points) x = unit(rng);
    for (int k = 0; k < 6 * kCameras; ++k) {
      cameras[k] = true_cameras[k] + 0.002 * unit(rng);
    }
    for (int k = 0; k < 3 * kPoints; ++k) {
      points[k] = true_points[k] + 0.02 * unit(rng);
    }
    int k = 0;
    for (int i = 0; i < kCameras; ++i) {
      for (int j = 0; j < kPoints; ++j, ++k) {
        double uv[2];
        Projection(0.0, 0.0)(&true_cameras[6 * i], &true_points[3 * j], uv);
        uv[0] += noise(rng);
        uv[1] += noise(rng);
        if (k % 7 == 3) {  // gross outliers
          uv[0] += (unit(rng) > 0 ? 1.0 : -1.0) * (200.0 + 100.0 * unit(rng));
          uv[1] += 100.0 * unit(rng);
        }
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<Projection, 2, 6, 3>(
                new Projection(uv[0], uv[1])),
            &loss, &cameras[6 * i], &points[3 * j]);
      }
    }
  }
};

// Everything a run produces that must be reproducible.
struct Outcome {
  std::vector<double> cameras, points;
  std::vector<double> iteration_costs;
  double final_cost = 0.0;
  ceres::TerminationType termination = ceres::FAILURE;
  std::string message;
};

Options BundleOptions(Method method, int num_threads,
                      ceres::LinearSolverType solver = ceres::SPARSE_SCHUR) {
  Options options;
  options.method = method;
  options.max_num_iterations = 25;
  options.final_irls_iterations = 5;
  options.solver_options.linear_solver_type = solver;
  options.solver_options.num_threads = num_threads;
  return options;
}

Outcome SolveBundle(Options options, bool points_first = false) {
  SmallBundle b(points_first);
  // An explicit ordering: without one Ceres orders the parameter blocks of
  // each group by their addresses (a std::set of pointers), so the rounding
  // would depend on where the problem happens to be allocated.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < SmallBundle::kPoints; ++j) {
    ordering->AddElementToGroup(&b.points[3 * j], 0);
  }
  for (int i = 0; i < SmallBundle::kCameras; ++i) {
    ordering->AddElementToGroup(&b.cameras[6 * i], 1);
  }
  options.solver_options.linear_solver_ordering = ordering;
  Summary summary;
  Solve(options, &b.problem, &summary);
  Outcome o;
  o.cameras.assign(b.cameras, b.cameras + 6 * SmallBundle::kCameras);
  o.points.assign(b.points, b.points + 3 * SmallBundle::kPoints);
  for (const IterationRecord& r : summary.iterations) o.iteration_costs.push_back(r.cost);
  o.final_cost = summary.final_cost;
  o.termination = summary.termination_type;
  o.message = summary.message;
  return o;
}

// Bit-for-bit equality (EXPECT_EQ on doubles is exact, but names the value).
void ExpectIdentical(const Outcome& a, const Outcome& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.termination, b.termination);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  ASSERT_EQ(a.points.size(), b.points.size());
  EXPECT_EQ(std::memcmp(a.cameras.data(), b.cameras.data(),
                        a.cameras.size() * sizeof(double)),
            0);
  EXPECT_EQ(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(double)),
            0);
  for (size_t k = 0; k < a.cameras.size(); ++k) {
    ASSERT_EQ(Bits(a.cameras[k]), Bits(b.cameras[k])) << "camera value " << k;
  }
  for (size_t k = 0; k < a.points.size(); ++k) {
    ASSERT_EQ(Bits(a.points[k]), Bits(b.points[k])) << "point value " << k;
  }
  EXPECT_EQ(a.iteration_costs, b.iteration_costs);
  EXPECT_EQ(Bits(a.final_cost), Bits(b.final_cost));
}

void ExpectARealRun(const Outcome& o) {
  EXPECT_TRUE(o.termination == ceres::CONVERGENCE || o.termination == ceres::NO_CONVERGENCE)
      << o.message;
  ASSERT_GE(o.iteration_costs.size(), 3u);
  // The gross outliers are 1/7 of the observations: the optimum is about
  // half the starting cost.
  EXPECT_LT(o.final_cost, 0.6 * o.iteration_costs.front());
}

// With one thread every linear solver is deterministic; SPARSE_SCHUR is what
// bundle adjustment uses.
TEST(Repeatability, SameStartSameBitsWithOneThread) {
  for (Method method : {Method::kAsker, Method::kIrls}) {
    const Outcome first = SolveBundle(BundleOptions(method, 1));
    const Outcome second = SolveBundle(BundleOptions(method, 1));
    ExpectARealRun(first);
    ExpectIdentical(first, second, std::string(MethodToString(method)) + ", 1 thread");
    EXPECT_EQ(first.final_cost, second.final_cost);
  }
}

// With two threads ceres_asker's own parallel loops (OpenMP, static
// schedule, per-block results) and these Ceres solvers are deterministic.
// Not so Ceres' DENSE_SCHUR and SPARSE_SCHUR with num_threads > 1: their
// Schur eliminator adds the chunks' contributions to the reduced camera
// matrix under a lock, in whatever order the threads get there, and the
// last bits differ from run to run, for plain ceres::Solve as well
// (Method::kCeres). They are left out here for that reason.
TEST(Repeatability, SameStartSameBitsWithTwoThreads) {
  for (ceres::LinearSolverType solver : {ceres::SPARSE_NORMAL_CHOLESKY, ceres::ITERATIVE_SCHUR}) {
    for (Method method : {Method::kAsker, Method::kIrls}) {
      const std::string what = std::string(MethodToString(method)) + ", 2 threads, " +
                               ceres::LinearSolverTypeToString(solver);
      const Outcome first = SolveBundle(BundleOptions(method, 2, solver));
      const Outcome second = SolveBundle(BundleOptions(method, 2, solver));
      SCOPED_TRACE(what);
      ExpectARealRun(first);
      ExpectIdentical(first, second, what);
      EXPECT_EQ(first.final_cost, second.final_cost);
    }
  }
}

// One SolveBundle per element, each on its own thread, all started together
// so that the solves really overlap.
std::vector<Outcome> SolveBundlesConcurrently(const std::vector<Options>& options) {
  const int n = static_cast<int>(options.size());
  std::vector<Outcome> outcomes(n);
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < n; ++t) {
    threads.emplace_back([&, t] {
      ready.fetch_add(1);
      while (ready.load() < n) std::this_thread::yield();
      outcomes[t] = SolveBundle(options[t]);
    });
  }
  for (std::thread& thread : threads) thread.join();
  return outcomes;
}

TEST(Concurrency, FourThreadsGiveTheSequentialResultBitForBit) {
  const Options options = BundleOptions(Method::kAsker, 1);
  const Outcome sequential = SolveBundle(options);
  ExpectARealRun(sequential);
  ASSERT_FALSE(sequential.iteration_costs.empty());

  constexpr int kThreads = 4;
  const std::vector<Outcome> outcomes =
      SolveBundlesConcurrently(std::vector<Options>(kThreads, options));
  ASSERT_EQ(outcomes.size(), static_cast<size_t>(kThreads));
  for (int t = 0; t < kThreads; ++t) {
    ExpectIdentical(sequential, outcomes[t], "thread " + std::to_string(t));
  }
}

// Five different methods side by side.
TEST(Concurrency, FiveThreadsWithDifferentMethodsGiveTheirSequentialResults) {
  const Method methods[] = {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo,
                            Method::kCeres};
  std::vector<Outcome> sequential;
  for (Method method : methods) {
    sequential.push_back(SolveBundle(BundleOptions(method, 1)));
    ExpectARealRun(sequential.back());
    ASSERT_FALSE(sequential.back().iteration_costs.empty());
  }
  const int n = static_cast<int>(sequential.size());
  std::vector<Options> options;
  for (Method method : methods) options.push_back(BundleOptions(method, 1));
  const std::vector<Outcome> outcomes = SolveBundlesConcurrently(options);
  ASSERT_EQ(outcomes.size(), static_cast<size_t>(n));
  for (int t = 0; t < n; ++t) {
    ExpectIdentical(sequential[t], outcomes[t], MethodToString(methods[t]));
  }
}

// The problem's parameter blocks in the other order in memory: Ceres'
// GetParameterBlocks lists them by address, and ceres_asker used to number
// its tangent space in that order, so LM-MOO's gradient norms (sums over the
// tangent space) rounded differently with where the arrays were allocated —
// 1e-11 differences in the result that came and went with the heap's state.
// Every method must give the same bits for both layouts.
TEST(Repeatability, SameBitsWhateverTheParameterAddresses) {
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo}) {
    const Outcome cameras_first = SolveBundle(BundleOptions(method, 1), false);
    const Outcome points_first = SolveBundle(BundleOptions(method, 1), true);
    ExpectARealRun(cameras_first);
    ExpectIdentical(cameras_first, points_first, MethodToString(method));
    ASSERT_FALSE(points_first.iteration_costs.empty());
    EXPECT_EQ(Bits(cameras_first.final_cost), Bits(points_first.final_cost))
        << MethodToString(method);
  }
}

// Was disabled until the cause above was found: busy threads change the
// heap's state, hence where the problem's arrays are.
TEST(Concurrency, LmMooDoesNotDependOnThreadTiming) {
  const Options options = BundleOptions(Method::kLmMoo, 1);
  const Outcome quiet = SolveBundle(options);
  ExpectARealRun(quiet);
  std::atomic<bool> stop{false};
  std::vector<std::thread> burners;
  for (int t = 0; t < 3; ++t) {
    burners.emplace_back([&stop] {
      volatile double x = 0.0;
      while (!stop.load(std::memory_order_relaxed)) x = x + 1.0;
    });
  }
  std::vector<Outcome> busy;
  for (int round = 0; round < 8; ++round) busy.push_back(SolveBundle(options));
  ASSERT_EQ(busy.size(), 8u);
  stop = true;
  for (std::thread& t : burners) t.join();
  for (size_t round = 0; round < busy.size(); ++round) {
    ExpectIdentical(quiet, busy[round], "busy round " + std::to_string(round));
  }
}

}  // namespace
}  // namespace ceres_asker
