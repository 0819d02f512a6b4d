#include "ceres_asker/solve.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <vector>

#include "ceres/iteration_callback.h"
#include "ceres_asker/internal/minimizer.h"

namespace ceres_asker {
namespace {

// Checks what must hold before any work; fills the summary and returns false
// if the run must not start. Returns true with *nothing_to_do set for
// problems that are valid but have nothing to optimise.
bool CheckProblem(ceres::Problem& problem, Summary* summary,
                  bool* nothing_to_do) {
  *nothing_to_do = false;
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  for (size_t j = 0; j < blocks.size(); ++j) {
    const int size = problem.ParameterBlockSize(blocks[j]);
    for (int k = 0; k < size; ++k) {
      if (!std::isfinite(blocks[j][k])) {
        std::ostringstream m;
        m << "Parameter block " << j << " (of " << blocks.size()
          << ", size " << size << ") has a non-finite value at index " << k
          << ": " << blocks[j][k] << ". The parameters are unchanged.";
        summary->termination_type = ceres::FAILURE;
        summary->message = m.str();
        return false;
      }
    }
  }
  if (problem.NumResidualBlocks() == 0) {
    summary->termination_type = ceres::CONVERGENCE;
    summary->message =
        "The problem has no residual blocks: there is nothing to optimise.";
    summary->initial_cost = summary->final_cost = 0.0;
    *nothing_to_do = true;
    return true;
  }
  bool any_free = false;
  for (double* b : blocks) {
    if (!problem.IsParameterBlockConstant(b)) any_free = true;
  }
  if (!any_free) {
    double cost = 0.0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr,
                     nullptr, nullptr);
    summary->termination_type = ceres::CONVERGENCE;
    summary->message =
        "Every parameter block is constant: there is nothing to optimise.";
    summary->initial_cost = summary->final_cost = cost;
    *nothing_to_do = true;
  }
  return true;
}

// Calls a ceres::IterationCallback with a ceres::IterationSummary made from
// an ASKER iteration record.
class CeresCallbackAdapter final : public IterationCallback {
 public:
  explicit CeresCallbackAdapter(ceres::IterationCallback* callback)
      : callback_(callback) {}
  ceres::CallbackReturnType operator()(const IterationRecord& r) override {
    const ceres::IterationSummary s =
        ToIterationSummary(r, r.iteration == 0 ? r.cost : previous_cost_);
    previous_cost_ = r.cost;
    return (*callback_)(s);
  }
  static ceres::IterationSummary ToIterationSummary(const IterationRecord& r,
                                                    double previous_cost) {
    ceres::IterationSummary s;
    s.iteration = r.iteration;
    s.step_is_valid = r.iteration > 0;
    s.step_is_successful = r.step_kind != StepKind::kRejected &&
                           r.step_kind != StepKind::kNone;
    s.cost = r.cost;
    s.cost_change = r.iteration > 0 ? previous_cost - r.cost : 0.0;
    s.trust_region_radius = r.lambda > 0.0 ? 1.0 / r.lambda : 0.0;
    s.iteration_time_in_seconds = r.iteration_time_in_seconds;
    s.cumulative_time_in_seconds = r.cumulative_time_in_seconds;
    s.linear_solver_iterations = 1;
    return s;
  }

 private:
  ceres::IterationCallback* callback_;
  double previous_cost_ = 0.0;
};

}  // namespace

void Solve(const Options& options, ceres::Problem* problem, Summary* summary) {
  *summary = Summary();
  summary->method = options.method;
  summary->scale_handling = options.scale_handling;
  summary->linear_solver_type_given = options.solver_options.linear_solver_type;
  summary->linear_solver_type_used = options.solver_options.linear_solver_type;
  summary->num_threads_given = options.solver_options.num_threads;
  summary->num_threads_used = options.solver_options.num_threads;
  std::string error;
  if (!options.IsValid(&error)) {
    summary->termination_type = ceres::FAILURE;
    summary->message = error + " The parameters are unchanged.";
    return;
  }
  bool nothing_to_do = false;
  if (!CheckProblem(*problem, summary, &nothing_to_do) || nothing_to_do) {
    return;
  }
  switch (options.method) {
    case Method::kAsker:
      internal::RunAsker(options, problem, summary);
      if (summary->num_robust_residual_blocks == 0) {
        summary->message +=
            " (No residual block has a loss function, so ASKER ran as damped "
            "Gauss-Newton with filter acceptance.)";
      }
      break;
    case Method::kIrls:
    case Method::kGnc:
    case Method::kLmMoo:
      internal::RunIrlsFamily(options, problem, summary);
      break;
    case Method::kCeres:
      internal::RunCeres(options, problem, summary);
      break;
  }
}

void Solve(const ceres::Solver::Options& solver_options,
           ceres::Problem* problem, ceres::Solver::Summary* ceres_summary) {
  Options options;
  options.solver_options = solver_options;
  options.max_num_iterations = solver_options.max_num_iterations;
  options.max_solver_time_in_seconds = solver_options.max_solver_time_in_seconds;
  options.minimizer_progress_to_stdout =
      solver_options.minimizer_progress_to_stdout;
  std::vector<std::unique_ptr<CeresCallbackAdapter>> adapters;
  for (ceres::IterationCallback* c : solver_options.callbacks) {
    adapters.push_back(std::make_unique<CeresCallbackAdapter>(c));
    options.callbacks.push_back(adapters.back().get());
  }
  Summary summary;
  Solve(options, problem, &summary);

  *ceres_summary = ceres::Solver::Summary();
  ceres_summary->minimizer_type = ceres::TRUST_REGION;
  ceres_summary->termination_type = summary.termination_type;
  ceres_summary->message = "ASKER: " + summary.message;
  ceres_summary->initial_cost = summary.initial_cost;
  ceres_summary->final_cost = summary.final_cost;
  ceres_summary->fixed_cost = 0.0;
  double previous = summary.initial_cost;
  for (const IterationRecord& r : summary.iterations) {
    ceres_summary->iterations.push_back(
        CeresCallbackAdapter::ToIterationSummary(r, previous));
    previous = r.cost;
  }
  ceres_summary->num_successful_steps =
      summary.num_cooperative_steps + summary.num_restoration_steps;
  ceres_summary->num_unsuccessful_steps = summary.num_rejected_steps;
  ceres_summary->num_residual_blocks = summary.num_residual_blocks;
  ceres_summary->num_residual_blocks_reduced = summary.num_residual_blocks;
  ceres_summary->num_parameter_blocks = summary.num_parameter_blocks;
  ceres_summary->num_parameter_blocks_reduced = summary.num_parameter_blocks;
  ceres_summary->num_parameters = summary.num_parameters;
  ceres_summary->num_parameters_reduced = summary.num_parameters;
  ceres_summary->num_residuals = summary.num_residuals;
  ceres_summary->num_residuals_reduced = summary.num_residuals;
  ceres_summary->linear_solver_type_given = solver_options.linear_solver_type;
  ceres_summary->linear_solver_type_used = summary.linear_solver_type_used;
  ceres_summary->num_threads_given = solver_options.num_threads;
  ceres_summary->num_threads_used = summary.num_threads_used;
  ceres_summary->trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  ceres_summary->total_time_in_seconds = summary.total_time_in_seconds;
  ceres_summary->preprocessor_time_in_seconds =
      summary.preprocessor_time_in_seconds;
  ceres_summary->minimizer_time_in_seconds =
      summary.total_time_in_seconds - summary.preprocessor_time_in_seconds;
  ceres_summary->jacobian_evaluation_time_in_seconds =
      summary.evaluation_time_in_seconds;
  ceres_summary->linear_solver_time_in_seconds =
      summary.linear_solver_time_in_seconds;
}

}  // namespace ceres_asker
