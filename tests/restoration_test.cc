#include "ceres_asker/internal/restoration.h"

#include <cmath>
#include <limits>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "gtest/gtest.h"
#include "tests/mean_up_to.h"

namespace ceres_asker {
namespace internal {
namespace {

using testing_util::MeanUpTo;

// Two robust blocks over a 2-d θ and one plain block, written out by hand.
struct HandCase {
  SmoothTruncatedLoss loss{1.0};
  RestorationInput input;
  HandCase() {
    input.losses = {&loss, &loss};
    input.squared_norms = {0.5, 4.0};
    input.scales = {2.0, 1.0};
    // J_1ᵀr_1 = (1, −2) on θ = (θ0, θ1); J_2ᵀr_2 = (3) on θ1 only.
    input.gradient_rows = {0, 2, 3};
    input.gradient_cols = {0, 1, 1};
    input.gradient_values = {1.0, -2.0, 3.0};
    input.plain_gradient = {0.25, 0.0};
    input.plain_cost = 0.1;
  }
};

// The rule of eq. 15 evaluated independently: f, h and the angle between
// ∇f and ∇h = (0, 2s') at s' = (1 − γ)s.
void Evaluate(const HandCase& c, double gamma, double* f, double* h,
              double* angle) {
  const double s1 = (1 - gamma) * 2.0, s2 = (1 - gamma) * 1.0;
  const double sig1 = 1 + s1 * s1, sig2 = 1 + s2 * s2;
  double rho1[3], rho2[3];
  c.loss.Evaluate(0.5 / (sig1 * sig1), rho1);
  c.loss.Evaluate(4.0 / (sig2 * sig2), rho2);
  *f = 0.1 + 0.5 * rho1[0] + 0.5 * rho2[0];
  *h = s1 * s1 + s2 * s2;
  const double w1 = std::max(0.0, rho1[1]) / (sig1 * sig1);
  const double w2 = std::max(0.0, rho2[1]) / (sig2 * sig2);
  const double gt0 = 0.25 + w1 * 1.0;
  const double gt1 = w1 * -2.0 + w2 * 3.0;
  const double gs1 = -2 * s1 * w1 * 0.5 / sig1;
  const double gs2 = -2 * s2 * w2 * 4.0 / sig2;
  const double norm_f = std::sqrt(gt0 * gt0 + gt1 * gt1 + gs1 * gs1 + gs2 * gs2);
  const double norm_h = 2 * std::sqrt(s1 * s1 + s2 * s2);
  *angle = std::acos((gs1 * 2 * s1 + gs2 * 2 * s2) / (norm_f * norm_h));
}

TEST(Restoration, ChoosesTheAcceptableGammaWithTheSmallestAngle) {
  HandCase c;
  double f0, h0;
  ScaledObjective(c.input, c.input.scales, &f0, &h0);
  // Forbid everything with h above 80 % of the current h, so that only
  // γ > 1 − √0.8 ≈ 0.106 is acceptable and the choice is not trivial.
  Filter filter(0.0);
  filter.AddTemporary(-1e9, 0.8 * h0);
  double best_gamma = 0, best_angle = 1e9;
  for (int g = 0; g < 21; ++g) {
    const double gamma = -0.5 + 0.05 * g;
    double f, h, angle;
    Evaluate(c, gamma, &f, &h, &angle);
    if (h >= 0.8 * h0) continue;
    if (angle < best_angle) {
      best_angle = angle;
      best_gamma = gamma;
    }
  }
  std::vector<double> new_scales, gradient;
  const RestorationResult r =
      ComputeRestorationStep(c.input, filter, 21, 0.5, &new_scales, &gradient);
  ASSERT_TRUE(r.found_acceptable);
  EXPECT_NEAR(r.gamma, best_gamma, 1e-12);
  EXPECT_NEAR(r.angle, best_angle, 1e-12);
  EXPECT_GT(r.gamma, 0.1);
  ASSERT_EQ(new_scales.size(), 2u);
  EXPECT_NEAR(new_scales[0], (1 - best_gamma) * 2.0, 1e-15);
  EXPECT_NEAR(new_scales[1], (1 - best_gamma) * 1.0, 1e-15);
  double f, h, angle;
  Evaluate(c, best_gamma, &f, &h, &angle);
  EXPECT_NEAR(r.f, f, 1e-14);
  EXPECT_NEAR(r.h, h, 1e-14);
}

// The same J_kᵀ r_k behind the solver's interface instead of the CSR rows.
class HandGradients final : public WeightedRobustGradients {
 public:
  void SetWeight(int k, double weight) override { weights_[k] = weight; }
  void AddTo(double* gradient) const override {
    gradient[0] += weights_[0] * 1.0;
    gradient[1] += weights_[0] * -2.0 + weights_[1] * 3.0;
  }

 private:
  double weights_[2] = {0.0, 0.0};
};

TEST(Restoration, GradientsBehindTheInterfaceGiveTheSameStep) {
  HandCase sparse;
  HandCase direct;
  HandGradients gradients;
  direct.input.gradients = &gradients;
  direct.input.gradient_rows.clear();
  direct.input.gradient_cols.clear();
  direct.input.gradient_values.clear();
  double f0, h0;
  ScaledObjective(sparse.input, sparse.input.scales, &f0, &h0);
  for (const double bound : {0.8, 0.95, 1.2}) {
    Filter filter(0.0);
    filter.AddTemporary(-1e9, bound * h0);
    std::vector<double> s1, s2, g1, g2;
    const RestorationResult a = ComputeRestorationStep(sparse.input, filter, 21, 0.5, &s1, &g1);
    const RestorationResult b = ComputeRestorationStep(direct.input, filter, 21, 0.5, &s2, &g2);
    EXPECT_EQ(a.found_acceptable, b.found_acceptable) << bound;
    EXPECT_EQ(a.gamma, b.gamma) << bound;
    EXPECT_NEAR(a.angle, b.angle, 1e-15) << bound;
    EXPECT_EQ(a.f, b.f) << bound;
    EXPECT_EQ(s1, s2) << bound;
  }
}

TEST(Restoration, HalvesTheScalesWhenNoGridPointIsAcceptable) {
  HandCase c;
  Filter filter(0.0);
  filter.AddTemporary(-1e9, 0.0);  // dominates every point
  std::vector<double> new_scales, gradient;
  const RestorationResult r =
      ComputeRestorationStep(c.input, filter, 21, 0.5, &new_scales, &gradient);
  EXPECT_FALSE(r.found_acceptable);
  EXPECT_EQ(r.gamma, 0.5);
  EXPECT_EQ(new_scales[0], 1.0);
  EXPECT_EQ(new_scales[1], 0.5);
  double f, h;
  ScaledObjective(c.input, new_scales, &f, &h);
  EXPECT_EQ(r.f, f);
  EXPECT_EQ(r.h, h);
}

class RecordTheta : public IterationCallback {
 public:
  explicit RecordTheta(const double* x) : x_(x) {}
  ceres::CallbackReturnType operator()(const IterationRecord& r) override {
    kinds.push_back(r.step_kind);
    values.push_back(*x_);
    scales_h.push_back(r.h);
    return ceres::SOLVER_CONTINUE;
  }
  std::vector<StepKind> kinds;
  std::vector<double> values;
  std::vector<double> scales_h;
 private:
  const double* x_;
};

// In a full run, a restoration never moves θ. Trial points beyond x = 1.5
// cannot be evaluated (MeanUpTo returns false there), while the data pull
// x towards 3: every such trial is refused and a restoration follows.
TEST(Restoration, LeavesThetaUnchangedInAFullRun) {
  for (ScaleHandling handling :
       {ScaleHandling::kEliminated, ScaleHandling::kExplicitBlocks}) {
    SmoothTruncatedLoss loss(1.0);
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    double x = 0.0;
    for (int i = 0; i < 20; ++i) {
      problem.AddResidualBlock(new MeanUpTo(3.0 + 0.01 * i), &loss, &x);
    }
    Options options;
    options.scale_handling = handling;
    options.solver_options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 40;
    RecordTheta record(&x);
    options.callbacks.push_back(&record);
    Summary summary;
    Solve(options, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    ASSERT_GT(summary.num_restoration_steps, 0);
    int seen = 0;
    for (size_t k = 1; k < record.kinds.size(); ++k) {
      if (record.kinds[k] != StepKind::kRestoration) continue;
      EXPECT_EQ(record.values[k], record.values[k - 1]) << "iteration " << k;
      // A restoration with γ > 0 lowers h (s' = (1 − γ) s).
      if (summary.iterations[k].gamma > 0) {
        EXPECT_LT(record.scales_h[k], record.scales_h[k - 1]);
      }
      ++seen;
    }
    EXPECT_EQ(seen, summary.num_restoration_steps);
    EXPECT_LE(x, 1.5);
  }
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
