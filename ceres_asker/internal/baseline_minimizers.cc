// The methods the paper compares ASKER with (asker-method.md §7), on the
// same step solver: IRLS, GNC with L levels and LM-MOO. Each is damped IRLS
// with per-block weights; they differ in the weights and in the cost a step
// must decrease.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "ceres/loss_function.h"
#include "ceres_asker/internal/minimizer.h"

namespace ceres_asker {
namespace internal {
namespace {

// Robust block k's kernel argument ‖r‖²/η², as a function of k for
// KernelBatch.
struct LevelArgument {
  const ProblemData& data;
  const std::vector<double>& squared_norms;
  double eta2;
  double operator()(int k) const { return squared_norms[data.robust_blocks()[k]] / eta2; }
};

class IrlsFamilyMinimizer final : public Minimizer, public BlockModeler {
 public:
  IrlsFamilyMinimizer(const Options& options, ceres::Problem* problem,
                      Summary* summary)
      : Minimizer(options, problem, summary),
        weights_(data_.residual_blocks().size(), 1.0),
        true_weights_(data_.residual_blocks().size(), 1.0),
        level_weights_(data_.residual_blocks().size(), 1.0),
        g0_(data_.tangent_size(), 0.0),
        g1_(data_.tangent_size(), 0.0) {
    // LM-MOO's weights need global gradient norms: it linearises itself.
    if (options.method != Method::kLmMoo) step_solver_.SetModeler(this);
  }

  // IRLS / GNC: √ρ_k'(‖r‖²) at the current level (1 for plain blocks).
  BlockModel Model(int i, double r2) const override {
    const ResidualBlock& b = data_.residual_blocks()[i];
    if (b.loss_function == nullptr) return BlockModel{1.0, 0.0, 1.0};
    const double eta2 = std::ldexp(1.0, 2 * model_level_);
    double rho[3];
    if (!model_derivatives_.Find(b.robust_index, r2 / eta2, &rho[1])) {
      b.loss_function->Evaluate(r2 / eta2, rho);
    }
    const double a = std::sqrt(std::max(0.0, rho[1]));
    return BlockModel{a, 0.0, a};
  }

  // Vectorized losses: Model()'s ρ' in one batch.
  void PrepareModels() const override {
    if (!data_.kernels().vectorized()) return;
    model_derivatives_.Update(
        data_.kernels(),
        LevelArgument{data_, data_.squared_norms(), std::ldexp(1.0, 2 * model_level_)});
  }

 private:
  // η_k² ρ(‖r‖²/η_k²) summed, for η = 2^level (level 0 is the problem's
  // own cost Ψ).
  double LevelCost(const std::vector<double>& squared_norms, int level) const {
    const double eta2 = std::ldexp(1.0, 2 * level);
    double cost = 0.0;
    const double* batch = Batch(squared_norms, eta2);
    for (size_t i = 0; i < squared_norms.size(); ++i) {
      const ResidualBlock& b = data_.residual_blocks()[i];
      if (b.loss_function == nullptr) {
        cost += 0.5 * squared_norms[i];
        continue;
      }
      double rho[3];
      if (batch != nullptr) {
        rho[0] = batch[3 * b.robust_index];
      } else {
        b.loss_function->Evaluate(squared_norms[i] / eta2, rho);
      }
      cost += 0.5 * eta2 * rho[0];
    }
    return cost;
  }

  // Vectorized losses: ρ, ρ', ρ'' of every robust block at ‖r‖²/η², in one
  // batch (kernel_batch.h); null otherwise (the caller evaluates per block).
  const double* Batch(const std::vector<double>& squared_norms, double eta2) const {
    if (!data_.kernels().vectorized()) return nullptr;
    return data_.kernels().Evaluate(LevelArgument{data_, squared_norms, eta2});
  }

  // ρ_k'(‖r‖²) = ρ'(‖r‖²/η_k²), clamped to ≥ 0; plain blocks weigh 1.
  void LevelWeights(int level, std::vector<double>* weights) const {
    const double eta2 = std::ldexp(1.0, 2 * level);
    const double* batch = Batch(data_.squared_norms(), eta2);
    for (size_t i = 0; i < weights->size(); ++i) {
      const ResidualBlock& b = data_.residual_blocks()[i];
      if (b.loss_function == nullptr) {
        (*weights)[i] = 1.0;
        continue;
      }
      double rho[3];
      if (batch != nullptr) {
        rho[1] = batch[3 * b.robust_index + 1];
      } else {
        b.loss_function->Evaluate(data_.squared_norm(i) / eta2, rho);
      }
      (*weights)[i] = std::max(0.0, rho[1]);
    }
  }

  // LM-MOO's weights at level k > 0: ½ω₀ + ½(‖g₀‖/‖g₁‖)ω_k, the Hessian
  // weights matching the combined gradient ½g₀ + ½(‖g₀‖/‖g₁‖)g₁. Returns
  // cos(g₀, g₁).
  double MooWeights(int level) {
    LevelWeights(0, &true_weights_);
    LevelWeights(level, &level_weights_);
    std::fill(g0_.begin(), g0_.end(), 0.0);
    std::fill(g1_.begin(), g1_.end(), 0.0);
    data_.AccumulateGradient(true_weights_, g0_.data());
    data_.AccumulateGradient(level_weights_, g1_.data());
    double n0 = 0.0, n1 = 0.0, dot = 0.0;
    for (size_t k = 0; k < g0_.size(); ++k) {
      n0 += g0_[k] * g0_[k];
      n1 += g1_[k] * g1_[k];
      dot += g0_[k] * g1_[k];
    }
    n0 = std::sqrt(n0);
    n1 = std::sqrt(n1);
    const double ratio = n1 > 0.0 ? n0 / n1 : 0.0;
    for (size_t i = 0; i < weights_.size(); ++i) {
      weights_[i] = 0.5 * true_weights_[i] + 0.5 * ratio * level_weights_[i];
    }
    return (n0 > 0.0 && n1 > 0.0) ? dot / (n0 * n1) : 1.0;
  }

  void Minimize() override {
    const Method method = options_.method;
    const int levels = method == Method::kIrls ? 1 : options_.gnc_levels;
    const int per_level =
        std::max(1, static_cast<int>(std::lround(
                        static_cast<double>(options_.max_num_iterations) /
                        levels)));
    int level = levels - 1;
    int iterations_at_level = 0;
    double lambda = options_.irls_initial_lambda;
    // The cost a step must decrease: the level's own for GNC, Ψ otherwise.
    auto accept_level = [&]() { return method == Method::kGnc ? level : 0; };
    double current = LevelCost(data_.squared_norms(), accept_level());

    IterationRecord record0;
    record0.cost = current_cost_;
    record0.f = current;
    record0.lambda = lambda;
    record0.level = level;
    if (!EndIteration(&record0)) return;

    for (int t = 1; t <= options_.max_num_iterations; ++t) {
      if (method == Method::kGnc && iterations_at_level >= per_level &&
          level > 0) {
        --level;
        iterations_at_level = 0;
        lambda = options_.irls_initial_lambda;
        current = LevelCost(data_.squared_norms(), level);
      }
      model_level_ = method == Method::kGnc ? level : 0;
      if (method == Method::kLmMoo) {
        while (level > 0 && MooWeights(level) < options_.moo_cosine_threshold) {
          --level;
        }
        if (level == 0) LevelWeights(0, &weights_);
      } else if (!step_solver_.fused()) {
        LevelWeights(model_level_, &weights_);
      }
      ++iterations_at_level;

      IterationRecord record;
      record.iteration = t;
      record.level = level;
      if (!step_solver_.fused()) {
        std::vector<BlockModel>& models = step_solver_.models();
        for (size_t i = 0; i < models.size(); ++i) {
          const double a = std::sqrt(weights_[i]);
          models[i] = BlockModel{a, 0.0, a};
        }
      }
      if (!ComputeStepRaisingLambda(&lambda, 10.0, nullptr, &record)) return;
      record.lambda = lambda;
      bool accepted = EvaluateTrial();
      double trial = 0.0;
      if (accepted) {
        trial = LevelCost(data_.trial_squared_norms(), accept_level());
        accepted = trial < current;
      }
      if (accepted && !LinearizeTrial()) {
        if (terminated_) return;
        accepted = false;
      }
      const double decrease = current - trial;
      NoteTrialOutcome(accepted);
      FinishLmStep(accepted, &lambda, &record);
      if (accepted) current = trial;
      record.cost = current_cost_;
      record.f = current;
      if (!EndIteration(&record)) return;
      // Stop only on the original kernel: a smoothed level's convergence
      // just means it is time for the next level.
      const bool final_level = level == 0 || method == Method::kIrls;
      if (final_level && accepted &&
          decrease <= options_.function_tolerance * std::abs(current)) {
        std::ostringstream m;
        m << "Function tolerance reached. |cost_change|/cost: "
          << decrease / std::abs(current)
          << " <= " << options_.function_tolerance << ".";
        SetTermination(ceres::CONVERGENCE, m.str());
        return;
      }
      if (!accepted && lambda > kMaxLambda) {
        if (final_level) {
          std::ostringstream m;
          m << "No step decreases the cost any more: lambda = " << lambda
            << " > " << kMaxLambda << ".";
          SetTermination(ceres::CONVERGENCE, m.str());
          return;
        }
        // The level is converged: go to the next one.
        if (method == Method::kGnc) {
          iterations_at_level = per_level;
        } else {
          --level;
          lambda = options_.irls_initial_lambda;
        }
      }
    }
  }

  // Past this damping a step is a rounding error: the method has converged.
  static constexpr double kMaxLambda = 1e16;

  int model_level_ = 0;  // the level Model() weighs for
  mutable KernelDerivatives model_derivatives_;  // PrepareModels' ρ'

  std::vector<double> weights_;
  std::vector<double> true_weights_;
  std::vector<double> level_weights_;
  std::vector<double> g0_;
  std::vector<double> g1_;
};

// Records each Ceres iteration as an IterationRecord and forwards to the
// ceres_asker callbacks.
class CeresRecorder final : public ceres::IterationCallback {
 public:
  CeresRecorder(const Options& options, Summary* summary)
      : options_(options), summary_(summary) {}
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& s) override {
    IterationRecord r;
    r.iteration = s.iteration;
    r.cost = s.cost;
    best_ = s.iteration == 0 ? s.cost : std::min(best_, s.cost);
    r.best_cost = best_;
    r.f = s.cost;
    r.step_kind = s.iteration == 0 ? StepKind::kNone
                  : s.step_is_successful ? StepKind::kIrls
                                         : StepKind::kRejected;
    r.step_is_accepted = s.step_is_successful;
    r.lambda = s.trust_region_radius > 0.0 ? 1.0 / s.trust_region_radius : 0.0;
    r.iteration_time_in_seconds = s.iteration_time_in_seconds;
    r.cumulative_time_in_seconds = s.cumulative_time_in_seconds;
    summary_->iterations.push_back(r);
    for (ceres_asker::IterationCallback* c : options_.callbacks) {
      const ceres::CallbackReturnType ret = (*c)(r);
      if (ret == ceres::SOLVER_ABORT) {
        // Ceres leaves the parameters at the start on SOLVER_ABORT; every
        // ceres_asker method leaves the best iterate (options.h). Ceres
        // writes back its best iterate when told to terminate successfully,
        // and RunCeres reports the abort.
        aborted_at_ = s.iteration;
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
      if (ret != ceres::SOLVER_CONTINUE) return ret;
    }
    return ceres::SOLVER_CONTINUE;
  }
  // The iteration at which a callback returned SOLVER_ABORT, or −1.
  int aborted_at() const { return aborted_at_; }

 private:
  const Options& options_;
  Summary* summary_;
  double best_ = 0.0;
  int aborted_at_ = -1;
};

}  // namespace

void RunIrlsFamily(const Options& options, ceres::Problem* problem,
                   Summary* summary) {
  IrlsFamilyMinimizer minimizer(options, problem, summary);
  minimizer.Run();
}

void RunCeres(const Options& options, ceres::Problem* problem,
              Summary* summary) {
  ceres::Solver::Options ceres_options = options.solver_options;
  ceres_options.max_num_iterations = options.max_num_iterations;
  ceres_options.max_solver_time_in_seconds = options.max_solver_time_in_seconds;
  ceres_options.minimizer_progress_to_stdout =
      options.minimizer_progress_to_stdout;
  CeresRecorder recorder(options, summary);
  ceres_options.callbacks.push_back(&recorder);
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(ceres_options, problem, &ceres_summary);
  summary->termination_type = ceres_summary.termination_type;
  summary->message = ceres_summary.message;
  if (recorder.aborted_at() >= 0) {  // (the other methods' message)
    summary->termination_type = ceres::USER_FAILURE;
    summary->message = "User callback returned SOLVER_ABORT at iteration " +
                       std::to_string(recorder.aborted_at()) + ".";
  }
  summary->initial_cost = ceres_summary.initial_cost;
  summary->final_cost = ceres_summary.final_cost;
  summary->num_residual_blocks = ceres_summary.num_residual_blocks;
  summary->num_parameter_blocks = ceres_summary.num_parameter_blocks;
  summary->num_parameters = ceres_summary.num_parameters;
  summary->num_residuals = ceres_summary.num_residuals;
  summary->num_cooperative_steps = ceres_summary.num_successful_steps;
  summary->num_rejected_steps = ceres_summary.num_unsuccessful_steps;
  summary->total_time_in_seconds = ceres_summary.total_time_in_seconds;
  summary->preprocessor_time_in_seconds =
      ceres_summary.preprocessor_time_in_seconds;
  summary->evaluation_time_in_seconds =
      ceres_summary.residual_evaluation_time_in_seconds +
      ceres_summary.jacobian_evaluation_time_in_seconds;
  summary->linear_solver_time_in_seconds =
      ceres_summary.linear_solver_time_in_seconds;
  summary->linear_solver_type_used = ceres_summary.linear_solver_type_used;
  summary->num_threads_used = ceres_summary.num_threads_used;
}

}  // namespace internal
}  // namespace ceres_asker
