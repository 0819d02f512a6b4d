// The drop-in Solve(ceres::Solver::Options, …): what a program written
// against ceres::Solve gets when it swaps the call.
//
// ASKER's contribution is the graduation: it lets the scales of the
// residual blocks with a non-convex kernel trade f against h until they
// have nothing left to give. Everything that plain Levenberg–Marquardt on
// the problem's own cost does (the user's tolerances, trust-region radii,
// bounds, inner iterations, DOGLEG, non-monotonic steps, the convergence
// tests and their messages, the Summary's structure) is Ceres' own: the
// s = 0 part of the run is ceres::Solve with the user's options, and a
// problem with nothing to graduate goes to ceres::Solve untouched.
#include <algorithm>
#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ceres/iteration_callback.h"
#include "ceres_asker/internal/kernel_convexity.h"
#include "ceres_asker/internal/preconditioner_check.h"
#include "ceres_asker/solve.h"

namespace ceres_asker {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t)
      .count();
}

// One ASKER iteration as Ceres describes an iteration. A restoration moves
// only the scales: the parameters stay, so for Ceres it is an unsuccessful
// step. ASKER computes no gradient norms; those fields stay 0.
ceres::IterationSummary ToIterationSummary(const IterationRecord& r,
                                           double previous_cost) {
  ceres::IterationSummary s;
  s.iteration = r.iteration;
  s.step_is_valid = r.iteration > 0;
  s.step_is_nonmonotonic = false;
  s.step_is_successful = r.iteration == 0 || r.step_kind == StepKind::kCooperative;
  s.cost = r.cost;
  s.cost_change = r.iteration > 0 ? previous_cost - r.cost : 0.0;
  s.trust_region_radius = r.lambda > 0.0 ? 1.0 / r.lambda : 0.0;
  s.iteration_time_in_seconds = r.iteration_time_in_seconds;
  s.cumulative_time_in_seconds = r.cumulative_time_in_seconds;
  s.linear_solver_iterations = r.linear_solver_iterations;
  return s;
}

// The user's ceres::IterationCallback, called once per ASKER iteration.
class GraduationCallback final : public IterationCallback {
 public:
  explicit GraduationCallback(ceres::IterationCallback* callback)
      : callback_(callback) {}
  ceres::CallbackReturnType operator()(const IterationRecord& r) override {
    const ceres::IterationSummary s =
        ToIterationSummary(r, r.iteration == 0 ? r.cost : previous_cost_);
    previous_cost_ = r.cost;
    return (*callback_)(s);
  }

 private:
  ceres::IterationCallback* callback_;
  double previous_cost_ = 0.0;
};

// The user's ceres::IterationCallback during the s = 0 part: Ceres'
// iterations numbered on from ASKER's, and Ceres' iteration 0 (the point
// the last ASKER iteration already reported) not repeated.
//
// A SOLVER_ABORT is passed to Ceres as SOLVER_TERMINATE_SUCCESSFULLY: on an
// abort Ceres leaves the parameters where its part started, the
// graduation's end, and the drop-in leaves the best iterate of the whole
// run, as an abort in the graduation does (README, "Terminations"). The
// summary then reports the abort (aborted()).
class ContinuationCallback final : public ceres::IterationCallback {
 public:
  ContinuationCallback(ceres::IterationCallback* callback, int offset,
                       bool* aborted)
      : callback_(callback), offset_(offset), aborted_(aborted) {}
  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0) return ceres::SOLVER_CONTINUE;
    ceres::IterationSummary s = summary;
    s.iteration += offset_;
    s.cumulative_time_in_seconds += offset_time_;
    const ceres::CallbackReturnType r = (*callback_)(s);
    if (r != ceres::SOLVER_ABORT) return r;
    *aborted_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  void set_offset_time(double t) { offset_time_ = t; }

 private:
  ceres::IterationCallback* callback_;
  int offset_;
  bool* aborted_;  // shared by the part's callbacks
  double offset_time_ = 0.0;
};

// The graduation ends when kept steps leave Ψ still to this fraction of the
// user's function_tolerance (see the README for the measurements).
constexpr double kStationaryFraction = 1e-2;

// Iterations kept back from the graduation for the s = 0 part, so that it
// always has some to converge in even when the graduation runs long.
int ContinuationReserve(int max_num_iterations) {
  return std::min(10, max_num_iterations / 2);
}

// What ASKER did, in one line for the Summary's message.
std::string GraduationReport(const Summary& asker, int continuation) {
  std::ostringstream m;
  m << "ASKER graduated " << asker.num_robust_residual_blocks
    << " robust residual blocks (" << asker.num_raised_initial_scales
    << " with a raised initial scale) for " << asker.iterations.size() - 1
    << " iterations (" << asker.num_cooperative_steps << " cooperative, "
    << asker.num_restoration_steps << " restoration";
  if (asker.num_rejected_steps > 0) {
    m << ", " << asker.num_rejected_steps << " rejected";
  }
  m << " steps; h " << (asker.iterations.empty() ? 0.0 : asker.iterations[0].h)
    << " -> " << (asker.iterations.empty() ? 0.0 : asker.iterations.back().h)
    << ", Psi " << asker.initial_cost << " -> "
    << (asker.iterations.empty() ? asker.initial_cost
                                 : asker.iterations.back().best_cost)
    << "), then ceres::Solve with s = 0 for " << continuation
    << " iterations. ASKER: " << asker.message;
  return m.str();
}

}  // namespace

void Solve(const ceres::Solver::Options& solver_options,
           ceres::Problem* problem, ceres::Solver::Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  std::string why_plain;
  std::string error;
  std::string mismatch;
  if (solver_options.IsValid(&error) &&
      !internal::PreconditionerFitsLinearSolver(solver_options.linear_solver_type,
                                                solver_options.preconditioner_type,
                                                /*subset_allowed=*/true, &mismatch)) {
    // ceres::Solve would CHECK-fail on these options and end the process:
    // report them as it reports invalid options, parameters unchanged.
    *summary = ceres::Solver::Summary();
    summary->termination_type = ceres::FAILURE;
    summary->message = "preconditioner_type " + mismatch;
    return;
  }
  if (!solver_options.IsValid(&error)) {
    why_plain = "";  // ceres::Solve reports the invalid options itself
  } else if (solver_options.minimizer_type != ceres::TRUST_REGION) {
    why_plain =
        "minimizer_type is LINE_SEARCH and ASKER is a trust-region method";
  } else if (!internal::HasNonConvexKernel(*problem)) {
    why_plain = "no residual block has a non-convex loss, so there is "
                "nothing to graduate";
  }
  if (!why_plain.empty() || !error.empty()) {
    ceres::Solve(solver_options, problem, summary);
    if (!why_plain.empty()) {
      summary->message += " [ceres_asker: " + why_plain +
                          "; solved by ceres::Solve unchanged.]";
    }
    return;
  }

  // check_gradients: Ceres compares the Jacobians with numeric ones at the
  // start, before the graduation relies on them (a 0-iteration Solve does
  // exactly that and changes nothing). A mismatch ends the run as Ceres
  // ends it.
  if (solver_options.check_gradients) {
    ceres::Solver::Options check = solver_options;
    check.max_num_iterations = 0;
    check.callbacks.clear();
    ceres::Solve(check, problem, summary);
    if (summary->termination_type == ceres::FAILURE) return;
  }

  // The graduation: ASKER with its defaults, on the user's linear algebra,
  // ending where the scales have nothing left to give.
  const int budget = solver_options.max_num_iterations;
  Options options;
  options.solver_options = solver_options;
  options.max_num_iterations = budget - ContinuationReserve(budget);
  options.max_solver_time_in_seconds = solver_options.max_solver_time_in_seconds;
  options.final_irls_iterations = 0;
  options.stop_after_graduation = true;
  options.graduation_stationary_tolerance =
      kStationaryFraction * solver_options.function_tolerance;
  options.minimizer_progress_to_stdout =
      solver_options.minimizer_progress_to_stdout;
  std::vector<std::unique_ptr<GraduationCallback>> graduation_callbacks;
  for (ceres::IterationCallback* c : solver_options.callbacks) {
    graduation_callbacks.push_back(std::make_unique<GraduationCallback>(c));
    options.callbacks.push_back(graduation_callbacks.back().get());
  }
  Summary asker;
  Solve(options, problem, &asker);
  const int used = std::max(0, static_cast<int>(asker.iterations.size()) - 1);
  const double elapsed = SecondsSince(start);

  // The rest is Levenberg–Marquardt (or whatever the user configured) on Ψ
  // from ASKER's best iterate, with the iterations and time left. When
  // ASKER's own ending stands (a callback, the time limit, a failure) Ceres
  // still runs, for 0 iterations: it fills the Summary's structure.
  const bool graduation_done =
      asker.termination_type == ceres::NO_CONVERGENCE &&
      (asker.graduation_end_iteration >= 0 || used == options.max_num_iterations) &&
      elapsed < solver_options.max_solver_time_in_seconds;
  const int continuation = graduation_done ? budget - used : 0;
  ceres::Solver::Options polish = solver_options;
  polish.max_num_iterations = continuation;
  polish.max_solver_time_in_seconds =
      std::max(0.0, solver_options.max_solver_time_in_seconds - elapsed);
  std::vector<std::unique_ptr<ContinuationCallback>> continuation_callbacks;
  bool aborted = false;
  polish.callbacks.clear();
  for (ceres::IterationCallback* c : solver_options.callbacks) {
    continuation_callbacks.push_back(
        std::make_unique<ContinuationCallback>(c, used, &aborted));
    continuation_callbacks.back()->set_offset_time(elapsed);
    polish.callbacks.push_back(continuation_callbacks.back().get());
  }
  ceres::Solver::Summary ceres_part;
  ceres::Solve(polish, problem, &ceres_part);
  if (aborted) {  // as Ceres reports an abort; the problem holds the iterate
    ceres_part.termination_type = ceres::USER_FAILURE;
    ceres_part.message = "User callback returned SOLVER_ABORT.";
  }

  // One Summary, as if one solver had run: Ceres' structure, both parts'
  // iterations, counts and times.
  *summary = ceres_part;
  summary->initial_cost = asker.initial_cost;
  summary->iterations.clear();
  double previous = asker.initial_cost;
  for (const IterationRecord& r : asker.iterations) {
    summary->iterations.push_back(ToIterationSummary(r, previous));
    previous = r.cost;
  }
  for (size_t k = 1; k < ceres_part.iterations.size(); ++k) {
    ceres::IterationSummary s = ceres_part.iterations[k];
    s.iteration += used;
    s.cumulative_time_in_seconds += elapsed;
    summary->iterations.push_back(s);
  }
  if (summary->iterations.empty() && !ceres_part.iterations.empty()) {
    summary->iterations.push_back(ceres_part.iterations[0]);
  }
  summary->num_successful_steps += asker.num_cooperative_steps;
  summary->num_unsuccessful_steps +=
      asker.num_restoration_steps + asker.num_rejected_steps;
  summary->num_residual_evaluations += asker.num_residual_evaluations;
  summary->num_jacobian_evaluations += asker.num_jacobian_evaluations;
  summary->num_linear_solves += asker.num_linear_solves;
  summary->preprocessor_time_in_seconds += asker.preprocessor_time_in_seconds;
  summary->residual_evaluation_time_in_seconds +=
      asker.residual_evaluation_time_in_seconds;
  summary->jacobian_evaluation_time_in_seconds +=
      asker.jacobian_evaluation_time_in_seconds;
  summary->linear_solver_time_in_seconds += asker.linear_solver_time_in_seconds;
  summary->minimizer_time_in_seconds +=
      asker.total_time_in_seconds - asker.preprocessor_time_in_seconds;
  if (!graduation_done) {
    summary->termination_type = asker.termination_type;
    summary->message = asker.message;
  }
  summary->message += " [" + GraduationReport(asker, continuation) + "]";
  summary->total_time_in_seconds = SecondsSince(start);
}

void Solve(const ceres::GradientProblemSolver::Options& options,
           const ceres::GradientProblem& problem, double* parameters,
           ceres::GradientProblemSolver::Summary* summary) {
  ceres::Solve(options, problem, parameters, summary);
}

}  // namespace ceres_asker
