#include "examples/colmap/adjuster.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <unordered_map>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "ceres_asker/internal/preconditioner_check.h"
#include "examples/abort_keeps_iterate.h"

namespace ceres_asker {
namespace colmap {
namespace {

bool IsSchur(ceres::LinearSolverType type) {
  return type == ceres::SPARSE_SCHUR || type == ceres::DENSE_SCHUR ||
         type == ceres::ITERATIVE_SCHUR;
}

// The linear algebra every method shares (by default Schur elimination of
// the points).
void ConfigureLinearSolver(const AdjusterOptions& options, BundleAdjustmentProblem* ba,
                           ceres::Solver::Options* solver) {
  solver->linear_solver_type = options.linear_solver;
  solver->preconditioner_type = options.preconditioner;
  if (IsSchur(options.linear_solver)) solver->linear_solver_ordering = ba->PointsFirstOrdering();
  solver->num_threads = options.num_threads;
}

}  // namespace

bool IsPlainCeresMethod(const std::string& method) {
  return method == "ceres_trivial" || method == "ceres_soft_l1";
}

bool ValidateAdjusterOptions(const AdjusterOptions& options, std::string* error) {
  Method method;
  if (!IsPlainCeresMethod(options.method) && !StringToMethod(options.method, &method)) {
    *error = "unknown method '" + options.method +
             "' (expected asker, irls, gnc, moo, ceres, ceres_trivial or ceres_soft_l1)";
    return false;
  }
  if (!(options.tau > 0.0) || !std::isfinite(options.tau)) {
    *error = "tau must be a positive number of pixels, got " + std::to_string(options.tau);
    return false;
  }
  if (!(options.soft_l1_scale > 0.0)) {
    *error = "soft_l1_scale must be > 0, got " + std::to_string(options.soft_l1_scale);
    return false;
  }
  if (options.max_num_iterations < 0) {
    *error = "max_num_iterations must be >= 0, got " + std::to_string(options.max_num_iterations);
    return false;
  }
  if (options.num_threads < 1) {
    *error = "num_threads must be >= 1, got " + std::to_string(options.num_threads);
    return false;
  }
  std::string mismatch;
  if (!internal::PreconditionerFitsLinearSolver(options.linear_solver, options.preconditioner,
                                                /*subset_allowed=*/false, &mismatch)) {
    *error = "preconditioner " + mismatch;
    return false;
  }
  return true;
}

bool RunAdjustment(const AdjusterOptions& options, Model* model, AdjusterResult* result,
                   std::string* error) {
  if (!ValidateAdjusterOptions(options, error)) return false;
  std::unique_ptr<ceres::LossFunction> loss;
  if (options.method == "ceres_soft_l1") {
    loss = std::make_unique<ceres::SoftLOneLoss>(options.soft_l1_scale);
  } else if (options.method != "ceres_trivial") {
    loss = std::make_unique<SmoothTruncatedLoss>(options.tau);
  }
  std::unique_ptr<BundleAdjustmentProblem> ba =
      BundleAdjustmentProblem::Create(*model, options.problem, loss.get(), error);
  if (ba == nullptr) return false;

  const auto start = std::chrono::steady_clock::now();
  if (IsPlainCeresMethod(options.method)) {
    ceres::Solver::Options solver;
    ConfigureLinearSolver(options, ba.get(), &solver);
    solver.max_num_iterations = options.max_num_iterations;
    solver.minimizer_progress_to_stdout = options.progress;
    examples::AbortKeepsIterate callbacks(options.ceres_callbacks);
    if (!options.ceres_callbacks.empty()) solver.callbacks.push_back(&callbacks);
    ceres::Solver::Summary& summary = result->ceres_summary;
    summary = ceres::Solver::Summary();
    ceres::Solve(solver, ba->problem(), &summary);
    callbacks.Report(&summary);
    if (summary.termination_type == ceres::FAILURE && summary.initial_cost < 0.0) {
      *error = summary.message;
      return false;
    }
    result->initial_cost = summary.initial_cost;
    result->final_cost = summary.final_cost;
    result->num_iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    result->termination =
        std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
        summary.message;
    result->report = summary.FullReport();
  } else {
    Options asker;
    StringToMethod(options.method, &asker.method);
    asker.max_num_iterations = options.max_num_iterations;
    if (options.initial_scale >= 0.0) asker.initial_scale = options.initial_scale;
    if (options.initial_weight_floor >= 0.0) {
      asker.initial_weight_floor = options.initial_weight_floor;
    }
    asker.final_phase_from_best_iterate = options.final_phase_from_best;
    asker.minimizer_progress_to_stdout = options.progress;
    ConfigureLinearSolver(options, ba.get(), &asker.solver_options);
    asker.callbacks = options.callbacks;
    Summary& summary = result->summary;
    summary = Summary();
    Solve(asker, ba->problem(), &summary);
    if (summary.termination_type == ceres::FAILURE && summary.initial_cost < 0.0) {
      *error = summary.message;
      return false;
    }
    result->initial_cost = summary.initial_cost;
    result->final_cost = summary.final_cost;
    result->num_iterations =
        summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
    result->termination =
        std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
        summary.message;
    result->report = summary.FullReport();
    // The final weights, per observation.
    std::unordered_map<ceres::ResidualBlockId, double> weight;
    for (const RobustBlockState& b : summary.robust_blocks) weight[b.residual_block_id] = b.weight;
    result->weights.clear();
    for (ceres::ResidualBlockId id : ba->residual_blocks()) {
      const auto it = weight.find(id);
      result->weights.push_back(it == weight.end() ? 1.0 : it->second);
    }
  }
  result->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  result->residual_norms = ba->ResidualNorms();
  if (IsPlainCeresMethod(options.method)) {
    result->weights.clear();
    for (double norm : result->residual_norms) {
      double rho[3] = {norm * norm, 1.0, 0.0};
      if (loss != nullptr) loss->Evaluate(norm * norm, rho);
      result->weights.push_back(std::max(0.0, rho[1]));
    }
  }
  result->is_flagged.clear();
  for (double norm : result->residual_norms) result->is_flagged.push_back(!(norm < options.tau));
  ba->UpdateModel(model);
  return true;
}

int FilterObservations(const std::vector<bool>& is_flagged, Model* model,
                       int* num_points_removed) {
  ModelIndex index;
  std::string error;
  if (!IndexModel(*model, &index, &error)) return 0;
  int removed = 0;
  // Drop the flagged track elements.
  std::vector<std::vector<TrackElement>> kept(model->points.size());
  for (size_t k = 0; k < index.observations.size(); ++k) {
    const Observation& o = index.observations[k];
    Image& image = model->images[o.image_index];
    if (k < is_flagged.size() && is_flagged[k]) {
      image.points2D[o.point2D_index].point3D_id = kInvalidPoint3DId;
      ++removed;
    } else {
      TrackElement e;
      e.image_id = image.image_id;
      e.point2D_idx = static_cast<uint32_t>(o.point2D_index);
      kept[o.point_index].push_back(e);
    }
  }
  // Drop the points seen fewer than twice, and unlink their 2-d points.
  std::vector<Point3D> points;
  *num_points_removed = 0;
  for (size_t j = 0; j < model->points.size(); ++j) {
    if (kept[j].size() >= 2) {
      points.push_back(model->points[j]);
      points.back().track = kept[j];
      continue;
    }
    ++*num_points_removed;
    for (const TrackElement& e : kept[j]) {
      model->images[index.image_index.at(e.image_id)].points2D[e.point2D_idx].point3D_id =
          kInvalidPoint3DId;
      ++removed;
    }
  }
  model->points = std::move(points);
  return removed;
}

}  // namespace colmap
}  // namespace ceres_asker
