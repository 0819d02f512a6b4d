// M-HQ, the paper's fifth method (Zach, "Robust bundle adjustment
// revisited", ECCV 2014): Levenberg–Marquardt on the multiplicatively lifted
// cost
//
//   F(θ, w) = Σ_plain ½‖r_i‖² + Σ_robust ½ (w_i² ‖r_i‖² + κ_i(w_i)²),
//
// jointly over the parameters θ and one weight w_i per robust block
// (half_quadratic.h). w_i touches only block i, so it is eliminated block by
// block exactly as ASKER's scales are (asker-method.md §4): with the lifted
// residual e_i = w_i r_i, ∂e_i/∂w_i = b_i = r_i, the prior residual κ_i with
// slope γ_i = κ_i′(w_i) and d_i = ‖r_i‖² + γ_i² + λ, the θ-system is the
// ordinary model of step_solver.h with α = w, β = 1 − √(c/d), c = γ² + λ,
// ε = α(1 − β) − γ κ / √(c d), and Δw_i = −(w_i(‖r_i‖² + r_iᵀJ_iδ) + γ_i κ_i)/d_i.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "ceres/loss_function.h"
#include "ceres_asker/internal/half_quadratic.h"
#include "ceres_asker/internal/minimizer.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "ceres_asker/vectorized_loss_function.h"

namespace ceres_asker {
namespace internal {
namespace {

class MhqMinimizer final : public Minimizer, public BlockModeler {
 public:
  MhqMinimizer(const Options& options, ceres::Problem* problem,
               Summary* summary)
      : Minimizer(options, problem, summary),
        weights_(data_.num_robust(), 0.0),
        trial_weights_(data_.num_robust(), 0.0),
        liftings_(data_.num_robust()),
        trial_liftings_(data_.num_robust()) {
    step_solver_.SetModeler(this);
    // Runs of consecutive robust blocks sharing a vectorized loss (not the
    // closed-form truncated kernel): their liftings are searched together.
    for (int k = 0; k < data_.num_robust(); ++k) {
      const ceres::LossFunction* loss = &Loss(k);
      const auto* vectorized = dynamic_cast<const VectorizedLossFunction*>(loss);
      if (vectorized == nullptr || dynamic_cast<const SmoothTruncatedLoss*>(loss) != nullptr) {
        continue;
      }
      if (!runs_.empty() && runs_.back().end == k && runs_.back().loss == vectorized) {
        ++runs_.back().end;
      } else {
        runs_.push_back({k, k + 1, vectorized});
      }
    }
  }

  BlockModel Model(int i, double r2) const override {
    const ResidualBlock& b = data_.residual_blocks()[i];
    if (b.robust_index < 0) return BlockModel{1.0, 0.0, 1.0};
    const double w = weights_[b.robust_index];
    const Lifting& l = liftings_[b.robust_index];
    const double c = l.dkappa_dw * l.dkappa_dw + lambda_;
    const double d = r2 + c;
    const double beta = 1.0 - std::sqrt(c / d);
    const double epsilon =
        w * (1.0 - beta) - l.dkappa_dw * l.kappa / std::sqrt(c * d);
    return BlockModel{w, beta, epsilon};
  }

 private:
  const ceres::LossFunction& Loss(int k) const {
    return *data_.residual_blocks()[data_.robust_blocks()[k]].loss_function;
  }

  // The lifted cost F for the given residual norms and weights.
  double LiftedCost(const std::vector<double>& squared_norms,
                    const std::vector<double>& weights) {
    Lift(weights, &trial_liftings_);
    double cost = 0.0;
    for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
      const int k = data_.residual_blocks()[i].robust_index;
      if (k < 0) {
        cost += 0.5 * squared_norms[i];
        continue;
      }
      const double kappa = trial_liftings_[k].kappa;
      cost += 0.5 * (weights[k] * weights[k] * squared_norms[i] + kappa * kappa);
    }
    return cost;
  }

  // LiftLoss of every robust block at the weights: block by block, and the
  // runs of a vectorized loss together (LiftLosses, the same values).
  void Lift(const std::vector<double>& weights, std::vector<Lifting>* out) {
    size_t run = 0;
    for (int k = 0; k < data_.num_robust(); ++k) {
      if (run < runs_.size() && runs_[run].begin == k) {
        const LossRun& r = runs_[run++];
        LiftLosses(*r.loss, r.end - r.begin, &weights[r.begin], &(*out)[r.begin],
                   &lifting_scratch_);
        k = r.end - 1;
        continue;
      }
      (*out)[k] = LiftLoss(Loss(k), weights[k]);
    }
  }

  void SetModel(double lambda) {
    lambda_ = lambda;
    if (step_solver_.fused()) return;  // the linearisation calls Model()
    std::vector<BlockModel>& models = step_solver_.models();
    for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
      models[i] = Model(static_cast<int>(i), data_.squared_norm(i));
    }
  }

  void BackSubstituteWeights(double lambda) {
    const int n = data_.num_robust();
    ParallelFor(data_.pool(), n, [&](int, int k) {
      const int i = data_.robust_blocks()[k];
      const double w = weights_[k];
      const Lifting& l = liftings_[k];
      const double r2 = data_.squared_norm(i);
      const double d = r2 + l.dkappa_dw * l.dkappa_dw + lambda;
      const double bt_u = w * (r2 + step_solver_.ResidualDotJacobianDelta(i));
      trial_weights_[k] = w - (bt_u + l.dkappa_dw * l.kappa) / d;
    });
  }

  void Minimize() override {
    // Every residual starts as an inlier, w = 1, as the lifted methods are
    // started (not at the minimising w = √ρ′(‖r‖²), where a residual beyond
    // a redescending kernel's threshold has w = 0 and ∂F/∂w = 0 and could
    // never come back). Measured, 100 iterations: Ladybug-49 2072.5
    // (82.13 % inliers at 0.577 τ) and Trafalgar-21 3472.9 (68.70 %), the
    // paper's Table 1 has 82.3 % and 69.0 %; started at the minimiser the
    // same runs end at 2284.6 and 5149.5, worse than IRLS.
    std::fill(weights_.begin(), weights_.end(), 1.0);
    double lambda = options_.irls_initial_lambda;
    double lifted = LiftedCost(data_.squared_norms(), weights_);
    liftings_ = trial_liftings_;  // LiftedCost lifted weights_

    IterationRecord record0;
    record0.cost = current_cost_;
    record0.f = lifted;
    record0.lambda = lambda;
    if (!EndIteration(&record0)) return;

    for (int t = 1; t <= options_.max_num_iterations; ++t) {
      IterationRecord record;
      record.iteration = t;
      if (!ComputeStepRaisingLambda(
              &lambda, 10.0, [&](double l) { SetModel(l); }, &record)) {
        return;
      }
      record.lambda = lambda;
      BackSubstituteWeights(lambda);
      bool accepted = EvaluateTrial();
      double trial = 0.0;
      if (accepted) {
        trial = LiftedCost(data_.trial_squared_norms(), trial_weights_);
        accepted = trial < lifted;
      }
      if (accepted && !LinearizeTrial()) {
        if (terminated_) return;
        accepted = false;
      }
      const double decrease = lifted - trial;
      NoteTrialOutcome(accepted);
      FinishLmStep(accepted, &lambda, &record);
      if (accepted) {
        weights_.swap(trial_weights_);
        // LiftedCost lifted the trial weights: those are the new liftings.
        liftings_.swap(trial_liftings_);
        lifted = trial;
      }
      record.cost = current_cost_;
      record.f = lifted;
      if (!EndIteration(&record)) return;
      if (accepted && decrease <= options_.function_tolerance * std::abs(lifted)) {
        std::ostringstream m;
        m << "Function tolerance reached. |lifted cost change|/cost: "
          << decrease / std::abs(lifted) << " <= "
          << options_.function_tolerance << ".";
        SetTermination(ceres::CONVERGENCE, m.str());
        return;
      }
      if (!accepted && lambda > kMaxLambda) {
        std::ostringstream m;
        m << "No step decreases the lifted cost any more: lambda = " << lambda
          << " > " << kMaxLambda << ".";
        SetTermination(ceres::CONVERGENCE, m.str());
        return;
      }
    }
  }

  // Past this damping a step is a rounding error: the method has converged.
  static constexpr double kMaxLambda = 1e16;

  double lambda_ = 0.0;  // the damping of the model being solved
  std::vector<double> weights_;
  std::vector<double> trial_weights_;
  std::vector<Lifting> liftings_;  // κ and κ′ at weights_
  std::vector<Lifting> trial_liftings_;  // LiftedCost's
  // Robust blocks [begin, end) share the vectorized `loss`.
  struct LossRun {
    int begin;
    int end;
    const VectorizedLossFunction* loss;
  };
  std::vector<LossRun> runs_;
  LiftingScratch lifting_scratch_;
};

}  // namespace

void RunMhq(const Options& options, ceres::Problem* problem,
            Summary* summary) {
  MhqMinimizer minimizer(options, problem, summary);
  minimizer.Run();
}

}  // namespace internal
}  // namespace ceres_asker
