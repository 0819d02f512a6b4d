#include "examples/pose_graph/runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <unordered_map>

#include "ceres/solver.h"
#include "ceres_asker/options.h"
#include "ceres_asker/solve.h"
#include "ceres_asker/summary.h"
#include "examples/abort_keeps_iterate.h"

namespace ceres_asker {
namespace pose_graph {

namespace {

struct MethodName {
  PoseGraphMethod method;
  const char* name;
};
constexpr MethodName kMethodNames[] = {
    {PoseGraphMethod::kAsker, "asker"},        {PoseGraphMethod::kIrls, "irls"},
    {PoseGraphMethod::kGnc, "gnc"},            {PoseGraphMethod::kMoo, "moo"},
    {PoseGraphMethod::kCeresCauchy, "ceres_cauchy"},
    {PoseGraphMethod::kCeresHuber, "ceres_huber"},
    {PoseGraphMethod::kDcs, "dcs"},            {PoseGraphMethod::kLeastSquares, "l2"},
};

Kernel KernelOf(PoseGraphMethod method) {
  switch (method) {
    case PoseGraphMethod::kCeresCauchy:
      return Kernel::kCauchy;
    case PoseGraphMethod::kCeresHuber:
      return Kernel::kHuber;
    case PoseGraphMethod::kDcs:
      return Kernel::kDcs;
    case PoseGraphMethod::kLeastSquares:
      return Kernel::kNone;
    default:
      return Kernel::kSmoothTruncated;
  }
}

bool RunsOnCeres(PoseGraphMethod method) { return KernelOf(method) != Kernel::kSmoothTruncated; }

// The linear algebra both engines share.
void SetLinearAlgebra(const RunOptions& options, PoseGraphProblem* pg, ceres::Solver::Options* s) {
  s->linear_solver_type = options.linear_solver_type;
  s->sparse_linear_algebra_library_type = options.sparse_linear_algebra_library_type;
  s->preconditioner_type = options.preconditioner_type;
  s->max_linear_solver_iterations = options.max_linear_solver_iterations;
  s->eta = options.eta;
  s->dynamic_sparsity = options.dynamic_sparsity;
  s->num_threads = options.num_threads;
  if (options.preconditioner_type == ceres::SUBSET) {
    const std::vector<ceres::ResidualBlockId> subset = pg->SubsetBlocks(options.subset_max_index_gap);
    s->residual_blocks_for_subset_preconditioner.insert(subset.begin(), subset.end());
  }
}

ceres::Solver::Options SolverOptions(const RunOptions& options, PoseGraphProblem* pg) {
  ceres::Solver::Options s;
  SetLinearAlgebra(options, pg, &s);
  s.max_num_iterations = options.max_num_iterations;
  s.max_solver_time_in_seconds = options.max_solver_time_in_seconds;
  s.minimizer_progress_to_stdout = options.progress_to_stdout;
  return s;
}

}  // namespace

const char* PoseGraphMethodToString(PoseGraphMethod method) {
  for (const MethodName& m : kMethodNames) {
    if (m.method == method) return m.name;
  }
  return "unknown";
}

Kernel MethodKernel(PoseGraphMethod method) { return KernelOf(method); }

bool StringToPoseGraphMethod(const std::string& name, PoseGraphMethod* method) {
  for (const MethodName& m : kMethodNames) {
    if (name == m.name) {
      *method = m.method;
      return true;
    }
  }
  return false;
}

bool RunMethod(const PoseGraph& graph, const Trajectory& initial, const RunOptions& options,
               RunResult* result, std::string* error) {
  if (options.subset_max_index_gap < 0) {
    *error = "RunOptions: subset_max_index_gap must be >= 0; got " +
             std::to_string(options.subset_max_index_gap);
    return false;
  }
  auto pg = PoseGraphProblem::Create(graph, initial, KernelOf(options.method),
                                     options.robust_edges, options.threshold_rule, error);
  if (pg == nullptr) return false;
  RunResult r;
  const auto start = std::chrono::steady_clock::now();
  if (RunsOnCeres(options.method)) {
    ceres::Solver::Summary& summary = r.ceres_summary;
    ceres::Solver::Options solver_options = SolverOptions(options, pg.get());
    // The caller's callbacks; an abort still leaves Ceres' best iterate.
    examples::AbortKeepsIterate callbacks(options.ceres_callbacks);
    if (!options.ceres_callbacks.empty()) solver_options.callbacks.push_back(&callbacks);
    std::string invalid;
    if (!solver_options.IsValid(&invalid)) {
      *error = "ceres::Solver::Options: " + invalid;
      return false;
    }
    ceres::Solve(solver_options, pg->problem(), &summary);
    callbacks.Report(&summary);
    r.step_linear_solver_used = "ceres";
    r.initial_cost = summary.initial_cost;
    r.final_cost = summary.final_cost;
    r.num_iterations = static_cast<int>(summary.iterations.size()) - 1;
    for (const ceres::IterationSummary& it : summary.iterations) {
      r.linear_solver_iterations += it.linear_solver_iterations;
    }
    r.termination_type = summary.termination_type;
    r.message = summary.message;
    r.brief_report = summary.BriefReport();
    if (options.full_report) std::cout << summary.FullReport() << "\n";
    if (!summary.IsSolutionUsable() && summary.termination_type != ceres::USER_FAILURE) {
      *error = "ceres::Solve: " + summary.message;
      return false;
    }
  } else {
    Options o;
    switch (options.method) {
      case PoseGraphMethod::kIrls:
        o.method = Method::kIrls;
        break;
      case PoseGraphMethod::kGnc:
        o.method = Method::kGnc;
        break;
      case PoseGraphMethod::kMoo:
        o.method = Method::kLmMoo;
        break;
      default:
        o.method = Method::kAsker;
    }
    if (options.asker_hold_start_width && options.asker_initial_scale < 0.0) {
      *error = "asker_hold_start_width needs asker_initial_scale >= 0";
      return false;
    }
    if (options.asker_initial_scale > 0.0) {
      o.initial_scale = options.asker_initial_scale;
    } else if (options.asker_initial_scale < 0.0) {
      const std::vector<double> norms = pg->ResidualNorms();
      double largest = 0.0;
      for (size_t e = 0; e < norms.size(); ++e) {
        if (pg->is_robust(static_cast<int>(e))) largest = std::max(largest, norms[e]);
      }
      o.initial_scale = std::max(o.initial_scale, std::sqrt(std::max(0.0, largest / pg->tau() - 1.0)));
    }
    if (options.asker_hold_start_width) {
      o.initial_scale = HeldStartWidthScale(options.threshold_rule, o.initial_scale);
    }
    r.initial_scale = o.initial_scale;
    if (options.asker_initial_weight_floor >= 0.0) {
      o.initial_weight_floor = options.asker_initial_weight_floor;
    }
    r.initial_weight_floor = o.initial_weight_floor;
    o.final_phase_from_best_iterate = options.asker_final_phase_from_best;
    o.max_num_iterations = options.max_num_iterations;
    o.max_solver_time_in_seconds = options.max_solver_time_in_seconds;
    o.minimizer_progress_to_stdout = options.progress_to_stdout;
    SetLinearAlgebra(options, pg.get(), &o.solver_options);
    o.step_linear_solver = options.step_linear_solver;
    o.callbacks = options.callbacks;
    std::string invalid;
    if (!o.IsValid(&invalid)) {
      *error = "ceres_asker::Options: " + invalid;
      return false;
    }
    Summary& summary = r.summary;
    Solve(o, pg->problem(), &summary);
    r.initial_cost = summary.initial_cost;
    r.final_cost = summary.final_cost;
    r.num_iterations = static_cast<int>(summary.iterations.size()) - 1;
    r.linear_solver_iterations = summary.num_linear_solver_iterations;
    r.termination_type = summary.termination_type;
    r.message = summary.message;
    r.brief_report = summary.BriefReport();
    r.step_linear_solver_used = StepLinearSolverToString(summary.step_linear_solver_used);
    if (options.full_report) std::cout << summary.FullReport() << "\n";
    if (!summary.IsSolutionUsable() && summary.termination_type != ceres::USER_FAILURE) {
      *error = "ceres_asker::Solve: " + summary.message;
      return false;
    }
    std::unordered_map<ceres::ResidualBlockId, double> weights;
    for (const RobustBlockState& b : summary.robust_blocks) weights[b.residual_block_id] = b.weight;
    r.accepted.assign(graph.edges.size(), true);
    for (size_t e = 0; e < graph.edges.size(); ++e) {
      const auto it = weights.find(pg->residual_blocks()[e]);
      if (it != weights.end()) r.accepted[e] = it->second > 0.0;
    }
  }
  r.time_in_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.estimate = pg->CurrentTrajectory();
  r.residual_norms = pg->ResidualNorms();
  if (r.accepted.empty()) {
    r.accepted.assign(graph.edges.size(), true);
    for (size_t e = 0; e < graph.edges.size(); ++e) {
      const bool robust = options.robust_edges == RobustEdges::kAll || !graph.edges[e].is_odometry;
      if (robust) r.accepted[e] = r.residual_norms[e] < pg->tau();
    }
  }
  *result = std::move(r);
  return true;
}

double EvaluateCost(const PoseGraph& graph, const Trajectory& trajectory, Kernel kernel,
                    RobustEdges robust_edges, ThresholdRule rule) {
  std::string error;
  auto pg = PoseGraphProblem::Create(graph, trajectory, kernel, robust_edges, rule, &error);
  if (pg == nullptr) return -1.0;
  double cost = 0.0;
  if (!pg->problem()->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr,
                               nullptr)) {
    return -1.0;
  }
  return cost;
}

}  // namespace pose_graph
}  // namespace ceres_asker
