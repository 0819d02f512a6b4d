#include "ceres_asker/internal/minimizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "ceres/loss_function.h"

namespace ceres_asker {
namespace internal {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t)
      .count();
}

}  // namespace

Minimizer::Minimizer(const Options& options, ceres::Problem* problem,
                     Summary* summary)
    : options_(options),
      problem_(problem),
      summary_(summary),
      data_(*problem, options.solver_options.num_threads),
      step_solver_(&data_, *problem, options.solver_options,
                   options.scale_handling == ScaleHandling::kExplicitBlocks &&
                       options.method == Method::kAsker,
                   options.relative_damping_floor,
                   options.step_linear_solver == StepLinearSolver::kNative),
      start_(std::chrono::steady_clock::now()) {
  summary_->num_residual_blocks =
      static_cast<int>(data_.residual_blocks().size());
  summary_->num_robust_residual_blocks = data_.num_robust();
  summary_->num_parameter_blocks = static_cast<int>(data_.parameters().size());
  summary_->num_parameters = data_.ambient_size();
  summary_->num_residuals = data_.num_residuals();
  summary_->step_linear_solver_used = step_solver_.native()
                                          ? StepLinearSolver::kNative
                                          : StepLinearSolver::kCeres;
  if (options.damping_scaling == DampingScaling::kJacobianColumnNorms &&
      !step_solver_.ScaleDampingByColumnNorms()) {
    setup_error_ =
        "Options::damping_scaling = jacobian_column_norms needs the native step "
        "solver, and this problem's steps are solved by Ceres' linear solvers "
        "(Summary::step_linear_solver_used; the native one takes "
        "SPARSE_SCHUR, DENSE_SCHUR, SPARSE_NORMAL_CHOLESKY, "
        "DENSE_NORMAL_CHOLESKY, ITERATIVE_SCHUR with IDENTITY, JACOBI or "
        "SCHUR_JACOBI, and CGNR with IDENTITY, JACOBI or SUBSET, without "
        "dynamic_sparsity).";
  }
  summary_->iterations.reserve(options.max_num_iterations + 1);
  final_scales_.assign(data_.num_robust(), 0.0);
  summary_->preprocessor_time_in_seconds = SecondsSince(start_);
}

double Minimizer::Elapsed() const { return SecondsSince(start_); }

bool Minimizer::OutOfTime() const {
  return Elapsed() > options_.max_solver_time_in_seconds;
}

void Minimizer::SetTermination(ceres::TerminationType type,
                               const std::string& message) {
  summary_->termination_type = type;
  summary_->message = message;
  terminated_ = true;
}

bool Minimizer::Linearize() {
  const auto t = std::chrono::steady_clock::now();
  std::string error;
  const bool ok = data_.Linearize(&error);
  evaluation_time_ += SecondsSince(t);
  if (!ok) SetTermination(ceres::FAILURE, "Evaluation failed: " + error);
  return ok;
}

bool Minimizer::EvaluateTrial() {
  const auto t = std::chrono::steady_clock::now();
  const bool ok =
      data_.EvaluateTrial(nullptr, step_solver_.fused() && last_trial_kept_);
  evaluation_time_ += SecondsSince(t);
  return ok;
}

bool Minimizer::EnsureJacobians() {
  return data_.jacobians_valid() || Linearize();
}

bool Minimizer::LinearizeTrial() {
  const auto t = std::chrono::steady_clock::now();
  bool ok = true;
  if (step_solver_.fused()) {
    // The trial's residuals are evaluated again with the Jacobians (the
    // same values: the evaluation is deterministic); AdoptTrialResiduals()
    // then makes them the linearisation. A failure leaves the Jacobians
    // invalid, which the restoration and the next Solve repair.
    ok = data_.trial_has_jacobians() || data_.EvaluateTrial(nullptr, true);
  } else if (!data_.Linearize(nullptr)) {
    // The buffers now hold a partial evaluation at the trial: re-linearise
    // at the current point. (The step solver does not read the parameters
    // while it waits for the decision.)
    ok = false;
    data_.RestoreState(state_);
    if (!data_.Linearize(nullptr)) {
      SetTermination(ceres::FAILURE,
                     "The linearisation point can no longer be evaluated. "
                     "The best iterate is in the problem.");
    }
  }
  evaluation_time_ += SecondsSince(t);
  return ok;
}

void Minimizer::KeepTrial() {
  step_solver_.Accept();
  // Fused: the next step is computed from the trial's Jacobians.
  if (step_solver_.fused()) data_.AdoptTrialResiduals();
  current_cost_ = data_.Cost(data_.squared_norms());
  data_.SaveState(&state_);
}

void Minimizer::RefuseTrial() {
  step_solver_.Reject();
  data_.RestoreState(state_);
}

bool Minimizer::MoveToBestIterate() {
  step_solver_.Reject();
  state_ = best_state_;
  data_.RestoreState(state_);
  if (!Linearize()) return false;
  current_cost_ = data_.Cost(data_.squared_norms());
  return true;
}

void Minimizer::FinishLmStep(bool accepted, double* lambda,
                             IterationRecord* record) {
  if (accepted) {
    record->step_kind = StepKind::kIrls;
    record->step_is_accepted = true;
    KeepTrial();
    *lambda = std::max(*lambda / 10.0, options_.irls_min_lambda);
    ++summary_->num_cooperative_steps;
  } else {
    record->step_kind = StepKind::kRejected;
    RefuseTrial();
    *lambda *= 10.0;
    ++summary_->num_rejected_steps;
  }
}

StepStatus Minimizer::ComputeStep(double lambda, std::string* message) {
  const auto t = std::chrono::steady_clock::now();
  ++summary_->num_linear_solves;
  const StepStatus status = step_solver_.Compute(
      lambda, state_, options_.max_relative_block_step, message);
  solve_time_ += SecondsSince(t);
  return status;
}

bool Minimizer::ComputeStepRaisingLambda(
    double* lambda, double increase, const std::function<void(double)>& prepare,
    IterationRecord* record) {
  std::string message;
  while (true) {
    if (prepare) prepare(*lambda);
    const StepStatus status = ComputeStep(*lambda, &message);
    const int linear_iterations = step_solver_.last_linear_solver_iterations();
    record->linear_solver_iterations += linear_iterations;
    summary_->num_linear_solver_iterations += linear_iterations;
    if (status == StepStatus::kSuccess) return true;
    if (status == StepStatus::kUnsolvable) {
      SetTermination(ceres::FAILURE,
                     "The linear solver cannot solve this problem: " + message +
                         " The best iterate is in the problem.");
      return false;
    }
    ++record->linear_solver_failures;
    ++summary_->num_linear_solver_failures;
    if (record->linear_solver_failures > options_.max_linear_solver_failures) {
      SetTermination(ceres::FAILURE,
                     "The linear solver failed " +
                         std::to_string(record->linear_solver_failures) +
                         " times in iteration " +
                         std::to_string(record->iteration) + " (last: " +
                         message + "). The best iterate is in the problem.");
      return false;
    }
    *lambda = std::min(*lambda * increase, 1e30);
  }
}

bool Minimizer::Start() {
  if (!setup_error_.empty()) {
    SetTermination(ceres::FAILURE, setup_error_ + " The parameters are unchanged.");
    return false;
  }
  data_.SaveState(&state_);
  std::string error;
  const auto t = std::chrono::steady_clock::now();
  const bool ok = data_.Linearize(&error);
  evaluation_time_ += SecondsSince(t);
  if (!ok) {
    SetTermination(ceres::FAILURE,
                   "The initial point cannot be evaluated: " + error +
                       ". The parameters are unchanged.");
    return false;
  }
  current_cost_ = data_.Cost(data_.squared_norms());
  best_cost_ = current_cost_;
  best_state_ = state_;
  summary_->initial_cost = current_cost_;
  return true;
}

bool Minimizer::EndIteration(IterationRecord* record) {
  if (record->cost < best_cost_) {
    best_cost_ = record->cost;
    best_iteration_ = record->iteration;
    data_.SaveState(&best_state_);
  }
  record->best_cost = best_cost_;
  const double now = Elapsed();
  record->cumulative_time_in_seconds = now;
  record->iteration_time_in_seconds = now - last_record_time_;
  last_record_time_ = now;
  summary_->iterations.push_back(*record);
  if (options_.minimizer_progress_to_stdout) {
    std::printf(
        "%4d %-12s cost % .6e best % .6e f % .6e h % .3e lambda %.1e "
        "ls_iter %3d filter %d  %.3fs (total %.1fs)\n",
        record->iteration, StepKindToString(record->step_kind), record->cost,
        record->best_cost, record->f, record->h, record->lambda,
        record->linear_solver_iterations, record->filter_size,
        record->iteration_time_in_seconds, record->cumulative_time_in_seconds);
    std::fflush(stdout);
  }
  for (IterationCallback* callback : options_.callbacks) {
    const ceres::CallbackReturnType r = (*callback)(*record);
    if (r == ceres::SOLVER_ABORT) {
      SetTermination(ceres::USER_FAILURE,
                     "User callback returned SOLVER_ABORT at iteration " +
                         std::to_string(record->iteration) + ".");
      return false;
    }
    if (r == ceres::SOLVER_TERMINATE_SUCCESSFULLY) {
      SetTermination(ceres::USER_SUCCESS,
                     "User callback returned SOLVER_TERMINATE_SUCCESSFULLY "
                     "at iteration " +
                         std::to_string(record->iteration) + ".");
      return false;
    }
  }
  if (OutOfTime()) {
    std::ostringstream m;
    m << "Maximum solver time reached. Elapsed: " << now
      << " s >= max_solver_time_in_seconds: "
      << options_.max_solver_time_in_seconds << " s.";
    SetTermination(ceres::NO_CONVERGENCE, m.str());
    return false;
  }
  return true;
}

void Minimizer::Run() {
  if (!Start()) {
    Finish();
    return;
  }
  Minimize();
  step_solver_.Finish();
  if (!terminated_) {
    SetTermination(ceres::NO_CONVERGENCE,
                   "Maximum number of iterations reached. Number of "
                   "iterations: " +
                       std::to_string(options_.max_num_iterations) + ".");
  }
  data_.RestoreState(best_state_);
  Finish();
}

void Minimizer::Finish() {
  summary_->evaluation_time_in_seconds = evaluation_time_;
  summary_->num_residual_evaluations = data_.num_residual_evaluations();
  summary_->num_jacobian_evaluations = data_.num_jacobian_evaluations();
  summary_->residual_evaluation_time_in_seconds =
      data_.residual_evaluation_seconds();
  summary_->jacobian_evaluation_time_in_seconds =
      data_.jacobian_evaluation_seconds();
  const ceres::Solver::Summary& last = step_solver_.last_ceres_summary();
  summary_->linear_solver_type_used =
      last.termination_type == ceres::FAILURE && last.num_residual_blocks == -1
          ? options_.solver_options.linear_solver_type
          : last.linear_solver_type_used;
  summary_->num_threads_used =
      last.num_threads_used > 0 ? last.num_threads_used
                                : options_.solver_options.num_threads;
  summary_->linear_solver_time_in_seconds = solve_time_;
  if (summary_->initial_cost >= 0.0) {
    // The returned parameters' own cost, the way Ceres computes it. With a
    // vectorized loss, from one batch of kernels instead (Ceres would call
    // Evaluate once per block), summed in block order as ProblemData::Cost
    // sums: with several threads its last bits may differ from Ceres'
    // threaded sum, and Ceres' final Evaluate (and the problem's
    // EvaluationCallback in it) does not run.
    const KernelBatch& kernels = data_.kernels();
    double cost = 0.0;
    if (!kernels.vectorized()) {
      ceres::Problem::EvaluateOptions eval;
      eval.num_threads = data_.num_threads();
      problem_->Evaluate(eval, &cost, nullptr, nullptr, nullptr);
    }
    data_.EvaluateTrial(nullptr);
    const std::vector<double>& sq = data_.trial_squared_norms();
    const double* batch = nullptr;  // the weights below come from it too
    if (kernels.vectorized()) cost = data_.Cost(sq, &batch);
    summary_->final_cost = cost;
    summary_->robust_blocks.resize(data_.num_robust());
    // ProblemData's blocks are the problem's, in GetResidualBlocks' order.
    std::vector<ceres::ResidualBlockId> ids;
    problem_->GetResidualBlocks(&ids);
    for (int k = 0; k < data_.num_robust(); ++k) {
      const ResidualBlock& b = data_.residual_blocks()[data_.robust_blocks()[k]];
      RobustBlockState& out = summary_->robust_blocks[k];
      out.residual_block_id = ids[data_.robust_blocks()[k]];
      out.scale = final_scales_[k];
      out.residual_norm = std::sqrt(sq[data_.robust_blocks()[k]]);
      double rho[3];
      if (batch != nullptr) {
        rho[1] = batch[3 * k + 1];
      } else {
        b.loss_function->Evaluate(sq[data_.robust_blocks()[k]], rho);
      }
      out.weight = std::max(0.0, rho[1]);
    }
  }
  summary_->total_time_in_seconds = Elapsed();
}

}  // namespace internal
}  // namespace ceres_asker
