// Robust bundle adjustment of a COLMAP model with one method: ASKER or one
// of the library's baselines through ceres_asker::Solve, or plain
// ceres::Solve with the trivial loss (COLMAP's bundle_adjuster default) or
// with soft-L1 (COLMAP's incremental mapper). Shared by colmap_adjuster and
// the tests.
#ifndef CERES_ASKER_EXAMPLES_COLMAP_ADJUSTER_H_
#define CERES_ASKER_EXAMPLES_COLMAP_ADJUSTER_H_

#include <string>
#include <vector>

#include "ceres/iteration_callback.h"
#include "ceres/solver.h"
#include "ceres/types.h"
#include "ceres_asker/options.h"
#include "ceres_asker/summary.h"
#include "examples/colmap/model.h"
#include "examples/colmap/problem_builder.h"

namespace ceres_asker {
namespace colmap {

struct AdjusterOptions {
  // asker, irls, gnc, moo, ceres (ceres_asker's kCeres: ceres::Solve with
  // the smooth truncated kernel), ceres_trivial, ceres_soft_l1.
  std::string method = "asker";
  // Threshold of the smooth truncated kernel, pixels. COLMAP's mapper drops
  // observations above 4 px (filter_max_reproj_error); at τ = 8 they all lie
  // in the kernel's convex part (t < τ/√3 = 4.6 px). At τ = 4 the robust
  // optimum of a clean COLMAP model already drops observations and moves
  // cameras by 1.5° (docs/COLMAP.md).
  double tau = 8.0;
  // Scale of ceres_soft_l1's SoftLOneLoss: COLMAP's loss_function_scale.
  double soft_l1_scale = 1.0;
  int max_num_iterations = 100;
  // ASKER's s0 (Options::initial_scale); < 0 keeps the library's default 5.
  // A COLMAP model is already a good start, which s0 = 5 widens away
  // (docs/COLMAP.md measures both).
  double initial_scale = -1.0;
  // Options::initial_weight_floor; < 0 keeps the library's default (0.5).
  double initial_weight_floor = -1.0;
  bool final_phase_from_best = Options().final_phase_from_best_iterate;
  int num_threads = 1;
  // The linear solver of every method's steps. Schur solvers eliminate the
  // points first (BundleAdjustmentProblem::PointsFirstOrdering); the
  // preconditioner matters to ITERATIVE_SCHUR and CGNR only, and must be
  // one they take (ValidateAdjusterOptions checks the pair: Ceres CHECK-
  // fails on some that its IsValid lets through).
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
  bool progress = false;
  BundleAdjustmentOptions problem;
  // Not owned; called after every iteration (e.g. the Python package's
  // interrupt check): ceres_asker's methods call callbacks, ceres_trivial and
  // ceres_soft_l1 call ceres_callbacks. A callback that aborts ends the run
  // with the last iterate as the result (termination USER_FAILURE), not with
  // an error.
  std::vector<IterationCallback*> callbacks;
  std::vector<ceres::IterationCallback*> ceres_callbacks;
};

// ceres_trivial and ceres_soft_l1: run by ceres::Solve, so their report is
// AdjusterResult::ceres_summary.
bool IsPlainCeresMethod(const std::string& method);

// Checks method, tau, iterations and threads; *error names the bad one.
bool ValidateAdjusterOptions(const AdjusterOptions& options, std::string* error);

struct AdjusterResult {
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_iterations = 0;
  double seconds = 0.0;
  std::string termination;  // "CONVERGENCE: message"
  std::string report;       // the method's FullReport()
  // Per observation (IndexModel order) at the result: ‖r‖ in pixels, the
  // IRLS weight max(0, ρ′(‖r‖²)) of the method's loss (1 for the trivial
  // loss), and the outlier flag: weight 0 for the smooth truncated kernel,
  // i.e. ‖r‖ ≥ τ — the same test for every method, so flags compare.
  std::vector<double> residual_norms;
  std::vector<double> weights;
  std::vector<bool> is_flagged;
  // The method's whole report, its per-iteration trace included: summary
  // for ceres_asker's methods, ceres_summary for ceres_trivial /
  // ceres_soft_l1 (the other stays default).
  Summary summary;
  ceres::Solver::Summary ceres_summary;
};

// Adjusts *model in place. False with *error for invalid options, an
// inconsistent model or a solver that refused the problem.
bool RunAdjustment(const AdjusterOptions& options, Model* model, AdjusterResult* result,
                   std::string* error);

// Removes the flagged observations (their 2-d points lose their POINT3D_ID)
// and then every point left with fewer than two observations. is_flagged is
// in IndexModel order. Returns the number of observations removed (those of
// the deleted points included) and sets *num_points_removed.
int FilterObservations(const std::vector<bool>& is_flagged, Model* model,
                       int* num_points_removed);

}  // namespace colmap
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_COLMAP_ADJUSTER_H_
