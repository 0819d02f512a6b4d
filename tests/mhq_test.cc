// M-HQ: the half-quadratic lifting of each loss, and the method's step
// against the joint damped Gauss–Newton step computed densely by hand.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "Eigen/Dense"
#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "ceres_asker/internal/half_quadratic.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// min over w of ½(w² s + κ(w)²), by a fine grid then golden-section search.
double LiftedMinimum(const ceres::LossFunction& loss, double s, double* argmin) {
  auto value = [&](double w) {
    const double k = LiftLoss(loss, w).kappa;
    return 0.5 * (w * w * s + k * k);
  };
  double best_w = 0.0, best = value(0.0);
  for (int k = 1; k <= 2000; ++k) {
    const double w = k / 1000.0;  // [0, 2]
    const double v = value(w);
    if (v < best) {
      best = v;
      best_w = w;
    }
  }
  double lo = std::max(0.0, best_w - 1e-3), hi = best_w + 1e-3;
  for (int k = 0; k < 100; ++k) {
    const double a = lo + 0.382 * (hi - lo), b = lo + 0.618 * (hi - lo);
    (value(a) < value(b) ? hi : lo) = value(a) < value(b) ? b : a;
  }
  *argmin = 0.5 * (lo + hi);
  return std::min(best, value(*argmin));
}

TEST(HalfQuadratic, LiftingReproducesEachLoss) {
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  losses.emplace_back(new SmoothTruncatedLoss(1.5));
  losses.emplace_back(new ceres::CauchyLoss(0.7));
  losses.emplace_back(new ceres::HuberLoss(1.0));
  losses.emplace_back(new ceres::ArctanLoss(2.0));
  losses.emplace_back(new ceres::SoftLOneLoss(1.0));
  for (size_t l = 0; l < losses.size(); ++l) {
    for (double s : {0.01, 0.3, 1.0, 2.0, 5.0, 30.0}) {
      SCOPED_TRACE(testing::Message() << "loss " << l << ", s = " << s);
      double rho[3];
      losses[l]->Evaluate(s, rho);
      double w = 0.0;
      const double lifted = LiftedMinimum(*losses[l], s, &w);
      EXPECT_NEAR(lifted, 0.5 * rho[0], 1e-7 * std::max(1.0, rho[0]));
      EXPECT_NEAR(w * w, std::max(0.0, rho[1]), 2e-3);
    }
  }
}

// A vectorized loss that evaluates an ordinary one argument by argument.
class Vectorized final : public VectorizedLossFunction {
 public:
  explicit Vectorized(const ceres::LossFunction* inner) : inner_(inner) {}
  void EvaluateMany(int count, const double* s, double* rho) const override {
    ++calls;
    for (int k = 0; k < count; ++k) inner_->Evaluate(s[k], rho + 3 * k);
  }
  mutable int calls = 0;

 private:
  const ceres::LossFunction* inner_;
};

// An ordinary loss that counts its calls.
class Counting final : public ceres::LossFunction {
 public:
  explicit Counting(const ceres::LossFunction* inner) : inner_(inner) {}
  void Evaluate(double s, double rho[3]) const override {
    ++calls;
    inner_->Evaluate(s, rho);
  }
  mutable int calls = 0;

 private:
  const ceres::LossFunction* inner_;
};

// The searches advanced together give each block LiftLoss's lifting to the
// bit, in every branch: w² ≥ ρ′(0) (with ρ″(0) < 0 and = 0), short and long
// brackets, w = 0; and the loss is called once per round, not per block.
TEST(HalfQuadratic, LiftingsTogetherAreEachBlocksOwn) {
  const ceres::CauchyLoss cauchy(0.7);
  const ceres::SoftLOneLoss soft_l1(1.3);
  const ceres::HuberLoss huber(0.5);
  const ceres::ArctanLoss arctan(2.0);
  const ceres::TukeyLoss tukey(1.5);
  std::vector<double> w = {0.0, 1e-9, 1e-4, 0.01, 0.2, 0.5, 0.77, 0.999999, 1.0, 1.2, 3.0};
  for (int k = 0; k < 200; ++k) w.push_back(0.005 * k);
  for (const ceres::LossFunction* inner :
       std::vector<const ceres::LossFunction*>{&cauchy, &soft_l1, &huber, &arctan, &tukey}) {
    Vectorized loss(inner);
    std::vector<Lifting> together(w.size());
    LiftingScratch scratch;
    LiftLosses(loss, static_cast<int>(w.size()), w.data(), together.data(), &scratch);
    for (size_t k = 0; k < w.size(); ++k) {
      const Lifting own = LiftLoss(*inner, w[k]);
      EXPECT_EQ(std::memcmp(&own.kappa, &together[k].kappa, sizeof(double)), 0)
          << w[k] << ": " << own.kappa << " vs " << together[k].kappa;
      EXPECT_EQ(std::memcmp(&own.dkappa_dw, &together[k].dkappa_dw, sizeof(double)), 0)
          << w[k] << ": " << own.dkappa_dw << " vs " << together[k].dkappa_dw;
    }
    // One call per round: as many as the longest of the blocks' own
    // searches evaluates (its ρ(0) included), not their sum.
    Counting counting(inner);
    int longest = 0, sum = 0;
    for (double wk : w) {
      counting.calls = 0;
      LiftLoss(counting, wk);
      longest = std::max(longest, counting.calls);
      sum += counting.calls;
    }
    EXPECT_EQ(loss.calls, longest);
    EXPECT_GT(sum, 20 * longest);
    // Reused scratch: the same again.
    loss.calls = 0;
    std::vector<Lifting> again(w.size());
    LiftLosses(loss, static_cast<int>(w.size()), w.data(), again.data(), &scratch);
    for (size_t k = 0; k < w.size(); ++k) EXPECT_EQ(again[k].kappa, together[k].kappa);
    EXPECT_EQ(loss.calls, longest);
  }
}

TEST(HalfQuadratic, SlopeMatchesFiniteDifferences) {
  SmoothTruncatedLoss truncated(1.0);
  ceres::CauchyLoss cauchy(1.0);
  for (const ceres::LossFunction* loss :
       {static_cast<const ceres::LossFunction*>(&truncated),
        static_cast<const ceres::LossFunction*>(&cauchy)}) {
    for (double w : {0.2, 0.5, 0.8, 0.95}) {
      const double h = 1e-6;
      const double fd =
          (LiftLoss(*loss, w + h).kappa - LiftLoss(*loss, w - h).kappa) /
          (2 * h);
      EXPECT_NEAR(LiftLoss(*loss, w).dkappa_dw, fd, 1e-5 * std::max(1.0, std::abs(fd)))
          << "w = " << w;
    }
  }
}

// The closed form of the smooth truncated kernel and the numeric path (the
// same loss behind a wrapper, which hides its type) agree, past w = 1 too.
TEST(HalfQuadratic, ClosedFormEqualsNumericForTheTruncatedKernel) {
  SmoothTruncatedLoss truncated(2.0);
  ceres::LossFunctionWrapper wrapped(new SmoothTruncatedLoss(2.0),
                                     ceres::TAKE_OWNERSHIP);
  for (double w : {0.0, 0.1, 0.4, 0.7, 0.99, 1.0, 1.2}) {
    EXPECT_NEAR(LiftLoss(truncated, w).kappa, LiftLoss(wrapped, w).kappa, 1e-7)
        << "w = " << w;
    EXPECT_NEAR(LiftLoss(truncated, w).dkappa_dw,
                LiftLoss(wrapped, w).dkappa_dw, 1e-5)
        << "w = " << w;
  }
}

// ---- The method ----------------------------------------------------------

struct LineResidual {
  LineResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* p, T* r) const {
    r[0] = y - (p[0] * x + p[1]);
    return true;
  }
  double x, y;
};

struct Captured final : public IterationCallback {
  explicit Captured(const double* p) : p(p) {}
  ceres::CallbackReturnType operator()(const IterationRecord& r) override {
    values.push_back({p[0], p[1]});
    lifted.push_back(r.f);
    kinds.push_back(r.step_kind);
    return ceres::SOLVER_CONTINUE;
  }
  const double* p;
  std::vector<std::array<double, 2>> values;
  std::vector<double> lifted;
  std::vector<StepKind> kinds;
};

const double kX[6] = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
const double kY[6] = {0.1, 1.2, 1.9, 9.0, 4.2, 4.8};  // x = 3 is an outlier
constexpr double kTau = 1.0;
constexpr double kLambda = 1e-3;

// One M-HQ iteration from w = 1 is the damped Gauss–Newton step of the
// lifted least-squares problem over (a, b, w_1..w_4): blocks 0–3 robust,
// 4–5 plain.
TEST(Mhq, FirstStepIsTheJointDampedGaussNewtonStep) {
  double p[2] = {0.5, 0.0};
  const double p0[2] = {p[0], p[1]};
  SmoothTruncatedLoss loss(kTau);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (int i = 0; i < 6; ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(
            new LineResidual(kX[i], kY[i])),
        i < 4 ? &loss : nullptr, p);
  }
  Options options;
  options.method = Method::kMhq;
  options.max_num_iterations = 1;
  options.irls_initial_lambda = kLambda;
  options.relative_damping_floor = 0.0;  // exactly λI, as below
  options.solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  Captured captured(p);
  options.callbacks.push_back(&captured);
  Summary summary;
  Solve(options, &problem, &summary);
  ASSERT_EQ(captured.kinds.size(), 2u);
  ASSERT_EQ(captured.kinds[1], StepKind::kIrls) << summary.FullReport();

  // Dense: unknowns (a, b, w_0..w_3); residuals e_i = w_i r_i (i < 4),
  // κ_i = c (1 − w_i²), r_4, r_5.
  const double c = kTau / std::sqrt(2.0);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(10, 6);
  Eigen::VectorXd F(10);
  for (int i = 0; i < 6; ++i) {
    const double r = kY[i] - (p0[0] * kX[i] + p0[1]);
    const double w = 1.0;
    const double s = i < 4 ? w : 1.0;
    F(i) = s * r;
    J(i, 0) = -s * kX[i];
    J(i, 1) = -s;
    if (i < 4) J(i, 2 + i) = r;
  }
  for (int k = 0; k < 4; ++k) {
    F(6 + k) = c * (1.0 - 1.0);
    J(6 + k, 2 + k) = -2.0 * c * 1.0;
  }
  const Eigen::MatrixXd H =
      J.transpose() * J + kLambda * Eigen::MatrixXd::Identity(6, 6);
  const Eigen::VectorXd step = H.ldlt().solve(-J.transpose() * F);
  EXPECT_NEAR(captured.values[1][0], p0[0] + step(0), 1e-9);
  EXPECT_NEAR(captured.values[1][1], p0[1] + step(1), 1e-9);
  // The lifted cost the method reports after the step is the dense one.
  Eigen::VectorXd w = Eigen::VectorXd::Ones(4) + step.tail(4);
  double lifted = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double r = kY[i] - ((p0[0] + step(0)) * kX[i] + p0[1] + step(1));
    if (i < 4) {
      const double k = c * (1.0 - w(i) * w(i));
      lifted += 0.5 * (w(i) * w(i) * r * r + k * k);
    } else {
      lifted += 0.5 * r * r;
    }
  }
  EXPECT_NEAR(captured.lifted[1], lifted, 1e-9 * lifted);
}

// The lifted cost never increases, and the fit ends on the inliers: the
// outlier's residual beyond τ, the others within it.
TEST(Mhq, DescendsAndRejectsTheOutlier) {
  double p[2] = {0.5, 0.0};
  SmoothTruncatedLoss loss(kTau);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (int i = 0; i < 6; ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(
            new LineResidual(kX[i], kY[i])),
        &loss, p);
  }
  Options options;
  options.method = Method::kMhq;
  options.max_num_iterations = 50;
  options.solver_options.linear_solver_type = ceres::DENSE_QR;
  Captured captured(p);
  options.callbacks.push_back(&captured);
  Summary summary;
  Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  for (size_t k = 1; k < captured.lifted.size(); ++k) {
    EXPECT_LE(captured.lifted[k], captured.lifted[k - 1]) << "iteration " << k;
  }
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  for (int i = 0; i < 6; ++i) {
    const double r = std::abs(kY[i] - (p[0] * kX[i] + p[1]));
    if (i == 3) {
      EXPECT_GT(r, kTau);
    } else {
      EXPECT_LT(r, 0.5 * kTau) << "point " << i;
    }
  }
  EXPECT_EQ(summary.method, Method::kMhq);
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
