// VectorizedLossFunction: the solver evaluates the kernels of a run of blocks
// sharing one in a single call, and the result is the one-by-one result to
// the bit.
#include "ceres_asker/vectorized_loss_function.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "ceres_asker/internal/kernel_batch.h"
#include "gtest/gtest.h"
#include "tests/mean_up_to.h"
#include "tests/line_residual.h"

namespace ceres_asker {
namespace {

using testing_util::MeanUpTo;

// Delegates to a plain loss and counts how it is called.
class CountingVectorizedLoss final : public VectorizedLossFunction {
 public:
  explicit CountingVectorizedLoss(const ceres::LossFunction* inner) : inner_(inner) {}
  void EvaluateMany(int count, const double* s, double* rho) const override {
    ++batches;
    batch_sizes.push_back(count);
    for (int k = 0; k < count; ++k) inner_->Evaluate(s[k], rho + 3 * k);
  }
  void Evaluate(double s, double rho[3]) const override {
    ++singles;
    inner_->Evaluate(s, rho);
  }
  mutable int batches = 0;
  mutable int singles = 0;
  mutable std::vector<int> batch_sizes;

 private:
  const ceres::LossFunction* inner_;
};

using testing_util::LineResidual;

// y = 2x + 1 with 40 % of the points on two other lines (the Python tests'
// line problem): m one-residual blocks on one parameter block.
struct Line {
  double p[2] = {-0.5, 3.0};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  // losses[i % losses.size()] for block i (null: a plain block).
  Line(int m, const std::vector<const ceres::LossFunction*>& losses) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-5.0, 5.0);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (int i = 0; i < m; ++i) {
      const double x = u(rng);
      const double y = i % 5 == 1   ? -x + 4.0 + noise(rng)
                       : i % 5 == 3 ? 0.5 * x - 3.0 + noise(rng)
                                    : 2.0 * x + 1.0 + noise(rng);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(new LineResidual(x, y)),
          const_cast<ceres::LossFunction*>(losses[i % losses.size()]), p);
    }
  }
};

Summary SolveLine(Method method, ceres::LinearSolverType solver, Line* line,
                  int num_threads = 1, double initial_scale = 5.0) {
  Options options;
  options.method = method;
  options.max_num_iterations = 60;
  options.initial_scale = initial_scale;
  options.solver_options.linear_solver_type = solver;
  options.solver_options.num_threads = num_threads;
  Summary summary;
  Solve(options, &line->problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  return summary;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The same iterates to the bit; the final cost too with one thread (with
// several, Ceres' threaded sum and ceres_asker's may differ in the last bits).
void ExpectSameRun(const Summary& a, const Summary& b, const double* xa,
                   const double* xb, int n, const std::string& what,
                   int num_threads = 1) {
  for (int j = 0; j < n; ++j) {
    EXPECT_TRUE(SameBits(xa[j], xb[j])) << what << ": x" << j << " " << xa[j]
                                        << " vs " << xb[j];
  }
  EXPECT_EQ(a.iterations.size(), b.iterations.size()) << what;
  EXPECT_EQ(a.termination_type, b.termination_type) << what;
  EXPECT_EQ(a.num_restoration_steps, b.num_restoration_steps) << what;
  if (num_threads == 1) {
    EXPECT_TRUE(SameBits(a.final_cost, b.final_cost))
        << what << ": " << a.final_cost << " vs " << b.final_cost;
  } else {
    EXPECT_DOUBLE_EQ(a.final_cost, b.final_cost) << what;
  }
  ASSERT_EQ(a.robust_blocks.size(), b.robust_blocks.size()) << what;
  for (size_t k = 0; k < a.robust_blocks.size(); ++k) {
    EXPECT_TRUE(SameBits(a.robust_blocks[k].weight, b.robust_blocks[k].weight))
        << what << " block " << k;
    EXPECT_TRUE(SameBits(a.robust_blocks[k].scale, b.robust_blocks[k].scale))
        << what << " block " << k;
  }
  for (size_t t = 0; t < a.iterations.size() && t < b.iterations.size(); ++t) {
    EXPECT_TRUE(SameBits(a.iterations[t].cost, b.iterations[t].cost))
        << what << " iteration " << t;
    EXPECT_TRUE(SameBits(a.iterations[t].f, b.iterations[t].f)) << what << " " << t;
    EXPECT_TRUE(SameBits(a.iterations[t].h, b.iterations[t].h)) << what << " " << t;
    EXPECT_TRUE(SameBits(a.iterations[t].gamma, b.iterations[t].gamma))
        << what << " " << t;
  }
}

void ExpectSameRun(const Summary& a, const Summary& b, const Line& la,
                   const Line& lb, const std::string& what, int num_threads = 1) {
  ExpectSameRun(a, b, la.p, lb.p, 2, what, num_threads);
}

TEST(VectorizedLossFunction, EveryMethodRunsAsWithTheLossItself) {
  SmoothTruncatedLoss kernel(1.0);
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo}) {
    for (ceres::LinearSolverType solver : {ceres::DENSE_NORMAL_CHOLESKY, ceres::DENSE_QR}) {
      const std::string what = std::string(MethodToString(method)) + " " +
                               ceres::LinearSolverTypeToString(solver);
      CountingVectorizedLoss vectorized(&kernel);
      Line plain(200, {&kernel}), batched(200, {&vectorized});
      const Summary a = SolveLine(method, solver, &plain);
      const Summary b = SolveLine(method, solver, &batched);
      ExpectSameRun(a, b, plain, batched, what);
      EXPECT_GT(vectorized.batches, 0) << what;
      // ASKER finds the line through the inliers (2, 1).
      if (method == Method::kAsker) {
        EXPECT_NEAR(batched.p[0], 2.0, 0.05) << what;
        EXPECT_NEAR(batched.p[1], 1.0, 0.05) << what;
      }
    }
  }
}

// The kernels are batched wherever every block's is evaluated: the calls
// for a single block do not grow with the number of blocks.
// Both step solvers: the native one, and Ceres on the shadow problem
// (DENSE_QR), whose linearisation computes the models block by block.
TEST(VectorizedLossFunction, SingleBlockCallsDoNotGrowWithTheProblem) {
  SmoothTruncatedLoss kernel(1.0);
  for (ceres::LinearSolverType solver : {ceres::DENSE_NORMAL_CHOLESKY, ceres::DENSE_QR})
  for (Method method : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo}) {
    int singles[2], batches[2];
    size_t iterations[2];
    const int sizes[2] = {100, 1000};
    for (int k = 0; k < 2; ++k) {
      CountingVectorizedLoss vectorized(&kernel);
      Line line(sizes[k], {&vectorized});
      const Summary s = SolveLine(method, solver, &line);
      singles[k] = vectorized.singles;
      batches[k] = vectorized.batches;
      iterations[k] = s.iterations.size();
      for (int size : vectorized.batch_sizes) EXPECT_EQ(size, sizes[k]);
    }
    const std::string what = std::string(MethodToString(method)) + " " +
                             ceres::LinearSolverTypeToString(solver);
    EXPECT_GE(batches[0], static_cast<int>(iterations[0]) - 1) << what;
    // (The kernel's convexity probes at the start are per loss, not per block.)
    EXPECT_LE(singles[1], singles[0] + 4 * static_cast<int>(iterations[1])) << what;
    EXPECT_LT(singles[1], sizes[1]) << what;
  }
}

// Two threads: the iterates are the same bits.
TEST(VectorizedLossFunction, TwoThreadsRunAsWithTheLossItself) {
  SmoothTruncatedLoss kernel(1.0);
  for (Method method : {Method::kAsker, Method::kIrls}) {
    CountingVectorizedLoss vectorized(&kernel);
    Line plain(400, {&kernel}), batched(400, {&vectorized});
    const Summary a = SolveLine(method, ceres::DENSE_NORMAL_CHOLESKY, &plain, 2);
    const Summary b = SolveLine(method, ceres::DENSE_NORMAL_CHOLESKY, &batched, 2);
    const std::string what = MethodToString(method);
    // Two threads were used, the kernels were batched (every batch the
    // whole problem), and the run went somewhere.
    EXPECT_EQ(a.num_threads_used, 2) << what;
    EXPECT_EQ(b.num_threads_used, 2) << what;
    EXPECT_GT(vectorized.batches, 0) << what;
    for (int size : vectorized.batch_sizes) EXPECT_EQ(size, 400) << what;
    EXPECT_GT(b.iterations.size(), 2u) << what;
    EXPECT_LT(b.final_cost, b.initial_cost) << what;
    // The same parameters to the bit, and the rest of the run.
    EXPECT_TRUE(SameBits(plain.p[0], batched.p[0]) && SameBits(plain.p[1], batched.p[1]))
        << what;
    ExpectSameRun(a, b, plain, batched, what, 2);
  }
}

// A small s0 (σ0 = 2): the initial weight floor raises most blocks' scales,
// the batched check and the blocks' own searches together.
TEST(VectorizedLossFunction, RaisedInitialScalesAreTheSame) {
  SmoothTruncatedLoss kernel(1.0);
  CountingVectorizedLoss vectorized(&kernel);
  Line plain(200, {&kernel}), batched(200, {&vectorized});
  const Summary a = SolveLine(Method::kAsker, ceres::DENSE_NORMAL_CHOLESKY, &plain, 1, 1.0);
  const Summary b = SolveLine(Method::kAsker, ceres::DENSE_NORMAL_CHOLESKY, &batched, 1, 1.0);
  ASSERT_FALSE(a.iterations.empty());
  EXPECT_GT(a.iterations[0].h, 200 * 1.0 * 1.5) << "no scale was raised";
  ExpectSameRun(a, b, plain, batched, "raised");
}

// MeanUpTo: x ≤ 1.5 only while the data pull x to 3, so every trial past
// 1.5 is refused and a restoration follows.
TEST(VectorizedLossFunction, RestorationsAreTheSame) {
  SmoothTruncatedLoss kernel(1.0);
  for (ScaleHandling handling : {ScaleHandling::kEliminated, ScaleHandling::kExplicitBlocks}) {
    double x[2] = {0.0, 0.0};
    Summary summaries[2];
    for (int k = 0; k < 2; ++k) {
      CountingVectorizedLoss vectorized(&kernel);
      ceres::Problem::Options po;
      po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      for (int i = 0; i < 20; ++i) {
        problem.AddResidualBlock(new MeanUpTo(3.0 + 0.01 * i),
                                 k == 0 ? static_cast<ceres::LossFunction*>(&kernel)
                                        : &vectorized,
                                 &x[k]);
      }
      Options options;
      options.scale_handling = handling;
      options.solver_options.linear_solver_type = ceres::DENSE_QR;
      options.max_num_iterations = 40;
      Solve(options, &problem, &summaries[k]);
      ASSERT_TRUE(summaries[k].IsSolutionUsable()) << summaries[k].message;
      if (k == 1) EXPECT_GT(vectorized.batches, 0);
    }
    ASSERT_GT(summaries[0].num_restoration_steps, 0);
    ExpectSameRun(summaries[0], summaries[1], &x[0], &x[1], 1,
                  handling == ScaleHandling::kEliminated ? "eliminated" : "explicit");
  }
}

// Runs of blocks: consecutive blocks sharing a vectorized loss are one batch;
// plain blocks and other losses between them keep their own evaluations.
// Block i gets losses[i % 5]: the plain blocks (null) are not robust, so the
// robust blocks run first, first, second, second-vectorized, ...
struct MixedRun {
  Summary plain, batched;
  double plain_x[2], batched_x[2];
  std::vector<int> first_batches, second_batches;  // sizes of each call
};
MixedRun RunMixed(Method method, const ceres::LossFunction* first,
                  const ceres::LossFunction* second) {
  CountingVectorizedLoss vectorized(first);
  CountingVectorizedLoss other(second);
  Line plain(150, {first, first, nullptr, second, second});
  Line batched(150, {&vectorized, &vectorized, nullptr, second, &other});
  MixedRun r;
  r.plain = SolveLine(method, ceres::DENSE_NORMAL_CHOLESKY, &plain);
  r.batched = SolveLine(method, ceres::DENSE_NORMAL_CHOLESKY, &batched);
  std::copy(plain.p, plain.p + 2, r.plain_x);
  std::copy(batched.p, batched.p + 2, r.batched_x);
  r.first_batches = vectorized.batch_sizes;
  r.second_batches = other.batch_sizes;
  return r;
}

TEST(VectorizedLossFunction, MixedLossesRunAsWithTheLossesThemselves) {
  SmoothTruncatedLoss kernel(1.0);
  ceres::CauchyLoss cauchy(0.5);
  const MixedRun r = RunMixed(Method::kAsker, &kernel, &cauchy);
  ExpectSameRun(r.plain, r.batched, r.plain_x, r.batched_x, 2, "asker mixed");
  // Every batch is a whole run: two blocks of the first, one of the second.
  ASSERT_FALSE(r.first_batches.empty());
  ASSERT_FALSE(r.second_batches.empty());
  for (int size : r.first_batches) EXPECT_EQ(size, 2);
  for (int size : r.second_batches) EXPECT_EQ(size, 1);
}

// M-HQ lifts every block's loss by a search of ~60 evaluations: a vectorized
// loss's searches advance together, one call per round, with the same
// iterates; mixed with plain blocks and other losses too.
TEST(VectorizedLossFunction, MhqRunsAsWithTheLossItself) {
  ceres::CauchyLoss cauchy(0.5);
  ceres::SoftLOneLoss soft_l1(0.8);
  int calls[2];
  const int sizes[2] = {100, 1000};
  for (int k = 0; k < 2; ++k) {
    CountingVectorizedLoss vectorized(&cauchy);
    Line plain(sizes[k], {&cauchy}), batched(sizes[k], {&vectorized});
    const Summary a = SolveLine(Method::kMhq, ceres::DENSE_NORMAL_CHOLESKY, &plain);
    const Summary b = SolveLine(Method::kMhq, ceres::DENSE_NORMAL_CHOLESKY, &batched);
    ExpectSameRun(a, b, plain, batched, "mhq " + std::to_string(sizes[k]));
    EXPECT_GT(b.iterations.size(), 3u);
    EXPECT_LT(b.final_cost, b.initial_cost);
    calls[k] = vectorized.batches + vectorized.singles;
    // Per iteration one lifting of the trial weights (plus the first), each
    // about 60-150 rounds: far fewer calls than blocks times iterations.
    EXPECT_LT(calls[k], 200 * static_cast<int>(b.iterations.size())) << sizes[k];
  }
  // Ten times the blocks: not ten times the calls.
  EXPECT_LT(calls[1], 2 * calls[0]) << calls[0] << " " << calls[1];
  // Mixed (not the truncated kernel: M-HQ lifts that one in closed form).
  // The lifting's rounds shrink, so a batch is at most a whole run.
  const MixedRun r = RunMixed(Method::kMhq, &cauchy, &soft_l1);
  ExpectSameRun(r.plain, r.batched, r.plain_x, r.batched_x, 2, "mhq mixed");
  ASSERT_FALSE(r.first_batches.empty());
  ASSERT_FALSE(r.second_batches.empty());
  for (int size : r.first_batches) EXPECT_LE(size, 2);
  for (int size : r.second_batches) EXPECT_EQ(size, 1);
}

TEST(KernelBatch, EvaluatesEveryBlockAsItsLossDoes) {
  SmoothTruncatedLoss kernel(1.0);
  ceres::HuberLoss huber(0.3);
  CountingVectorizedLoss vectorized(&kernel);
  const std::vector<const ceres::LossFunction*> losses = {
      &vectorized, &vectorized, &vectorized, &huber, &vectorized, &huber, &huber};
  internal::KernelBatch batch(losses);
  ASSERT_TRUE(batch.vectorized());
  const double* rho = batch.Evaluate([](int k) { return 0.1 + 0.4 * k; });
  for (size_t k = 0; k < losses.size(); ++k) {
    double expected[3];
    (k == 3 || k >= 5 ? static_cast<const ceres::LossFunction&>(huber) : kernel)
        .Evaluate(0.1 + 0.4 * k, expected);
    for (int j = 0; j < 3; ++j) EXPECT_EQ(rho[3 * k + j], expected[j]) << k << " " << j;
  }
  EXPECT_EQ(vectorized.batch_sizes, (std::vector<int>{3, 1}));
  EXPECT_EQ(vectorized.singles, 0);

  // No vectorized loss: nothing to batch.
  internal::KernelBatch none({&huber, &kernel});
  EXPECT_FALSE(none.vectorized());
}

}  // namespace
}  // namespace ceres_asker
