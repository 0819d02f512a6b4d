// Runs one robust bundle-adjustment method on a BAL problem through
// ceres_asker and reports what the paper reports: Ψ, inlier fractions, time.
// Shared by the bundle_adjuster example and the benchmark driver.
#ifndef CERES_ASKER_EXAMPLES_BA_RUNNER_H_
#define CERES_ASKER_EXAMPLES_BA_RUNNER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres/types.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"

namespace ceres_asker {
namespace bal {

struct BaRunOptions {
  // asker (the library's defaults), asker_paper (Options::Paper()),
  // asker_reference (Options::Reference()), drop_in (the drop-in
  // Solve(ceres::Solver::Options, …) with the same solver options as
  // ceres), irls, gnc, moo, mhq, ceres.
  std::string method = "asker";
  int gnc_levels = 5;
  int num_iterations = 100;
  // smooth_truncated, huber, cauchy, soft_l1, arctan, tukey, none.
  std::string loss = "smooth_truncated";
  double tau = 1.0;
  CameraModel camera_model = CameraModel::kSsba;
  // BAL model only: hold f, k1, k2 of every camera constant.
  bool fix_intrinsics = false;
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  // For ITERATIVE_SCHUR / CGNR (Ceres' own default is JACOBI).
  ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
  int num_threads = 1;
  bool progress = false;
  // ASKER: stop early when feasible and stationary (0 = run every iteration).
  double function_tolerance = 0.0;
  // Override Options' defaults when >= 0 (for experiments).
  int final_irls_iterations = -1;
  int half_h = -1;
  double initial_lambda = -1.0;
  double initial_weight_floor = -1.0;
  bool final_phase_from_best = Options().final_phase_from_best_iterate;
  // Options::graduation_stationary_tolerance (the adaptive end of the
  // graduation when the filter stalls).
  double graduation_stationary_tolerance = -1.0;
  // See ceres_asker::Options::relative_damping_floor.
  double relative_damping_floor = 1e-8;
  // See ceres_asker::Options::step_linear_solver.
  StepLinearSolver step_linear_solver = StepLinearSolver::kNative;
  // Not owned; called after every iteration of ceres_asker::Solve (e.g. an
  // interrupt check). Not passed to the drop_in method.
  std::vector<IterationCallback*> callbacks;
  // Not owned; the drop_in method's callbacks (its ceres::Solver::Options::
  // callbacks, called in both of its parts); the other methods ignore them.
  std::vector<ceres::IterationCallback*> ceres_callbacks;
};

struct BaRunResult {
  Summary summary;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double initial_inliers_convex = 0.0;  // ‖r‖ ≤ 0.577 τ
  double initial_inliers = 0.0;         // ‖r‖ ≤ τ
  double final_inliers_convex = 0.0;
  double final_inliers = 0.0;
  double seconds = 0.0;
};

// The loss named `name` with threshold τ; null and *error set if unknown.
// "none" gives a null loss (plain least squares) and no error.
std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& name,
                                              double tau, std::string* error);

// Checks the names in options (method, loss) before any work.
bool ValidateRunOptions(const BaRunOptions& options, std::string* error);

// Builds the Ceres problem over *bal (which ends at the returned iterate)
// and runs the method. False with *error for invalid options.
bool RunBundleAdjustment(const BaRunOptions& options, BalProblem* bal,
                         BaRunResult* result, std::string* error);

// One row per iteration: iteration, seconds, cost, best_cost, f, h,
// step kind, lambda.
bool WriteTraceCsv(const std::string& path, const Summary& summary,
                   std::string* error);

// Appends one row to a summary CSV (writing the header if the file is new
// or empty): instance, method, cost_0, cost at 10/25/50/100 iterations (the
// best Ψ so far, as the paper plots it; the last value if the run stopped
// earlier), best and mean best-Ψ over the iterations, inlier fractions at
// 0.577·τ and τ, seconds, seconds per iteration, threads.
bool AppendSummaryCsv(const std::string& path, const std::string& instance,
                      const std::string& method, int num_threads,
                      const BaRunResult& result, std::string* error);

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BA_RUNNER_H_
