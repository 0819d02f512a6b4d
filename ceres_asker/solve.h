/// \file
/// ceres_asker::Solve: ASKER (or one of its baselines) on a ceres::Problem.
#ifndef CERES_ASKER_SOLVE_H_
#define CERES_ASKER_SOLVE_H_

#include "ceres/gradient_problem.h"
#include "ceres/gradient_problem_solver.h"
#include "ceres/problem.h"
#include "ceres/solver.h"
#include "ceres_asker/options.h"
#include "ceres_asker/summary.h"

namespace ceres_asker {

/// Minimises the problem's own cost ½ Σ ρ_i(‖r_i‖²) with the method in
/// options.method. Every residual block that has a ceres::LossFunction is
/// robust: its loss is its kernel and ASKER gives it a scale s_i. Blocks
/// without a loss are plain least squares.
///
/// The problem is not modified except for the values of its (non-constant)
/// parameter blocks, which end at the iterate with the lowest cost seen.
/// Residual blocks, parameter blocks, cost functions, losses, manifolds,
/// bounds and ownership are untouched. Cost functions are called with the
/// parameter blocks the problem holds, after the problem's
/// EvaluationCallback (if any) has been told, as ceres::Solve tells it.
///
/// Neither pointer is owned. summary must not be null.
void Solve(const Options& options, ceres::Problem* problem, Summary* summary);

/// The drop-in: replace ceres::Solve(options, &problem, &summary) by
/// ceres_asker::Solve(options, &problem, &summary). Runs ASKER with its
/// default constants; solver_options supplies the linear solver, ordering,
/// threads, max_num_iterations, the time limit, progress printing and the
/// iteration callbacks (called with one IterationSummary per ASKER
/// iteration). The Ceres summary gets costs, iterations, termination type
/// and message; its FullReport() is Ceres' own.
void Solve(const ceres::Solver::Options& solver_options,
           ceres::Problem* problem, ceres::Solver::Summary* summary);

/// ceres::Solve's other form, for a ceres::GradientProblem: such a problem
/// has no residual blocks and no losses, so there is nothing to graduate,
/// and this is ceres::Solve itself. It exists so that replacing every
/// `ceres::Solve` of a program by `ceres_asker::Solve` compiles and changes
/// nothing here.
void Solve(const ceres::GradientProblemSolver::Options& options,
           const ceres::GradientProblem& problem, double* parameters,
           ceres::GradientProblemSolver::Summary* summary);

}  // namespace ceres_asker

#endif  // CERES_ASKER_SOLVE_H_
