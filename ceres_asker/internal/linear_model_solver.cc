// The choice of the way a step is solved (linear_model_solver.h).
#include "ceres_asker/internal/linear_model_solver.h"

#include "ceres_asker/internal/step_solver.h"
#include "glog/logging.h"

namespace ceres_asker {
namespace internal {
namespace {

// Whether the linear solver and preconditioner have a native version.
bool NativeApplies(const ceres::Solver::Options& options) {
  // Ceres re-derives the factorisation's pattern from each Jacobian's
  // non-zeros (exact zeros of blocks a truncated kernel gave up on); the
  // native solvers keep the structural pattern, so Ceres does these.
  if (options.dynamic_sparsity) return false;
  switch (options.linear_solver_type) {
    case ceres::SPARSE_SCHUR:
    case ceres::DENSE_SCHUR:
    case ceres::SPARSE_NORMAL_CHOLESKY:
    case ceres::DENSE_NORMAL_CHOLESKY:
      return true;
    case ceres::ITERATIVE_SCHUR:
      // The visibility-based preconditioners are Ceres' only.
      return options.preconditioner_type == ceres::IDENTITY ||
             options.preconditioner_type == ceres::JACOBI ||
             options.preconditioner_type == ceres::SCHUR_JACOBI;
    case ceres::CGNR:
      return options.preconditioner_type == ceres::IDENTITY ||
             options.preconditioner_type == ceres::JACOBI ||
             options.preconditioner_type == ceres::SUBSET;
    default:
      return false;
  }
}

}  // namespace

std::unique_ptr<LinearModelSolver> CreateLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options, bool native) {
  // Explicit scales are extra parameter blocks the native solver does not
  // know: Ceres solves those steps.
  if (native && !step->explicit_scales() && NativeApplies(solver_options)) {
    std::string error;
    std::unique_ptr<LinearModelSolver> solver =
        CreateNativeLinearModelSolver(step, problem, solver_options, &error);
    if (solver != nullptr) return solver;
    // Ceres reports what is wrong with the structure when it solves.
    VLOG(1) << "native step solver not used: " << error;
  }
  return CreateShadowLinearModelSolver(step, problem, solver_options);
}

}  // namespace internal
}  // namespace ceres_asker
