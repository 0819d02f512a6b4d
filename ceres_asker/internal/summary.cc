#include "ceres_asker/summary.h"

#include <cstdarg>
#include <cstdio>
#include <string>

#include "ceres/types.h"

namespace ceres_asker {
namespace {

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof(buffer), format, args);
  va_end(args);
  return buffer;
}

const char* ScaleHandlingToString(ScaleHandling s) {
  return s == ScaleHandling::kEliminated ? "eliminated" : "explicit blocks";
}

}  // namespace

const char* StepKindToString(StepKind kind) {
  switch (kind) {
    case StepKind::kNone: return "none";
    case StepKind::kCooperative: return "cooperative";
    case StepKind::kRestoration: return "restoration";
    case StepKind::kIrls: return "step";
    case StepKind::kRejected: return "rejected";
  }
  return "unknown";
}

bool Summary::IsSolutionUsable() const {
  return termination_type == ceres::CONVERGENCE ||
         termination_type == ceres::NO_CONVERGENCE ||
         termination_type == ceres::USER_SUCCESS ||
         termination_type == ceres::USER_FAILURE;
}

std::string Summary::BriefReport() const {
  const int n = iterations.empty() ? 0 : static_cast<int>(iterations.size()) - 1;
  return Format(
      "ceres_asker (%s): %s, initial cost %.6e, final cost %.6e, %d "
      "iterations (%d cooperative, %d restoration), %.3f s.",
      MethodToString(method), ceres::TerminationTypeToString(termination_type),
      initial_cost, final_cost, n, num_cooperative_steps,
      num_restoration_steps, total_time_in_seconds);
}

std::string Summary::FullReport() const {
  std::string out = "\nceres_asker Solver Report\n";
  out += "-------------------------\n";
  out += Format("%-28s %s\n", "Method", MethodToString(method));
  out += Format("%-28s %d\n", "Residual blocks", num_residual_blocks);
  out += Format("%-28s %d\n", "  robust (with a loss)", num_robust_residual_blocks);
  out += Format("%-28s %d\n", "Residuals", num_residuals);
  out += Format("%-28s %d\n", "Parameter blocks", num_parameter_blocks);
  out += Format("%-28s %d\n", "Parameters", num_parameters);
  out += "\n                              Given              Used\n";
  out += Format("%-28s %-18s %s\n", "Linear solver",
                ceres::LinearSolverTypeToString(linear_solver_type_given),
                ceres::LinearSolverTypeToString(linear_solver_type_used));
  if (method != Method::kCeres) {
    out += Format("%-28s %-18s %s\n", "Step linear algebra", "",
                  StepLinearSolverToString(step_linear_solver_used));
    out += Format("%-28s %s\n", "Damping",
                  damping_scaling == DampingScaling::kIdentity
                      ? "lambda I"
                      : "lambda diag(max column norms^2)");
  }
  out += Format("%-28s %-18d %d\n", "Threads", num_threads_given,
                num_threads_used);
  if (method == Method::kAsker) {
    out += Format("%-28s %s\n", "Scales", ScaleHandlingToString(scale_handling));
  }
  out += "\nCost:\n";
  out += Format("%-28s % .6e\n", "Initial", initial_cost);
  out += Format("%-28s % .6e\n", "Final", final_cost);
  if (method == Method::kAsker) {
    out += Format("%-28s % .6e\n", "Last f", final_f);
    out += Format("%-28s % .6e\n", "Last h", final_h);
  }
  out += "\nIterations:\n";
  const int n = iterations.empty() ? 0 : static_cast<int>(iterations.size()) - 1;
  out += Format("%-28s %d\n", "Total", n);
  if (method == Method::kAsker) {
    out += Format("%-28s %d\n", "Cooperative steps", num_cooperative_steps);
    out += Format("%-28s %d\n", "Restoration steps", num_restoration_steps);
    if (num_rejected_steps > 0) {
      out += Format("%-28s %d\n", "Rejected steps (h = 0)", num_rejected_steps);
    }
    if (num_raised_initial_scales > 0) {
      out += Format("%-28s %d\n", "Raised initial scales", num_raised_initial_scales);
    }
    if (graduation_end_iteration >= 0) {
      out += Format("%-28s %d\n", "Graduation ended after", graduation_end_iteration);
      if (final_phase_start_iteration >= 0 &&
          final_phase_start_iteration != graduation_end_iteration) {
        out += Format("%-28s %d\n", "s = 0 phase started from", final_phase_start_iteration);
      }
    }
  } else {
    out += Format("%-28s %d\n", "Accepted steps", num_cooperative_steps);
    out += Format("%-28s %d\n", "Rejected steps", num_rejected_steps);
  }
  out += Format("%-28s %d\n", "Failed linear solves", num_linear_solver_failures);
  if (num_linear_solver_iterations > num_linear_solves) {
    out += Format("%-28s %d\n", "Linear solver iterations", num_linear_solver_iterations);
  }
  out += "\nTime (in seconds):\n";
  out += Format("%-28s %.4f\n", "Preprocessor", preprocessor_time_in_seconds);
  out += Format("%-28s %.4f (%d + %d)\n", "Evaluation (residual + Jacobian)",
                evaluation_time_in_seconds, num_residual_evaluations,
                num_jacobian_evaluations);
  out += Format("%-28s %.4f (%d)\n",
                step_linear_solver_used == StepLinearSolver::kNative
                    ? "Linear solves (native)"
                    : "Linear solves (ceres::Solve)",
                linear_solver_time_in_seconds, num_linear_solves);
  out += Format("%-28s %.4f\n", "Total", total_time_in_seconds);
  out += Format("\nTermination: %s (%s)\n",
                ceres::TerminationTypeToString(termination_type),
                message.c_str());
  return out;
}

}  // namespace ceres_asker
