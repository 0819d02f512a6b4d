#include "ceres_asker/solve.h"

#include <cmath>
#include <sstream>
#include <vector>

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
  // Ceres' feasibility rules: a variable block needs lower < upper (it is
  // projected onto its box), a constant one must lie inside its box.
  for (size_t j = 0; j < blocks.size(); ++j) {
    const int size = problem.ParameterBlockSize(blocks[j]);
    const bool constant = problem.IsParameterBlockConstant(blocks[j]);
    for (int k = 0; k < size; ++k) {
      const double lower = problem.GetParameterLowerBound(blocks[j], k);
      const double upper = problem.GetParameterUpperBound(blocks[j], k);
      const double value = blocks[j][k];
      const bool infeasible = constant ? (value < lower || value > upper) : !(lower < upper);
      if (infeasible) {
        std::ostringstream m;
        m.precision(17);
        m << "Parameter block " << j << " (of " << blocks.size() << ", size " << size
          << (constant ? ", constant) lies outside its bounds" : ") has an empty box")
          << " at index " << k << ": lower " << lower << ", value " << value
          << ", upper " << upper << ". The parameters are unchanged.";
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

}  // namespace

void Solve(const Options& options, ceres::Problem* problem, Summary* summary) {
  *summary = Summary();
  summary->method = options.method;
  summary->scale_handling = options.scale_handling;
  summary->damping_scaling = options.damping_scaling;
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
    case Method::kMhq:
      internal::RunMhq(options, problem, summary);
      break;
    case Method::kCeres:
      internal::RunCeres(options, problem, summary);
      break;
  }
}

}  // namespace ceres_asker
