// The ways StepSolver solves a step, behind one interface, as Ceres puts its
// linear solvers behind LinearSolver: StepSolver (step_solver.h) keeps what
// every way shares — the per-block models, the bounds, the step's
// displacements and its checks — and a LinearModelSolver computes the trial
// point from them. One file per way:
//
// - step_solver_native.cc: ceres_asker's own normal equations
//   (NormalEquationsSolver: the points eliminated, the reduced system solved
//   by CHOLMOD or by conjugate gradients), straight from the ProblemData's
//   buffers;
// - step_solver_shadow.cc: Ceres on a shadow ceres::Problem whose residual
//   blocks hold the linear model (one persistent Solve steered through its
//   EvaluationCallback, or one Solve per step with explicit scales).
//
// CreateLinearModelSolver (linear_model_solver.cc) chooses between them.
#ifndef CERES_ASKER_INTERNAL_LINEAR_MODEL_SOLVER_H_
#define CERES_ASKER_INTERNAL_LINEAR_MODEL_SOLVER_H_

#include <memory>
#include <string>

#include "ceres/problem.h"
#include "ceres/solver.h"

namespace ceres_asker {
namespace internal {

class StepSolver;

enum class StepStatus {
  kSuccess,
  // Ceres could not compute a step (e.g. the factorisation failed).
  kLinearSolverFailure,
  // The step is not finite or absurdly large.
  kInvalidStep,
  // Ceres refused the problem itself (its preprocessing failed, e.g. an
  // ordering whose first group is not an independent set): no damping can
  // help.
  kUnsolvable,
};

class LinearModelSolver {
 public:
  virtual ~LinearModelSolver() = default;

  // Solves the model StepSolver holds at the linearisation point (which
  // the parameter arrays hold on entry) with damping λ. On kSuccess the
  // parameter arrays hold the trial point and StepSolver's tangent delta
  // or ambient delta the step; otherwise StepSolver restores the point.
  virtual StepStatus Solve(double lambda, std::string* message) = 0;
  // The method keeps the trial / refuses it (the parameter arrays hold the
  // linearisation point again); Reject() also ends any Solve in progress.
  virtual void Accept() = 0;
  virtual void Reject() = 0;

  // Whether StepSolver::SetModeler's modeler is used: the linearisation
  // then computes each block's model itself.
  virtual bool takes_modeler() const = 0;
  // Whether this is ceres_asker's own solver (not Ceres on the shadow).
  virtual bool native() const = 0;
  // Linear-solver iterations of the last Solve(), as Ceres counts them.
  virtual int last_linear_solver_iterations() const = 0;
  // From the next Solve() on, damps coordinate k by λ·d_k
  // (Options::DampingScaling::kJacobianColumnNorms). False if this solver
  // cannot (Ceres' solvers on the shadow problem damp by their own rule).
  virtual bool ScaleDampingByColumnNorms() { return false; }

  // max |∇| of the model at the linearisation where the last Solve()
  // failed (∞ if not known): StepSolver takes a refused step at a
  // stationary model for δ = 0.
  double refused_gradient_max_norm() const { return refused_gradient_max_norm_; }
  // Ceres' summary of its last Solve (empty on the native path).
  const ceres::Solver::Summary& last_ceres_summary() const {
    return ceres_summary_;
  }

 protected:
  double refused_gradient_max_norm_ = 0.0;
  ceres::Solver::Summary ceres_summary_;
};

// The factory, as Ceres' LinearSolver::Create: with native (and without
// explicit scales) the native solver where it applies to solver_options'
// linear solver and the problem's structure, otherwise Ceres on the shadow
// problem. step is not owned and must outlive the result; problem is only
// read (the SUBSET preconditioner's residual blocks).
std::unique_ptr<LinearModelSolver> CreateLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options, bool native);

// The two ways (one file each), for the factory. The native one returns
// null (and says why in *error) if the structure does not suit it.
std::unique_ptr<LinearModelSolver> CreateNativeLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options, std::string* error);
std::unique_ptr<LinearModelSolver> CreateShadowLinearModelSolver(
    StepSolver* step, const ceres::Problem& problem,
    const ceres::Solver::Options& solver_options);

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_LINEAR_MODEL_SOLVER_H_
