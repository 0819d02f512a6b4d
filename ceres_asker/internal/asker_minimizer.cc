// ASKER's outer loop: paper Alg. 1 with the steps of supplement Alg. 2,
// constants and conventions as pinned down in asker-method.md §2–6.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres_asker/internal/filter.h"
#include "ceres_asker/internal/minimizer.h"
#include "ceres_asker/internal/restoration.h"
#include "ceres_asker/internal/thread_pool.h"
#include "ceres_asker/internal/weight_threshold.h"

namespace ceres_asker {
namespace internal {
namespace {

// b_i / α_i, with b_i = ∂e_i/∂s_i = −(2s/σ) e_i, e_i = α r_i and σ = 1 + s².
double ScaleDerivative(double s) { return -2.0 * s / (1.0 + s * s); }

// Robust block k's kernel argument ‖r‖²/σ², σ = 1 + s_k², as a function of
// k for KernelBatch (Model()'s argument, to the bit).
struct ScaledArgument {
  const ProblemData& data;
  const std::vector<double>& squared_norms;
  const std::vector<double>& scales;
  double operator()(int k) const {
    const double s = scales[k];
    const double sigma = 1.0 + s * s;
    return squared_norms[data.robust_blocks()[k]] / (sigma * sigma);
  }
};

// The restoration's weighted Σ w_k J_kᵀ r_k, straight from the ProblemData's
// linearisation (weights per residual block, zero for the plain ones).
class ProblemDataRobustGradients final : public WeightedRobustGradients {
 public:
  explicit ProblemDataRobustGradients(const ProblemData* data) : data_(data) {}
  void SetWeight(int k, double weight) override {
    weights[data_->robust_blocks()[k]] = weight;
  }
  void AddTo(double* gradient) const override {
    data_->AccumulateGradient(weights, gradient);
  }
  std::vector<double> weights;

 private:
  const ProblemData* data_;
};

class AskerMinimizer final : public Minimizer, public BlockModeler {
 public:
  AskerMinimizer(const Options& options, ceres::Problem* problem,
                 Summary* summary)
      : Minimizer(options, problem, summary),
        filter_(options.filter_margin),
        scales_(data_.num_robust(), options.initial_scale),
        trial_scales_(data_.num_robust(), 0.0) {
    // The h-term of the cooperative step: μ_h (κ s Δs + ½ c_h Δs²).
    // Paper (eq. 25–26): κ = 2μ_h, c_h = 2μ_h(1 + λ_h).
    // Reference (½h):    κ = μ_h,  c_h = μ_h + λ_h.
    kappa_ = options.half_h_in_step ? options.mu_h : 2.0 * options.mu_h;
    const int n = data_.num_robust();
    restoration_.losses.resize(n);
    restoration_.squared_norms.assign(n, 0.0);
    restoration_.scales.assign(n, 0.0);
    for (int k = 0; k < n; ++k) {
      restoration_.losses[k] =
          data_.residual_blocks()[data_.robust_blocks()[k]].loss_function;
    }
    if (data_.kernels().vectorized()) restoration_.kernels = &data_.kernels();
    step_solver_.SetModeler(this);
  }

  // The cooperative step's coefficients of block i (eq. 13 with the IRLS
  // majoriser of eq. 20–24), asker-method.md §4, at the current s, λ, λ_h.
  BlockModel Model(int i, double r2) const override {
    const ResidualBlock& b = data_.residual_blocks()[i];
    const double sqrt_mu_f = std::sqrt(options_.mu_f);
    if (b.robust_index < 0) return BlockModel{sqrt_mu_f, 0.0, sqrt_mu_f};
    const double s = scales_[b.robust_index];
    const double sigma = 1.0 + s * s;
    const double argument = r2 / (sigma * sigma);
    double rho[3];
    if (!model_derivatives_.Find(b.robust_index, argument, &rho[1])) {
      b.loss_function->Evaluate(argument, rho);
    }
    const double omega = std::max(0.0, rho[1]);
    const double alpha = std::sqrt(options_.mu_f * omega) / sigma;
    // Scales held (the graduation's gradual end): IRLS on the scaled kernel.
    if (scales_held_) return BlockModel{alpha, 0.0, alpha};
    const double b_coef = ScaleDerivative(s) * alpha;
    // Explicit scales: the Δs term's coefficient b_i is set apart
    // (SetCooperativeModel).
    if (step_solver_.explicit_scales()) return BlockModel{alpha, 0.0, alpha};
    const double c = model_c_;
    const double d = b_coef * b_coef * r2 + c;
    const double beta = 1.0 - std::sqrt(c / d);
    const double epsilon =
        alpha * ((1.0 - beta) + 2.0 * kappa_ * s * s / (sigma * std::sqrt(c * d)));
    return BlockModel{alpha, beta, epsilon};
  }

  // Vectorized losses: every ρ' that Model() will ask for, in one batch
  // (a pass at the same point and scales evaluates nothing again).
  void PrepareModels() const override {
    if (!data_.kernels().vectorized()) return;
    model_derivatives_.Update(data_.kernels(),
                              ScaledArgument{data_, data_.squared_norms(), scales_});
  }

 private:
  double ScaleCurvature(double lambda_h) const {
    return options_.half_h_in_step ? options_.mu_h + lambda_h
                                   : 2.0 * options_.mu_h * (1.0 + lambda_h);
  }

  // f(θ, s) for the given residual norms and scales, and h(s).
  void Objective(const std::vector<double>& squared_norms,
                 const std::vector<double>& scales, double* f,
                 double* h) const {
    double fsum = 0.0, hsum = 0.0;
    const KernelBatch& kernels = data_.kernels();
    if (kernels.vectorized()) {
      // The loop below, with the kernels evaluated in one batch first.
      const double* rho = kernels.Evaluate(ScaledArgument{data_, squared_norms, scales});
      for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
        const int k = data_.residual_blocks()[i].robust_index;
        if (k < 0) {
          fsum += 0.5 * squared_norms[i];
          continue;
        }
        fsum += 0.5 * rho[3 * k];
        hsum += scales[k] * scales[k];
      }
      *f = fsum;
      *h = hsum;
      return;
    }
    for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
      const ResidualBlock& b = data_.residual_blocks()[i];
      if (b.robust_index < 0) {
        fsum += 0.5 * squared_norms[i];
        continue;
      }
      const double s = scales[b.robust_index];
      const double sigma = 1.0 + s * s;
      double rho[3];
      b.loss_function->Evaluate(squared_norms[i] / (sigma * sigma), rho);
      fsum += 0.5 * rho[0];
      hsum += s * s;
    }
    *f = fsum;
    *h = hsum;
  }

  // Sets the cooperative step's model for λ, λ_h: block by block here, or
  // inside Ceres' linearisation when the step solver is fused.
  void SetCooperativeModel(double lambda, double lambda_h) {
    const double c_h = ScaleCurvature(lambda_h);
    model_c_ = c_h + lambda;
    if (!step_solver_.fused()) {
      PrepareModels();
      std::vector<BlockModel>& models = step_solver_.models();
      for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
        models[i] = Model(static_cast<int>(i), data_.squared_norm(i));
      }
    }
    if (step_solver_.explicit_scales()) {
      const std::vector<BlockModel>& models = step_solver_.models();
      for (int k = 0; k < data_.num_robust(); ++k) {
        const int i = data_.robust_blocks()[k];
        step_solver_.scale_coefficients()[i] =
            scales_held_ ? 0.0 : ScaleDerivative(scales_[k]) * models[i].alpha;
      }
      const double sqrt_q = std::sqrt(c_h);
      for (int k = 0; k < data_.num_robust(); ++k) {
        step_solver_.scale_prior_sqrt_curvature()[k] = sqrt_q;
        step_solver_.scale_prior_offset()[k] = kappa_ * scales_[k] / sqrt_q;
      }
      step_solver_.SetScales(scales_);
    }
  }

  // Δs_i by back-substitution: −(b_iᵀ(e_i + A_i Δθ) + κ s_i) / d_i.
  void BackSubstituteScales(double lambda, double lambda_h) {
    if (scales_held_) {
      trial_scales_ = scales_;
      return;
    }
    if (step_solver_.explicit_scales()) {
      for (int k = 0; k < data_.num_robust(); ++k) {
        trial_scales_[k] = scales_[k] + step_solver_.scale_delta()[k];
      }
      return;
    }
    const double c = ScaleCurvature(lambda_h) + lambda;
    const int n = data_.num_robust();
    ParallelFor(data_.pool(), n, [&](int, int k) {
      const int i = data_.robust_blocks()[k];
      const double alpha = step_solver_.model(i).alpha;
      const double s = scales_[k];
      const double b_coef = ScaleDerivative(s) * alpha;
      const double r2 = data_.squared_norm(i);
      const double r_jd = step_solver_.ResidualDotJacobianDelta(i);
      const double bt_u = b_coef * alpha * (r2 + r_jd);
      const double d = b_coef * b_coef * r2 + c;
      trial_scales_[k] = s - (bt_u + kappa_ * s) / d;
    });
  }

  // λ‖δ‖² / Σ_i ‖α_i J_i δ‖² for the step δ just computed (ambient
  // displacement, Jacobians at the linearisation point): how much of the
  // step's curvature λI supplies against the problem's own Gauss–Newton
  // curvature along δ (the s correction β left out). Above 1 the damping
  // dominates the step. Must be called before the trial is evaluated (a
  // speculative evaluation overwrites the Jacobians).
  double DampingShareOfStep(double lambda) const {
    const double* u = step_solver_.ambient_delta();
    double step2 = 0.0;
    for (const ParameterBlock& p : data_.parameters()) {
      if (p.constant) continue;
      for (int c = 0; c < p.size; ++c) step2 += u[p.state_offset + c] * u[p.state_offset + c];
    }
    // Per-chunk sums added in chunk order: the same bits on every run.
    const int n = static_cast<int>(data_.residual_blocks().size());
    const int threads = data_.pool() == nullptr ? 1 : data_.pool()->num_threads();
    std::vector<double>& chunk_curvature = chunk_curvature_;
    chunk_curvature.resize(static_cast<size_t>(std::max(1, std::min(threads, n))));
    std::fill(chunk_curvature.begin(), chunk_curvature.end(), 0.0);
    ParallelFor(data_.pool(), n, [&](int chunk, int i) {
      const ResidualBlock& b = data_.residual_blocks()[i];
      const double alpha = step_solver_.model(i).alpha;
      if (alpha == 0.0) return;
      double block = 0.0;
      for (int row = 0; row < b.num_residuals; ++row) {
        double jd = 0.0;
        for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
          const double* J = b.jacobian_pointers[k];
          if (J == nullptr) continue;
          const ParameterBlock& p = data_.parameters()[b.parameter_blocks[k]];
          const double* Jr = J + row * p.size;
          const double* v = u + p.state_offset;
          for (int c = 0; c < p.size; ++c) jd += Jr[c] * v[c];
        }
        block += jd * jd;
      }
      chunk_curvature[chunk] += alpha * alpha * block;
    });
    double curvature = 0.0;
    for (double c : chunk_curvature) curvature += c;
    return curvature > 0.0 ? lambda * step2 / curvature
                           : std::numeric_limits<double>::infinity();
  }

  // Fills restoration_ from the linearisation at θ^t.
  void PrepareRestoration() {
    RestorationInput& in = restoration_;
    const int n = data_.num_robust();
    if (in.gradients == nullptr) {  // sized once
      in.gradients = &robust_gradients_;
      robust_gradients_.weights.assign(data_.residual_blocks().size(), 0.0);
      in.plain_gradient.assign(data_.tangent_size(), 0.0);
      plain_weights_.assign(data_.residual_blocks().size(), 0.0);
      for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
        if (data_.residual_blocks()[i].loss_function == nullptr) {
          plain_weights_[i] = 1.0;
        }
      }
    }
    for (int k = 0; k < n; ++k) {
      const int i = data_.robust_blocks()[k];
      in.squared_norms[k] = data_.squared_norm(i);
      in.scales[k] = scales_[k];
    }
    std::fill(in.plain_gradient.begin(), in.plain_gradient.end(), 0.0);
    data_.AccumulateGradient(plain_weights_, in.plain_gradient.data());
    in.plain_cost = 0.0;
    for (size_t i = 0; i < data_.residual_blocks().size(); ++i) {
      if (plain_weights_[i] != 0.0) in.plain_cost += 0.5 * data_.squared_norm(i);
    }
  }

  // One level of the graduation's gradual end (Options::final_scale_halvings):
  // every s_i halved, as by a restoration step with γ = ½, held there for
  // the next θ step, and a fresh filter for the new (f, h).
  void HalveScales(double* f, double* h) {
    for (double& s : scales_) s *= 0.5;
    scales_held_ = true;
    filter_ = Filter(options_.filter_margin);
    Objective(data_.squared_norms(), scales_, f, h);
  }

  // Sets every s_i to 0 for good: the problem is the original one from here
  // on, and the cooperative step is damped IRLS on Ψ (supplement §12).
  // With Options::final_phase_from_best_iterate the s = 0 phase starts
  // from the lowest Ψ seen when that is below the current iterate's: the
  // graduation can end above a Ψ it passed (on a pose graph at 90 %
  // outliers even above the start's), and Levenberg–Marquardt from there
  // stays in that basin. False (with FAILURE set) if the best iterate can
  // no longer be evaluated.
  bool EndGraduation(int iteration, double* f, double* h, double* lambda_h) {
    scales_held_ = false;
    std::fill(scales_.begin(), scales_.end(), 0.0);
    summary_->final_phase_start_iteration = iteration;
    if (options_.final_phase_from_best_iterate && best_cost_ < current_cost_) {
      if (!MoveToBestIterate()) return false;
      summary_->final_phase_start_iteration = best_iteration_;
    }
    filter_ = Filter(options_.filter_margin);
    Objective(data_.squared_norms(), scales_, f, h);
    *lambda_h = options_.initial_lambda_h;
    summary_->graduation_end_iteration = iteration;
    return true;
  }

  // A block whose kernel, widened to σ0 = 1 + s0², still gives it less
  // than initial_weight_floor of its weight at 0 starts with the smallest σ
  // that gives it that much. Otherwise such a block has no gradient in θ at
  // all at the start, and where every block of a kind is like that (the
  // loop closures of a pose graph started from chained odometry) the start
  // is a stationary point of f and the graduation ends where it began.
  //
  // The kernel is evaluated at r²/σ², so that σ is √(r² / z*) with z* the
  // largest argument at which the kernel's weight is the floor: one search
  // per kernel (blocks usually share theirs, and consecutive blocks share
  // it when they do), not one bisection per block — that was a third of a
  // 2000-residual least_squares call (docs/PYTHON.md). A kernel whose
  // weight is not monotone in z may fail the check on the result; such a
  // block falls back to a bisection of its own.
  void RaiseInitialScales() {
    const double fraction = options_.initial_weight_floor;
    if (fraction <= 0.0) return;
    const ceres::LossFunction* last_loss = nullptr;
    double target = 0.0;
    double z_star = -1.0;  // searched for when a block of last_loss needs it
    // Vectorized losses: every block's weight at its σ0 in one batch (the
    // blocks that need more are few, and search one by one).
    const double* batch =
        data_.kernels().vectorized()
            ? data_.kernels().Evaluate(ScaledArgument{data_, data_.squared_norms(), scales_})
            : nullptr;
    for (int k = 0; k < data_.num_robust(); ++k) {
      const int i = data_.robust_blocks()[k];
      const ceres::LossFunction& loss = *data_.residual_blocks()[i].loss_function;
      const double r2 = data_.squared_norm(i);
      if (&loss != last_loss) {
        last_loss = &loss;
        target = fraction * KernelWeight(loss, 0.0);
        z_star = -1.0;
      }
      auto weight = [&](double sigma) { return KernelWeight(loss, r2 / (sigma * sigma)); };
      double lo = 1.0 + scales_[k] * scales_[k];
      if (!(target > 0.0) || (batch != nullptr ? batch[3 * k + 1] : weight(lo)) >= target) {
        continue;
      }
      // (Not before: with a loss object per block, most of them never raised,
      // a search per object would cost more than it saves.)
      if (z_star < 0.0) z_star = LargestArgumentWithWeight(loss, target);
      double sigma = std::min(1e150, std::max(lo, std::sqrt(r2 / z_star)));
      // r²/σ² may round to just above z*: a few ulps more σ.
      for (int nudge = 0; nudge < 4 && weight(sigma) < target; ++nudge) {
        sigma *= 1.0 + 4.0 * std::numeric_limits<double>::epsilon();
      }
      if (weight(sigma) < target) {
        double hi = lo;
        while (weight(hi) < target && hi < 1e150) hi *= 2.0;
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (lo + hi);
          (weight(mid) < target ? lo : hi) = mid;
        }
        sigma = hi;
      }
      scales_[k] = std::sqrt(sigma - 1.0);
      ++summary_->num_raised_initial_scales;
    }
  }

  void Minimize() override {
    RaiseInitialScales();
    const int max_iterations = options_.max_num_iterations;
    double lambda = options_.initial_lambda;
    double lambda_h = options_.initial_lambda_h;
    // λ's floor: min_lambda, lowered by lambda_decrease after each kept step
    // that λ dominated at the floor (DampingShareOfStep > 1: λ‖δ‖² above the
    // problem's own curvature δᵀJᵀWJδ along the step). An absolute floor is
    // not scale invariant: where the whitened costs are tiny (a pose graph
    // whose information is small, e.g. parking-garage, Ψ = 0.63 at the
    // optimum) min_lambda = 1e-5 outweighs JᵀWJ up to 32× along the step,
    // the steps shrink to a crawl, and |Δf|/f falls below
    // function_tolerance far from the minimum (ATE 6.26 m from a 6.81 m
    // start; with the rule 0.53 m). Where the floor is small against the
    // problem's curvature the rule never acts (measured: largest share at
    // the floor 0.043 on Ladybug-49, 3e-5 and 3e-4 on Trafalgar-21 and -39,
    // ≤ 0.03 on intel, FR079, M3500, sphere2500 and the generated walks),
    // so those iterates are unchanged. A floor the linear solver cannot
    // factor at is raised again below.
    double lambda_floor = options_.min_lambda;
    // ... but never more than 8 decades below min_lambda: along a direction
    // of (near) zero curvature, a gauge freedom above all, the share can
    // stay above 1 whatever λ is, and an unbounded floor would fall a decade
    // per kept step until λ underflowed. A guard: not seen to act on any
    // problem measured. The graphs the rule is for need 2–3 decades
    // (parking-garage: share 32 at min_lambda).
    const double lowest_lambda_floor = options_.min_lambda * 1e-8;
    double f, h;
    Objective(data_.squared_norms(), scales_, &f, &h);
    // Graduating: some s_i is not yet 0. Once every s_i is 0 the scales
    // have nothing left to give and ASKER is Levenberg–Marquardt on Ψ.
    bool graduating = h > 0.0;
    if (!graduating) {
      summary_->graduation_end_iteration = 0;
      summary_->final_phase_start_iteration = 0;
    }
    // The change of f made by the last iteration's step, when that step
    // was a kept cooperative step (a convergence test looks only there).
    bool last_step_kept = false;
    double last_f_change = 0.0;
    bool stationary = false;
    int still_steps = 0;  // kept cooperative steps in a row that left Ψ still
    // Iterations since the best Ψ last fell by more than the tolerance.
    bool stalled = false;
    int stall_iterations = 0;
    double stall_reference = current_cost_;
    const double start_cost = current_cost_;
    // The graduation's gradual end (under way while scales_held_): halvings
    // left to take (one per step, kept or refused), and why it is ending.
    int halvings_left = 0;
    const char* ending_reason = nullptr;
    // Only with final IRLS iterations to follow, and never the whole
    // graduation: at least one iteration graduates before the halvings.
    const int halvings =
        options_.final_irls_iterations > 0 && !options_.stop_after_graduation &&
                max_iterations > options_.final_irls_iterations
            ? std::min(options_.final_scale_halvings,
                       max_iterations - options_.final_irls_iterations - 1)
            : 0;

    IterationRecord record0;
    record0.cost = current_cost_;
    record0.f = f;
    record0.h = h;
    record0.lambda = lambda;
    record0.lambda_h = lambda_h;
    final_scales_ = scales_;
    if (!EndIteration(&record0)) return;

    for (int t = 1; t <= max_iterations; ++t) {
      if (!graduating && last_step_kept &&
          last_f_change <= options_.function_tolerance * std::abs(f)) {
        std::ostringstream m;
        m << "Feasible and stationary: h = " << h
          << " and |Δf|/f = " << last_f_change / std::abs(f)
          << " <= function_tolerance = " << options_.function_tolerance
          << " after a kept step.";
        SetTermination(ceres::CONVERGENCE, m.str());
        return;
      }
      if (graduating && !(scales_held_ && halvings_left > 0)) {
        const char* reason = nullptr;
        if (scales_held_) {
          reason = ending_reason;  // the halvings are done
        } else if (h <= options_.constraint_tolerance) {
          reason = "h <= constraint_tolerance";
        } else if (stationary) {
          reason = "Psi stationary (graduation_stationary_tolerance)";
        } else if (stalled) {
          reason = "the best Psi stalled (graduation_stationary_tolerance)";
        } else if (max_iterations > options_.final_irls_iterations &&
                   t == max_iterations - options_.final_irls_iterations - halvings + 1) {
          // (Only when some iterations are left to graduate, as documented:
          // with max_num_iterations == final_irls_iterations this test would
          // otherwise end the graduation at once and the run be IRLS.)
          // λ is kept (the iterate is already close to a minimum of Ψ):
          // measured on the three BAL files, Ψ changes by less than 1e-5
          // relative either way.
          reason = "final_irls_iterations";
        }
        if (reason != nullptr && !scales_held_ && halvings > 0 &&
            h > options_.constraint_tolerance) {
          // Not at once: the halvings first (Options::final_scale_halvings).
          ending_reason = reason;
          halvings_left = halvings;
          HalveScales(&f, &h);
          reason = nullptr;
        }
        if (reason != nullptr) {
          graduating = false;
          last_step_kept = false;
          if (options_.stop_after_graduation) {
            summary_->graduation_end_iteration = t - 1;
            SetTermination(ceres::NO_CONVERGENCE,
                           std::string("The graduation ended after iteration ") +
                               std::to_string(t - 1) + " (" + reason +
                               "); Psi itself is not minimised yet.");
            return;
          }
          if (!EndGraduation(t - 1, &f, &h, &lambda_h)) return;
        }
      }
      IterationRecord record;
      record.iteration = t;
      filter_.AddTemporary(f, h);

      // Cooperative step (eq. 13). A failed solve raises λ and tries again.
      const double lambda_tried = lambda;
      if (!ComputeStepRaisingLambda(
              &lambda, options_.lambda_increase,
              [&](double l) { SetCooperativeModel(l, lambda_h); }, &record)) {
        return;
      }
      // A floor lowered below min_lambda that the linear solver cannot
      // factor at goes back up to the λ it could (never above min_lambda).
      if (lambda > lambda_tried && lambda_floor < options_.min_lambda) {
        lambda_floor = std::min(lambda, options_.min_lambda);
      }
      record.lambda = lambda;
      record.lambda_h = lambda_h;

      BackSubstituteScales(lambda, lambda_h);
      // Whether λ, sitting at its floor, dominated this step (see
      // lambda_floor); measured before the trial's evaluation, which may
      // overwrite the Jacobians.
      const bool damping_dominated = lambda <= lambda_floor &&
                                     !step_solver_.explicit_scales() &&
                                     options_.damping_scaling == DampingScaling::kIdentity &&
                                     DampingShareOfStep(lambda) > 1.0;
      double trial_f = 0.0, trial_h = 0.0;
      bool acceptable = EvaluateTrial();
      if (acceptable) {
        Objective(data_.trial_squared_norms(), trial_scales_, &trial_f, &trial_h);
        acceptable = filter_.IsAcceptable(trial_f, trial_h);
      }

      double new_f, new_h;
      if (acceptable && !LinearizeTrial()) {
        if (terminated_) return;
        acceptable = false;
      }
      NoteTrialOutcome(acceptable);
      last_step_kept = acceptable;
      if (acceptable) {
        record.step_kind = StepKind::kCooperative;
        record.step_is_accepted = true;
        ++summary_->num_cooperative_steps;
        scales_.swap(trial_scales_);
        new_f = trial_f;
        new_h = trial_h;
        last_f_change = std::abs(f - new_f);
        if (damping_dominated) {
          lambda_floor = std::max(lambda_floor / options_.lambda_decrease, lowest_lambda_floor);
        }
        lambda = std::max(lambda / (graduating ? options_.lambda_decrease
                                               : options_.final_lambda_decrease),
                          lambda_floor);
        lambda_h *= options_.lambda_h_decrease;
        const double previous_cost = current_cost_;
        KeepTrial();  // current_cost_ is now the trial's Ψ
        const double tol = options_.graduation_stationary_tolerance;
        still_steps = tol > 0.0 && std::abs(current_cost_ - previous_cost) <=
                                       tol * std::abs(previous_cost)
                          ? still_steps + 1
                          : 0;
        stationary = graduating && still_steps >= kStillSteps;
      } else if (!graduating || scales_held_) {
        // Nothing to restore (every s_i is 0, or the scales are held): as
        // Levenberg–Marquardt does, keep the point, raise λ and try again.
        RefuseTrial();
        record.step_kind = StepKind::kRejected;
        ++summary_->num_rejected_steps;
        new_f = f;
        new_h = h;
        lambda *= options_.lambda_increase;
        if (lambda > kMaxLambda && scales_held_) {
          // No θ step helps at these scales: on to s = 0.
          halvings_left = 0;
          lambda = options_.initial_lambda;
        } else if (lambda > kMaxLambda) {
          std::ostringstream m;
          m << "No step decreases the cost any more: lambda = " << lambda
            << " > " << kMaxLambda << ".";
          SetTermination(ceres::CONVERGENCE, m.str());
        }
      } else {
        // Restoration (eq. 14–15): θ stays, s moves along −s.
        still_steps = 0;
        RefuseTrial();
        record.step_kind = StepKind::kRestoration;
        ++summary_->num_restoration_steps;
        if (!EnsureJacobians()) return;  // ∇f at θ^t needs them
        PrepareRestoration();
        const RestorationResult r = ComputeRestorationStep(
            restoration_, filter_, options_.restoration_grid_size,
            options_.restoration_max_gamma, &trial_scales_, &gradient_);
        scales_.swap(trial_scales_);
        record.gamma = r.gamma;
        new_f = r.f;
        new_h = r.h;
        lambda = options_.initial_lambda;
        lambda_h = options_.initial_lambda_h;
      }
      if (new_f < f || record.step_kind == StepKind::kRejected) {
        // (A rejected step left the point as it was: its entry goes back in
        // with the next iteration's.)
        filter_.DropTemporary();
      } else {
        filter_.KeepTemporary();
      }
      f = new_f;
      h = new_h;
      // Each level of the gradual end gets one θ step, kept or refused (a
      // point already stationary at these scales refuses every step; λ has
      // been raised for the next level's).
      if (scales_held_ && halvings_left > 0 && --halvings_left > 0) HalveScales(&f, &h);
      final_scales_ = scales_;
      summary_->final_f = f;
      summary_->final_h = h;
      record.cost = current_cost_;
      record.f = f;
      record.h = h;
      record.filter_size = filter_.size();
      if (!EndIteration(&record) || terminated_) return;
      const double tol = options_.graduation_stationary_tolerance;
      if (tol > 0.0 && best_cost_ < stall_reference - tol * std::abs(stall_reference)) {
        stall_reference = best_cost_;
        stall_iterations = 0;
      } else if (best_cost_ < start_cost) {
        // Only once the graduation has found a Ψ below the start's: widened
        // kernels first raise Ψ (inliers and outliers alike weigh in), and
        // counting from the start then ended graduations that had not yet
        // come down (a COLMAP model, ar_final_try: Ψ 0.5-2.5 % above the
        // fixed end's, the start returned).
        ++stall_iterations;
      }
      stalled = graduating && tol > 0.0 && stall_iterations >= kStallIterations;
    }
  }

  // Past this damping a step is a rounding error: the method has converged.
  static constexpr double kMaxLambda = 1e16;
  // Iterations without a new best Ψ (by more than
  // graduation_stationary_tolerance) after which the graduation ends: the
  // filter is trading f against h without finding a lower Ψ (measured on
  // Ceres' circle_fit with CauchyLoss(1): best Ψ at iteration 11, then 480
  // iterations of restorations and re-graduation that never beat it).
  static constexpr int kStallIterations = 10;
  // Kept cooperative steps in a row that must leave Ψ still (relative
  // change ≤ graduation_stationary_tolerance) for the graduation to end:
  // θ has settled, and the scales alone no longer move it.
  static constexpr int kStillSteps = 2;

  Filter filter_;
  // During the graduation's gradual end the scales are held for the θ step.
  bool scales_held_ = false;
  double kappa_ = 0.0;
  double model_c_ = 0.0;  // c_h + λ of the current model
  std::vector<double> scales_;
  std::vector<double> trial_scales_;
  RestorationInput restoration_;
  ProblemDataRobustGradients robust_gradients_{&data_};
  std::vector<double> plain_weights_;
  std::vector<double> gradient_;
  // PrepareModels' ρ' per robust block (vectorized losses only).
  mutable KernelDerivatives model_derivatives_;
  // DampingShareOfStep's per-chunk sums (sized on first use, then reused).
  mutable std::vector<double> chunk_curvature_;
};

}  // namespace

void RunAsker(const Options& options, ceres::Problem* problem,
              Summary* summary) {
  AskerMinimizer minimizer(options, problem, summary);
  minimizer.Run();
}

}  // namespace internal
}  // namespace ceres_asker
