/// \file
/// What a run of ceres_asker::Solve did, and what state it left the problem in.
#ifndef CERES_ASKER_SUMMARY_H_
#define CERES_ASKER_SUMMARY_H_

#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres/types.h"
#include "ceres_asker/options.h"

namespace ceres_asker {

enum class StepKind {
  kNone,          // iteration 0, or a failed iteration
  kCooperative,   // ASKER: the damped Gauss–Newton step (eq. 13) was accepted
  kRestoration,   // ASKER: the filter refused it; s moved along −s (eq. 14)
  kIrls,          // a baseline's step, accepted
  kRejected,      // a baseline's step that did not decrease its cost
};

const char* StepKindToString(StepKind kind);

/// One outer iteration. Iteration 0 describes the starting point.
struct IterationRecord {
  int iteration = 0;
  /// Ψ(θ): the problem's own cost, ½ Σ ρ_i(‖r_i‖²), at the iterate.
  double cost = 0.0;
  /// Lowest Ψ seen so far (this is what the paper's plots show).
  double best_cost = 0.0;
  /// ASKER's scaled objective f(θ, s) and constraint violation h(s) = Σ s_i².
  /// For the baselines f is the cost the method works on at this iteration
  /// (the GNC level's cost, say) and h is 0.
  double f = 0.0;
  double h = 0.0;
  StepKind step_kind = StepKind::kNone;
  /// ASKER: the cooperative step was accepted by the filter. Baselines: the
  /// step decreased the cost.
  bool step_is_accepted = false;
  /// Damping used for this iteration's linear solve, and λ_h (ASKER).
  double lambda = 0.0;
  double lambda_h = 0.0;
  /// Restoration step size γ (0 when there was none).
  double gamma = 0.0;
  int filter_size = 0;
  /// Linear solves that failed within this iteration (each raised λ).
  int linear_solver_failures = 0;
  /// Iterations of the linear solver in this iteration's solves, as Ceres
  /// counts them: conjugate gradients' for a native inexact step
  /// (ITERATIVE_SCHUR, CGNR), 1 per direct solve — and 1 per step Ceres
  /// solves on the shadow problem (step_linear_solver_used == kCeres), whose
  /// own CG count is not passed back.
  int linear_solver_iterations = 0;
  /// GNC / LM-MOO level (0 is the original kernel), −1 for the others.
  int level = -1;
  double iteration_time_in_seconds = 0.0;
  double cumulative_time_in_seconds = 0.0;
};

/// Final state of one robust residual block.
struct RobustBlockState {
  ceres::ResidualBlockId residual_block_id = nullptr;
  /// ASKER's scale s_i at the end of the run (σ_i = 1 + s_i²); 0 for the
  /// baselines.
  double scale = 0.0;
  /// IRLS weight ρ'(‖r_i‖²) at the returned parameters, clamped to ≥ 0: 1
  /// for a perfect inlier, 0 beyond a redescending kernel's threshold.
  double weight = 0.0;
  /// ‖r_i‖ at the returned parameters.
  double residual_norm = 0.0;
};

struct Summary {
  /// One line: method, termination, costs, iterations, time.
  std::string BriefReport() const;
  /// A table of what was asked for, what was used and what happened.
  std::string FullReport() const;
  /// True when the parameters in the problem are a usable result: the run
  /// ended by convergence, the iteration or time limit, or a callback's
  /// SOLVER_TERMINATE_SUCCESSFULLY / SOLVER_ABORT (the best iterate is left
  /// in the problem in every one of these cases).
  bool IsSolutionUsable() const;

  Method method = Method::kAsker;

  /// CONVERGENCE: feasible (h ≤ constraint_tolerance) and stationary.
  /// NO_CONVERGENCE: iteration or time limit; the best iterate is in the problem.
  /// USER_SUCCESS / USER_FAILURE: a callback stopped the run; the best iterate
  ///   is in the problem.
  /// FAILURE: the options were invalid, the problem could not be evaluated at
  ///   the start, or the linear solver kept failing. If the options or the
  ///   starting point were bad the parameters are untouched; otherwise the
  ///   best iterate seen is in the problem.
  ceres::TerminationType termination_type = ceres::FAILURE;
  std::string message = "ceres_asker::Solve was not called.";

  /// Ψ = ½ Σ ρ_i(‖r_i‖²) at the start and of the parameters left in the
  /// problem; final_cost equals what ceres::Problem::Evaluate reports.
  /// −1 until computed.
  double initial_cost = -1.0;
  double final_cost = -1.0;
  /// ASKER's f and h at the last iterate (not necessarily the returned one).
  double final_f = -1.0;
  double final_h = -1.0;

  std::vector<IterationRecord> iterations;
  int num_cooperative_steps = 0;
  int num_restoration_steps = 0;
  int num_rejected_steps = 0;
  int num_linear_solver_failures = 0;
  /// Passes over the user's cost functions, counted as Ceres counts them (a
  /// pass that computes Jacobians is a Jacobian evaluation), and the linear
  /// systems solved for steps (a failed solve counts too).
  int num_residual_evaluations = 0;
  int num_jacobian_evaluations = 0;
  int num_linear_solves = 0;
  /// Linear-solver iterations of all those solves (see
  /// IterationRecord::linear_solver_iterations).
  int num_linear_solver_iterations = 0;
  /// ASKER: the iteration after which every s_i was 0 for good (the
  /// graduation's end: h ≤ constraint_tolerance, a stationary graduation,
  /// or the final IRLS iterations); 0 if no block is robust, −1 if the
  /// scales never reached 0.
  int graduation_end_iteration = -1;
  /// ASKER: the iteration whose iterate the s = 0 phase started from:
  /// graduation_end_iteration, or an earlier one with a lower Ψ
  /// (Options::final_phase_from_best_iterate); −1 without an s = 0 phase.
  int final_phase_start_iteration = -1;
  /// ASKER: robust blocks that started above initial_scale
  /// (Options::initial_weight_floor).
  int num_raised_initial_scales = 0;

  int num_residual_blocks = 0;
  int num_robust_residual_blocks = 0;
  int num_parameter_blocks = 0;
  int num_parameters = 0;
  int num_residuals = 0;

  /// Per robust residual block, in the order of Problem::GetResidualBlocks.
  std::vector<RobustBlockState> robust_blocks;

  ScaleHandling scale_handling = ScaleHandling::kEliminated;
  /// Options::damping_scaling of the run.
  DampingScaling damping_scaling = DampingScaling::kIdentity;
  ceres::LinearSolverType linear_solver_type_given = ceres::SPARSE_NORMAL_CHOLESKY;
  ceres::LinearSolverType linear_solver_type_used = ceres::SPARSE_NORMAL_CHOLESKY;
  /// What solved the steps' linear systems (see Options::step_linear_solver).
  StepLinearSolver step_linear_solver_used = StepLinearSolver::kCeres;
  int num_threads_given = 1;
  int num_threads_used = 1;

  double total_time_in_seconds = -1.0;
  double preprocessor_time_in_seconds = -1.0;
  /// Evaluations of the user's cost functions (residuals, Jacobians), and
  /// the two kinds of pass apart.
  double evaluation_time_in_seconds = -1.0;
  double residual_evaluation_time_in_seconds = -1.0;
  double jacobian_evaluation_time_in_seconds = -1.0;
  /// The inner ceres::Solve calls that compute the steps.
  double linear_solver_time_in_seconds = -1.0;
};

}  // namespace ceres_asker

#endif  // CERES_ASKER_SUMMARY_H_
