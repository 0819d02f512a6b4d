// The Ceres way of solving a step (linear_model_solver.h): the shadow
// ceres::Problem over the user's parameter arrays whose residual blocks hold
// the linear model of step_solver.h, and the ceres::Solve that computes the
// steps on it. Used where the native solver does not apply (DENSE_QR, the
// CLUSTER_* and SUBSET preconditioners, explicit scale blocks) or when
// Options::step_linear_solver = kCeres.
//
// The model is handed to Ceres as a shadow ceres::Problem over the user's
// own parameter arrays, built once: each residual block is a
// LinearModelCost wrapping its block's linearisation.
//
// Eliminated scales (the default) run ONE ceres::Solve for many steps, so
// that Ceres' preprocessing (program, ordering, symbolic factorisation) is
// paid once instead of every iteration. The Solve runs on a worker thread
// and is steered through the shadow problem's EvaluationCallback: when
// Ceres asks for the cost of its trial point, the worker hands the trial
// (already in the parameter arrays) to the method and waits. If the method
// keeps it (Accept, then the next Compute), the model returns a zero cost so
// Ceres accepts and linearises there — with the model the method has set
// meanwhile. If the method refuses it (Reject), the model fails to evaluate,
// Ceres rejects the step and the iteration callback ends the Solve; the next
// Compute starts a new one; so does a change of λ, since Ceres' damping is
// fixed for a Solve (λ changes only for the first few steps, until it
// reaches its floor, and after a refusal). Ceres judges a step by comparing
// costs across linearisations, which here belong to different models; so
// one more residual block, with a zero Jacobian, adds a constant to Ceres'
// cost that falls by far more than any model change with every kept step
// (OffsetCost). Ceres then accepts every kept trial, and the step it
// computes is untouched.
//
// Explicit scales keep the simple form: one one-iteration Solve per step,
// whose model value at the trial point makes Ceres accept it.
//
// Damping is λI with a relative floor:
// Ceres' LM adds clamp(diag(JᵀJ), min_lm_diagonal, ∞) / radius, so with
// radius = 1/η and min_lm_diagonal = λ/η (no Jacobi scaling) coordinate k
// gets max(λ, η (JᵀJ)_kk); with η = 0, min = max_lm_diagonal = 1 and
// radius = 1/λ it is exactly λI.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "ceres/cost_function.h"
#include "ceres/manifold.h"
#include "ceres/sized_cost_function.h"
#include "ceres/evaluation_callback.h"
#include "ceres_asker/internal/linear_model_solver.h"
#include "ceres_asker/internal/step_solver.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace internal {

// Ceres on the shadow problem (see above). The shadow problem's
// EvaluationCallback is this object: it computes the ambient displacement
// of every parameter block before Ceres evaluates the model, and steers the
// persistent Solve.
class ShadowLinearModelSolver final : public LinearModelSolver,
                                     public ceres::EvaluationCallback {
 public:
  ShadowLinearModelSolver(StepSolver* step, const ceres::Problem& problem,
                         const ceres::Solver::Options& solver_options);
  ~ShadowLinearModelSolver() override { Reject(); }

  StepStatus Solve(double lambda, std::string* message) override {
    return persistent_ ? ComputePersistent(lambda, message)
                       : ComputeOnce(lambda, message);
  }
  void Accept() override {}
  void Reject() override;
  bool takes_modeler() const override { return persistent_; }
  bool native() const override { return false; }
  int last_linear_solver_iterations() const override { return 1; }

  void PrepareForEvaluation(bool evaluate_jacobians,
                            bool new_evaluation_point) override;

  // For the model's cost functions.
  enum class Phase {
    kIdle,        // no Solve in progress
    kStarting,    // a Solve has started but not yet linearised
    kSolving,     // Ceres has linearised and is solving
    kTrialReady,  // Ceres waits in the trial evaluation for a decision
    kAccepted,    // the trial is kept: evaluate it as cost 0
    kRejected,    // the trial is refused: fail its evaluation
    kNoStep,      // Ceres could not compute a step
    kEnded,       // the Solve returned
  };
  Phase phase() const { return phase_.load(std::memory_order_acquire); }
  bool persistent() const { return persistent_; }
  // The constant OffsetCost adds to Ceres' cost: falls with each kept step.
  double cost_offset() const {
    const int level = offset_level_.load(std::memory_order_acquire) +
                      (phase() == Phase::kAccepted ? 1 : 0);
    return 1e200 * (1.0 - 1e-7 * level);
  }
  const StepSolver& step() const { return step_; }

 private:
  class Steering;
  void BuildShadowProblem(const ceres::Problem& problem);
  StepStatus ComputeOnce(double lambda, std::string* message);
  StepStatus ComputePersistent(double lambda, std::string* message);
  // The status and message of a Solve that ended without a step.
  StepStatus CeresFailure(std::string* message);
  void SetDamping(double lambda);
  void RunSolve();

  StepSolver& step_;
  ceres::Solver::Options options_;
  std::unique_ptr<ceres::Problem> shadow_;

  // Persistent Solve (eliminated scales).
  bool persistent_ = false;
  double solve_lambda_ = 0.0;  // λ of the Solve in progress
  // A Steering, held by its base class so that it can be defined below
  // the cost functions.
  std::unique_ptr<ceres::IterationCallback> steering_;
  std::atomic<Phase> phase_{Phase::kIdle};
  std::atomic<int> offset_level_{0};
  std::mutex mutex_;
  std::condition_variable changed_;
  std::thread worker_;
};

namespace {

// Jδ for one residual block, into out (num_residuals).
void JacobianTimesDelta(const ProblemData& data, int block,
                        const double* ambient_delta, double* out) {
  const ResidualBlock& b = data.residual_blocks()[block];
  std::fill(out, out + b.num_residuals, 0.0);
  for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
    const double* J = b.jacobian_pointers[k];
    if (J == nullptr) continue;
    const ParameterBlock& p = data.parameters()[b.parameter_blocks[k]];
    const double* u = ambient_delta + p.state_offset;
    for (int row = 0; row < b.num_residuals; ++row) {
      const double* Jr = J + row * p.size;
      double sum = 0.0;
      for (int c = 0; c < p.size; ++c) sum += Jr[c] * u[c];
      out[row] += sum;
    }
  }
}

// The linear model of one residual block (see step_solver.h). Its parameter
// blocks are the user's, plus the block's scale with explicit scales. It
// keeps direct pointers to its slots in the ProblemData buffers: this is
// called once per block and evaluation, so lookups matter.
class LinearModelCost final : public ceres::CostFunction {
 public:
  LinearModelCost(const ShadowLinearModelSolver* shadow, int block,
                  bool with_scale)
      : shadow_(shadow),
        step_(&shadow->step()),
        block_(block),
        with_scale_(with_scale) {
    const ProblemData* data = &step_->data();
    const ResidualBlock& b = data->residual_blocks()[block];
    num_user_blocks_ = static_cast<int>(b.parameter_blocks.size());
    r_ = data->residuals(block);
    r2_ = &data->squared_norms()[block];
    raw_jacobians_ = b.jacobian_pointers;
    robust_index_ = b.robust_index;
    set_num_residuals(b.num_residuals);
    *mutable_parameter_block_sizes() = b.cost_function->parameter_block_sizes();
    if (with_scale) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int p = num_residuals();
    if (shadow_->persistent()) {
      // Jacobians are only asked for at the linearisation point, where the
      // model is ε r; a trial's cost only tells Ceres the method's decision.
      if (jacobians == nullptr) {
        const ShadowLinearModelSolver::Phase phase = shadow_->phase();
        if (phase == ShadowLinearModelSolver::Phase::kRejected) return false;
        if (phase == ShadowLinearModelSolver::Phase::kAccepted) {
          std::fill(residuals, residuals + p, 0.0);
          return true;
        }
      } else if (step_->fused()) {
        // A linearisation: the ProblemData holds this point's residuals
        // and Jacobians; the block's model is computed here, in Ceres'
        // parallel loop.
        *step_->mutable_model(block_) =
            step_->modeler()->Model(block_, *r2_);
      }
    }
    const BlockModel& m = step_->model(block_);
    const double* r = r_;
    const double r2 = *r2_;
    const double beta_over_r2 = r2 > 0.0 ? m.beta / r2 : 0.0;

    double scale_term = 0.0;
    if (shadow_->persistent()) {
      for (int k = 0; k < p; ++k) residuals[k] = m.epsilon * r[k];
    } else {
      JacobianTimesDelta(step_->data(), block_, step_->ambient_delta(),
                         residuals);
      double dot = 0.0;
      for (int k = 0; k < p; ++k) dot += r[k] * residuals[k];
      if (with_scale_) {
        const double ds = parameters[num_user_blocks_][0] -
                          step_->scale_origin(robust_index_);
        scale_term = step_->scale_coefficient(block_) * ds;
      }
      for (int k = 0; k < p; ++k) {
        residuals[k] = (m.epsilon + scale_term) * r[k] +
                       m.alpha * (residuals[k] - beta_over_r2 * r[k] * dot);
      }
    }
    if (jacobians == nullptr) return true;
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    for (int j = 0; j < num_user_blocks_; ++j) {
      if (jacobians[j] == nullptr) continue;
      const double* J = raw_jacobians_[j];
      const int n = sizes[j];
      double* out = jacobians[j];
      if (J == nullptr) {  // constant in the user's problem
        std::fill(out, out + p * n, 0.0);
        continue;
      }
      ModelJacobianBlock(m, beta_over_r2, r, p, J, n, out, n);
    }
    if (with_scale_) {
      double* out = jacobians[num_user_blocks_];
      if (out != nullptr) {
        const double c = step_->scale_coefficient(block_);
        for (int k = 0; k < p; ++k) out[k] = c * r[k];
      }
    }
    return true;
  }

 private:
  const ShadowLinearModelSolver* shadow_;
  const StepSolver* step_;
  int block_;
  bool with_scale_;
  int num_user_blocks_ = 0;
  const double* r_ = nullptr;
  const double* r2_ = nullptr;
  double* const* raw_jacobians_ = nullptr;
  int robust_index_ = -1;
};

// ½(√q (s − s⁰) + g)²: the quadratic model of μ_h h in one scale.
class ScalePriorCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  ScalePriorCost(const std::vector<double>* sqrt_q,
                 const std::vector<double>* g,
                 const std::vector<double>* origin, int robust)
      : sqrt_q_(sqrt_q), g_(g), origin_(origin), robust_(robust) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double q = (*sqrt_q_)[robust_];
    residuals[0] = q * (parameters[0][0] - (*origin_)[robust_]) +
                   (*g_)[robust_];
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = q;
    return true;
  }

 private:
  const std::vector<double>* sqrt_q_;
  const std::vector<double>* g_;
  const std::vector<double>* origin_;
  int robust_;
};

// A constant in Ceres' cost with no effect on the step: residual
// (√(2·offset), 0, …) with a zero Jacobian on one of the problem's own
// parameter blocks, sized like that block's other residuals so that Ceres
// keeps its specialised Schur eliminator.
class OffsetCost final : public ceres::CostFunction {
 public:
  OffsetCost(const ShadowLinearModelSolver* shadow, int num_residuals,
             int parameter_size)
      : shadow_(shadow) {
    set_num_residuals(num_residuals);
    mutable_parameter_block_sizes()->push_back(parameter_size);
  }
  bool Evaluate(double const* const* /*parameters*/, double* residuals,
                double** jacobians) const override {
    if (jacobians == nullptr &&
        shadow_->phase() == ShadowLinearModelSolver::Phase::kRejected) {
      return false;
    }
    std::fill(residuals, residuals + num_residuals(), 0.0);
    residuals[0] = std::sqrt(2.0 * shadow_->cost_offset());
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0],
                jacobians[0] + num_residuals() * parameter_block_sizes()[0],
                0.0);
    }
    return true;
  }

 private:
  const ShadowLinearModelSolver* shadow_;
};

}  // namespace

// Ends the persistent Solve when a step could not be computed or was
// refused, so that a fresh Solve starts from the method's next model.
class ShadowLinearModelSolver::Steering final : public ceres::IterationCallback {
 public:
  explicit Steering(ShadowLinearModelSolver* solver) : solver_(solver) {}
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    VLOG(2) << "Ceres iteration " << summary.iteration << " valid "
            << summary.step_is_valid << " successful "
            << summary.step_is_successful << " cost " << summary.cost;
    if (summary.iteration == 0 || summary.step_is_successful) {
      return ceres::SOLVER_CONTINUE;
    }
    std::lock_guard<std::mutex> lock(solver_->mutex_);
    if (!summary.step_is_valid) {
      solver_->refused_gradient_max_norm_ = summary.gradient_max_norm;
      solver_->phase_ = Phase::kNoStep;
      solver_->changed_.notify_all();
    }
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }

 private:
  ShadowLinearModelSolver* solver_;
};

ShadowLinearModelSolver::ShadowLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options)
    : step_(*step), options_(solver_options) {
  BuildShadowProblem(problem);
}

void ShadowLinearModelSolver::Reject() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (phase_ == Phase::kTrialReady) {
      phase_ = Phase::kRejected;
      changed_.notify_all();
    }
  }
  worker_.join();
  phase_ = Phase::kIdle;
}

void ShadowLinearModelSolver::BuildShadowProblem(const ceres::Problem& problem) {
  const int num_blocks = static_cast<int>(step_.data_->residual_blocks().size());
  ProblemData* data = step_.data_;
  const bool explicit_scales = step_.explicit_scales_;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.evaluation_callback = this;
  shadow_ = std::make_unique<ceres::Problem>(problem_options);

  std::vector<ceres::ResidualBlockId> shadow_ids(num_blocks, nullptr);
  for (int i = 0; i < num_blocks; ++i) {
    const ResidualBlock& b = data->residual_blocks()[i];
    const bool with_scale = explicit_scales && b.robust_index >= 0;
    std::vector<double*> blocks;
    for (int j : b.parameter_blocks) blocks.push_back(data->parameters()[j].values);
    if (with_scale) blocks.push_back(&step_.scale_values_[b.robust_index]);
    shadow_ids[i] = shadow_->AddResidualBlock(new LinearModelCost(this, i, with_scale),
                                              nullptr, blocks);
    if (with_scale) {
      shadow_->AddResidualBlock(
          new ScalePriorCost(&step_.prior_sqrt_q_, &step_.prior_g_, &step_.scale_origin_,
                             b.robust_index),
          nullptr, &step_.scale_values_[b.robust_index]);
    }
  }
  // The SUBSET preconditioner names the user's residual blocks; the
  // shadow problem's block i stands for the user's block i (ProblemData
  // keeps GetResidualBlocks' order).
  if (!options_.residual_blocks_for_subset_preconditioner.empty()) {
    std::vector<ceres::ResidualBlockId> user_ids;
    problem.GetResidualBlocks(&user_ids);
    std::unordered_map<ceres::ResidualBlockId, ceres::ResidualBlockId> shadow_of;
    for (int i = 0; i < num_blocks; ++i) shadow_of[user_ids[i]] = shadow_ids[i];
    std::unordered_set<ceres::ResidualBlockId> subset;
    for (ceres::ResidualBlockId id : options_.residual_blocks_for_subset_preconditioner) {
      const auto it = shadow_of.find(id);
      if (it != shadow_of.end()) subset.insert(it->second);
    }
    options_.residual_blocks_for_subset_preconditioner = std::move(subset);
  }
  persistent_ = !explicit_scales;
  if (persistent_) {
    // The offset goes on the last non-constant parameter block of the
    // first residual block that has one (a point, in bundle adjustment).
    for (const ResidualBlock& b : data->residual_blocks()) {
      int chosen = -1;
      for (int j : b.parameter_blocks) {
        if (!data->parameters()[j].constant) chosen = j;
      }
      if (chosen < 0) continue;
      const ParameterBlock& p = data->parameters()[chosen];
      shadow_->AddResidualBlock(
          new OffsetCost(this, std::max(1, b.num_residuals), p.size), nullptr,
          p.values);
      break;
    }
  }
  for (const ParameterBlock& p : data->parameters()) {
    if (!shadow_->HasParameterBlock(p.values)) continue;
    if (p.manifold != nullptr) {
      shadow_->SetManifold(p.values, const_cast<ceres::Manifold*>(p.manifold));
    }
    if (p.constant) {
      shadow_->SetParameterBlockConstant(p.values);
      continue;
    }
    // The bounds ReadBounds() took from the user's problem.
    for (int k = 0; k < p.size && !step_.lower_bounds_.empty(); ++k) {
      const double lo = step_.lower_bounds_[p.state_offset + k];
      const double hi = step_.upper_bounds_[p.state_offset + k];
      if (lo > -std::numeric_limits<double>::max()) {
        shadow_->SetParameterLowerBound(p.values, k, lo);
      }
      if (hi < std::numeric_limits<double>::max()) {
        shadow_->SetParameterUpperBound(p.values, k, hi);
      }
    }
  }

  // One LM iteration with damping exactly λI; the outer method owns every
  // decision, so all of Ceres' own stopping rules are switched off.
  options_.minimizer_type = ceres::TRUST_REGION;
  options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options_.max_num_iterations = 1;
  options_.max_solver_time_in_seconds = 1e9;
  options_.jacobi_scaling = false;
  options_.min_trust_region_radius = 1e-32;
  options_.min_relative_decrease = 1e-12;
  options_.function_tolerance = 0.0;
  options_.gradient_tolerance = 0.0;
  options_.parameter_tolerance = 0.0;
  options_.use_nonmonotonic_steps = false;
  options_.use_inner_iterations = false;
  options_.minimizer_progress_to_stdout = false;
  options_.logging_type = ceres::SILENT;
  options_.update_state_every_iteration = false;
  options_.callbacks.clear();
  if (persistent_) {
    // One Solve for as many steps as the method keeps at one damping.
    steering_ = std::make_unique<Steering>(this);
    options_.callbacks.push_back(steering_.get());
    options_.max_num_iterations = std::numeric_limits<int>::max() / 2;
  }
  if (explicit_scales && options_.linear_solver_ordering != nullptr) {
    // The user's ordering does not know the scales; let Ceres choose.
    options_.linear_solver_ordering.reset();
  }
}

void ShadowLinearModelSolver::PrepareForEvaluation(bool evaluate_jacobians,
                                      bool /*new_evaluation_point*/) {
  if (!persistent_) {
    step_.ComputeAmbientDelta();
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  VLOG(2) << "PrepareForEvaluation jacobians " << evaluate_jacobians
          << " phase " << static_cast<int>(phase_.load());
  if (evaluate_jacobians) {
    // A linearisation: at the start, or at a trial the method kept. (Other
    // Jacobian evaluations, e.g. of a projected line search on a refused
    // trial, change nothing.)
    if (phase_ == Phase::kAccepted || phase_ == Phase::kStarting) {
      if (phase_ == Phase::kAccepted) ++offset_level_;
      // The models are computed block by block in Ceres' linearisation;
      // a vectorized loss's kernels first, in one batch (the method's
      // thread waits meanwhile: BlockModeler::PrepareModels).
      if (step_.modeler_ != nullptr) step_.modeler_->PrepareModels();
      phase_ = Phase::kSolving;
    }
    return;
  }
  if (phase_ != Phase::kSolving) return;  // e.g. Ceres' own final evaluation
  phase_ = Phase::kTrialReady;
  changed_.notify_all();
  changed_.wait(lock, [this] {
    return phase_ == Phase::kAccepted || phase_ == Phase::kRejected;
  });
}

void ShadowLinearModelSolver::RunSolve() {
  ceres::Solve(options_, shadow_.get(), &ceres_summary_);
  VLOG(1) << "persistent Solve ended after " << ceres_summary_.iterations.size()
          << " iterations: preprocessor "
          << ceres_summary_.preprocessor_time_in_seconds << " s, linear solver "
          << ceres_summary_.linear_solver_time_in_seconds << " s, residuals "
          << ceres_summary_.residual_evaluation_time_in_seconds
          << " s, jacobians " << ceres_summary_.jacobian_evaluation_time_in_seconds
          << " s, total " << ceres_summary_.total_time_in_seconds << " s";
  std::lock_guard<std::mutex> lock(mutex_);
  if (phase_ != Phase::kNoStep) phase_ = Phase::kEnded;
  changed_.notify_all();
}

void ShadowLinearModelSolver::SetDamping(double lambda) {
  // Ceres' LM adds clamp((JᵀJ)_kk, min_lm_diagonal, max_lm_diagonal) / radius
  // to coordinate k. The radius never changes within a Solve: every kept
  // step has relative decrease ≥ 1, which would grow it, and
  // max_trust_region_radius caps it at its initial value.
  if (step_.relative_damping_floor_ > 0.0) {
    options_.initial_trust_region_radius = 1.0 / step_.relative_damping_floor_;
    options_.min_lm_diagonal = lambda / step_.relative_damping_floor_;
    options_.max_lm_diagonal = std::numeric_limits<double>::max();
  } else {
    options_.initial_trust_region_radius = 1.0 / lambda;
    options_.min_lm_diagonal = 1.0;
    options_.max_lm_diagonal = 1.0;
  }
  options_.max_trust_region_radius =
      persistent_ ? options_.initial_trust_region_radius : 1e32;
}

StepStatus ShadowLinearModelSolver::ComputePersistent(double lambda, std::string* message) {
  if (worker_.joinable() && lambda != solve_lambda_) {
    // The damping is fixed for a Solve: end it (Ceres writes back its last
    // point) and start again from the method's current one.
    Reject();
    step_.data_->RestoreState(*step_.state_);
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (worker_.joinable() && phase_ == Phase::kTrialReady) {
    phase_ = Phase::kAccepted;  // the method kept the last trial
    changed_.notify_all();
  } else {
    SetDamping(lambda);
    solve_lambda_ = lambda;
    if (worker_.joinable()) {  // a Solve that ended by itself
      lock.unlock();
      worker_.join();
      lock.lock();
    }
    if (step_.modeler_ != nullptr && !step_.data_->jacobians_valid()) {
      // After a refused speculative trial: the Solve's first linearisation
      // needs the Jacobians at its start.
      std::string error;
      if (!step_.data_->Linearize(&error)) {
        if (message != nullptr) *message = error;
        return StepStatus::kLinearSolverFailure;
      }
    }
    // Ceres may evaluate the starting point's cost before linearising it;
    // only residual evaluations after a linearisation are trials.
    phase_ = Phase::kStarting;
    worker_ = std::thread([this] { RunSolve(); });
  }
  changed_.wait(lock, [this] {
    return phase_ == Phase::kTrialReady || phase_ == Phase::kNoStep ||
           phase_ == Phase::kEnded;
  });
  if (phase_ == Phase::kTrialReady) return StepStatus::kSuccess;
  const bool converged = phase_ == Phase::kEnded &&
                         ceres_summary_.termination_type == ceres::CONVERGENCE;
  lock.unlock();
  worker_.join();
  phase_ = Phase::kIdle;
  // Ceres found the model stationary at the linearisation point (zero
  // gradient or zero step): the step is δ = 0.
  if (converged) return StepStatus::kSuccess;
  return CeresFailure(message);
}

StepStatus ShadowLinearModelSolver::CeresFailure(std::string* message) {
  const bool failed = ceres_summary_.termination_type == ceres::FAILURE;
  if (message != nullptr) {
    *message = failed ? ceres_summary_.message
                      : "the linear solver could not compute a step";
  }
  if (failed && ceres_summary_.iterations.empty()) {
    // Not one iteration: Ceres rejected the problem before solving.
    return StepStatus::kUnsolvable;
  }
  if (failed || phase_ == Phase::kEnded) {
    // Not a refused step at a known gradient: never mistake it for δ = 0.
    refused_gradient_max_norm_ = std::numeric_limits<double>::infinity();
  }
  return StepStatus::kLinearSolverFailure;
}

StepStatus ShadowLinearModelSolver::ComputeOnce(double lambda, std::string* message) {
  if (step_.explicit_scales_) step_.scale_values_ = step_.scale_origin_;
  SetDamping(lambda);
  ceres::Solve(options_, shadow_.get(), &ceres_summary_);
  bool stepped = false;
  if (ceres_summary_.termination_type != ceres::FAILURE) {
    if (ceres_summary_.iterations.size() >= 2) {
      stepped = ceres_summary_.iterations[1].step_is_successful;
    } else {
      stepped = true;  // zero gradient: the model's minimum is δ = 0
    }
  }
  if (stepped) return StepStatus::kSuccess;
  if (ceres_summary_.iterations.empty()) return CeresFailure(message);
  refused_gradient_max_norm_ = ceres_summary_.iterations[0].gradient_max_norm;
  if (message != nullptr) {
    *message = ceres_summary_.termination_type == ceres::FAILURE
                   ? ceres_summary_.message
                   : "the linear solver could not compute a step";
  }
  return StepStatus::kLinearSolverFailure;
}

std::unique_ptr<LinearModelSolver> CreateShadowLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options) {
  return std::make_unique<ShadowLinearModelSolver>(step, problem,
                                                  solver_options);
}

}  // namespace internal
}  // namespace ceres_asker
