// The native way of solving a step (linear_model_solver.h): ceres_asker's
// own normal equations (normal_equations_solver.h) solved straight from the
// ProblemData's residuals and Jacobians, one pass over the blocks per step
// and no second copy of the Jacobian (except CGNR's and ITERATIVE_SCHUR's
// rows without an eliminated block, whose model Jacobian is kept for the
// products: normal_equations_solver.h). The trial is projected onto the
// bounds as Ceres' ParameterBlock::Plus projects it.
#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "ceres_asker/internal/normal_equations_solver.h"
#include "ceres_asker/internal/linear_model_solver.h"
#include "ceres_asker/internal/step_solver.h"

namespace ceres_asker {
namespace internal {

class NativeLinearModelSolver final : public LinearModelSolver {
 public:
  NativeLinearModelSolver(StepSolver* step,
                         std::unique_ptr<NormalEquationsSolver> equations)
      : step_(*step), equations_(std::move(equations)) {}

  StepStatus Solve(double lambda, std::string* message) override;
  void Accept() override { trial_pending_ = false; }
  void Reject() override {
    if (trial_pending_ && step_.state_ != nullptr) {
      step_.data_->RestoreState(*step_.state_);
    }
    trial_pending_ = false;
  }
  bool takes_modeler() const override { return true; }
  bool native() const override { return true; }
  bool ScaleDampingByColumnNorms() override {
    equations_->ScaleDampingByColumnNorms();
    return true;
  }
  int last_linear_solver_iterations() const override {
    return equations_->last_linear_solver_iterations();
  }

 private:
  StepSolver& step_;
  std::unique_ptr<NormalEquationsSolver> equations_;
  // Whether this solver's trial is in the parameter arrays.
  bool trial_pending_ = false;
};

StepStatus NativeLinearModelSolver::Solve(double lambda, std::string* message) {
  trial_pending_ = false;
  ProblemData* data = step_.data_;
  if (!data->jacobians_valid()) {
    // After a refused speculative trial: the parameters hold the
    // linearisation point again.
    std::string error;
    if (!data->Linearize(&error)) {
      if (message != nullptr) *message = error;
      refused_gradient_max_norm_ = std::numeric_limits<double>::infinity();
      return StepStatus::kLinearSolverFailure;
    }
  }
  double gradient_max_norm = 0.0;
  if (!equations_->Solve(step_.modeler_, &step_.models_, lambda,
                         step_.relative_damping_floor_,
                         step_.tangent_delta_.data(), &gradient_max_norm,
                         message)) {
    refused_gradient_max_norm_ = gradient_max_norm;
    return StepStatus::kLinearSolverFailure;
  }
  if (!data->SetStatePlus(*step_.state_, step_.tangent_delta_.data())) {
    if (message != nullptr) *message = "Manifold::Plus failed on the step";
    return StepStatus::kInvalidStep;
  }
  // The step's tangent and ambient displacements are recomputed from the
  // projected trial (StepSolver::FinishStep), so the scales'
  // back-substitution sees the step that was taken.
  step_.ProjectOntoBounds();
  trial_pending_ = true;
  return StepStatus::kSuccess;
}

std::unique_ptr<LinearModelSolver> CreateNativeLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& options, std::string* error) {
  const ceres::LinearSolverType type = options.linear_solver_type;
  const bool eliminate = type == ceres::SPARSE_SCHUR || type == ceres::DENSE_SCHUR ||
                         type == ceres::ITERATIVE_SCHUR;
  NormalEquationsSolver::IterativeOptions iterative;
  iterative.preconditioner = options.preconditioner_type;
  iterative.eta = options.eta;
  iterative.min_num_iterations = options.min_linear_solver_iterations;
  iterative.max_num_iterations = options.max_linear_solver_iterations;
  const bool inexact = type == ceres::ITERATIVE_SCHUR || type == ceres::CGNR;
  if (inexact && options.preconditioner_type == ceres::SUBSET) {
    // The user names residual blocks; ProblemData keeps GetResidualBlocks'
    // order, so block i is the user's i-th. Blocks not in the problem are
    // ignored, as Ceres ignores them.
    std::vector<ceres::ResidualBlockId> ids;
    problem.GetResidualBlocks(&ids);
    std::unordered_map<ceres::ResidualBlockId, int> index_of;
    index_of.reserve(ids.size());
    for (int i = 0; i < static_cast<int>(ids.size()); ++i) index_of[ids[i]] = i;
    for (ceres::ResidualBlockId id : options.residual_blocks_for_subset_preconditioner) {
      const auto it = index_of.find(id);
      if (it != index_of.end()) iterative.subset_rows.push_back(it->second);
    }
    std::sort(iterative.subset_rows.begin(), iterative.subset_rows.end());
  }
  auto equations = std::make_unique<NormalEquationsSolver>(
      step->data(), eliminate, options.linear_solver_ordering.get(),
      inexact ? &iterative : nullptr);
  if (!equations->ok()) {
    *error = equations->error();
    return nullptr;
  }
  return std::make_unique<NativeLinearModelSolver>(step, std::move(equations));
}

}  // namespace internal
}  // namespace ceres_asker
