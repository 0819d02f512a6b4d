#include "examples/ba_runner.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "ceres/ceres.h"

namespace ceres_asker {
namespace bal {
namespace {

// Inliers at the convexity limit of the smooth truncated kernel, τ/√3:
// the paper's Table 1 counts these (asker-method.md §1).
constexpr double kConvexFraction = 0.577;

// The drop-in, as a program written against ceres::Solve calls it, its
// ceres::Solver::Summary read back into the trace the benchmarks print.
void SolveDropIn(ceres::Solver::Options solver_options, int num_iterations,
                 bool progress, ceres::Problem* problem, Summary* summary) {
  solver_options.max_num_iterations = num_iterations;
  solver_options.minimizer_progress_to_stdout = progress;
  ceres::Solver::Summary ceres_summary;
  ceres_asker::Solve(solver_options, problem, &ceres_summary);
  *summary = Summary();
  summary->termination_type = ceres_summary.termination_type;
  summary->message = ceres_summary.message;
  summary->initial_cost = ceres_summary.initial_cost;
  summary->final_cost = ceres_summary.final_cost;
  double best = ceres_summary.initial_cost;
  for (const ceres::IterationSummary& s : ceres_summary.iterations) {
    IterationRecord r;
    r.iteration = s.iteration;
    r.cost = s.cost;
    best = std::min(best, s.cost);
    r.best_cost = best;
    r.f = s.cost;
    r.step_kind = s.iteration == 0         ? StepKind::kNone
                  : s.step_is_successful ? StepKind::kCooperative
                                         : StepKind::kRejected;
    r.lambda = s.trust_region_radius > 0.0 ? 1.0 / s.trust_region_radius : 0.0;
    r.cumulative_time_in_seconds = s.cumulative_time_in_seconds;
    r.iteration_time_in_seconds = s.iteration_time_in_seconds;
    summary->iterations.push_back(r);
  }
}

}  // namespace

std::unique_ptr<ceres::LossFunction> MakeLoss(const std::string& name,
                                              double tau, std::string* error) {
  if (name == "smooth_truncated") return std::make_unique<SmoothTruncatedLoss>(tau);
  if (name == "huber") return std::make_unique<ceres::HuberLoss>(tau);
  if (name == "cauchy") return std::make_unique<ceres::CauchyLoss>(tau);
  if (name == "soft_l1") return std::make_unique<ceres::SoftLOneLoss>(tau);
  if (name == "arctan") return std::make_unique<ceres::ArctanLoss>(tau);
  if (name == "tukey") return std::make_unique<ceres::TukeyLoss>(tau);
  if (name == "none") return nullptr;
  if (error != nullptr) {
    *error = "unknown loss '" + name +
             "' (expected smooth_truncated, huber, cauchy, soft_l1, arctan, "
             "tukey or none)";
  }
  return nullptr;
}

bool ValidateRunOptions(const BaRunOptions& options, std::string* error) {
  Method method;
  if (options.method != "asker_reference" && options.method != "asker_paper" &&
      options.method != "drop_in" && !StringToMethod(options.method, &method)) {
    *error = "unknown method '" + options.method +
             "' (expected asker, asker_paper, asker_reference, drop_in, irls, "
             "gnc, moo, mhq or ceres)";
    return false;
  }
  if (!(options.tau > 0.0)) {
    *error = "tau must be > 0, got " + std::to_string(options.tau);
    return false;
  }
  if (options.loss != "none" && MakeLoss(options.loss, options.tau, error) == nullptr) {
    return false;
  }
  return true;
}

bool RunBundleAdjustment(const BaRunOptions& run, BalProblem* bal,
                         BaRunResult* result, std::string* error) {
  if (!ValidateRunOptions(run, error)) return false;
  std::unique_ptr<ceres::LossFunction> loss = MakeLoss(run.loss, run.tau, error);

  Options options = run.method == "asker_reference" ? Options::Reference()
                    : run.method == "asker_paper"   ? Options::Paper()
                                                    : Options();
  if (run.method != "asker_reference" && run.method != "asker_paper") {
    StringToMethod(run.method, &options.method);
  }
  options.max_num_iterations = run.num_iterations;
  options.gnc_levels = run.gnc_levels;
  options.minimizer_progress_to_stdout = run.progress;
  options.function_tolerance = run.function_tolerance;
  options.relative_damping_floor = run.relative_damping_floor;
  options.step_linear_solver = run.step_linear_solver;
  if (run.final_irls_iterations >= 0) options.final_irls_iterations = run.final_irls_iterations;
  if (run.half_h >= 0) options.half_h_in_step = run.half_h != 0;
  if (run.initial_lambda > 0.0) options.initial_lambda = run.initial_lambda;
  if (run.initial_weight_floor >= 0.0) {
    options.initial_weight_floor = run.initial_weight_floor;
  }
  options.final_phase_from_best_iterate = run.final_phase_from_best;
  if (run.graduation_stationary_tolerance >= 0.0) {
    options.graduation_stationary_tolerance = run.graduation_stationary_tolerance;
  }
  options.solver_options.linear_solver_type = run.linear_solver;
  options.solver_options.preconditioner_type = run.preconditioner;
  options.solver_options.num_threads = run.num_threads;
  options.solver_options.function_tolerance = run.function_tolerance;
  options.solver_options.gradient_tolerance = 0.0;
  options.solver_options.parameter_tolerance = 0.0;
  options.callbacks = run.callbacks;
  if (run.method == "drop_in" && !run.callbacks.empty()) {
    *error = "callbacks are not passed to method drop_in";
    return false;
  }

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  BuildProblem(run.camera_model, bal, loss.get(), &problem);
  if (run.fix_intrinsics && run.camera_model == CameraModel::kBal) {
    for (int i = 0; i < bal->num_cameras(); ++i) {
      problem.SetManifold(bal->mutable_camera(i),
                          new ceres::SubsetManifold(9, {6, 7, 8}));
    }
  }
  // Points first: Schur solvers eliminate them and factor the cameras.
  if (run.linear_solver == ceres::SPARSE_SCHUR ||
      run.linear_solver == ceres::DENSE_SCHUR ||
      run.linear_solver == ceres::ITERATIVE_SCHUR) {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int j = 0; j < bal->num_points(); ++j) {
      ordering->AddElementToGroup(bal->mutable_point(j), 0);
    }
    for (int i = 0; i < bal->num_cameras(); ++i) {
      ordering->AddElementToGroup(bal->mutable_camera(i), 1);
    }
    options.solver_options.linear_solver_ordering = ordering;
  }

  std::vector<double> norms;
  ComputeResidualNorms(run.camera_model, *bal, &norms);
  result->initial_inliers_convex = InlierFraction(norms, kConvexFraction * run.tau);
  result->initial_inliers = InlierFraction(norms, run.tau);

  const auto start = std::chrono::steady_clock::now();
  if (run.method == "drop_in") {
    ceres::Solver::Options solver_options = options.solver_options;
    solver_options.callbacks = run.ceres_callbacks;
    SolveDropIn(solver_options, run.num_iterations, run.progress, &problem,
                &result->summary);
  } else {
    Solve(options, &problem, &result->summary);
  }
  result->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (result->summary.termination_type == ceres::FAILURE &&
      result->summary.initial_cost < 0.0) {
    *error = result->summary.message;
    return false;
  }
  result->initial_cost = result->summary.initial_cost;
  result->final_cost = result->summary.final_cost;
  ComputeResidualNorms(run.camera_model, *bal, &norms);
  result->final_inliers_convex = InlierFraction(norms, kConvexFraction * run.tau);
  result->final_inliers = InlierFraction(norms, run.tau);
  return true;
}

bool WriteTraceCsv(const std::string& path, const Summary& summary,
                   std::string* error) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "w"),
                                             &std::fclose);
  if (file == nullptr) {
    *error = "cannot open '" + path + "' for writing";
    return false;
  }
  std::fprintf(file.get(), "iteration,seconds,cost,best_cost,f,h,step,lambda\n");
  for (const IterationRecord& r : summary.iterations) {
    std::fprintf(file.get(), "%d,%.6f,%.10g,%.10g,%.10g,%.10g,%s,%.3g\n",
                 r.iteration, r.cumulative_time_in_seconds, r.cost, r.best_cost,
                 r.f, r.h, StepKindToString(r.step_kind), r.lambda);
  }
  return true;
}

bool AppendSummaryCsv(const std::string& path, const std::string& instance,
                      const std::string& method, int num_threads,
                      const BaRunResult& result, std::string* error) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "a+"),
                                             &std::fclose);
  if (file == nullptr) {
    *error = "cannot open '" + path + "' for appending";
    return false;
  }
  std::fseek(file.get(), 0, SEEK_END);
  if (std::ftell(file.get()) == 0) {
    std::fprintf(file.get(),
                 "instance,method,cost_0,cost_10,cost_25,cost_50,cost_100,"
                 "best_cost,mean_cost,inliers_0577,inliers_1,seconds,"
                 "seconds_per_iteration,threads\n");
  }
  const std::vector<IterationRecord>& it = result.summary.iterations;
  auto at = [&](int k) {
    if (it.empty()) return result.final_cost;
    return it[std::min<size_t>(k, it.size() - 1)].best_cost;
  };
  double mean = 0.0;
  const int n = it.empty() ? 0 : static_cast<int>(it.size()) - 1;
  // Mean of best Ψ over iterations 1..100, holding the last value if the
  // run stopped early: the area under the paper's Fig. 4 curves.
  const int horizon = std::max(n, 100);
  for (int k = 1; k <= horizon; ++k) mean += at(k);
  mean /= horizon;
  std::fprintf(file.get(), "%s,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.6f,%d\n",
               instance.c_str(), method.c_str(), result.initial_cost, at(10),
               at(25), at(50), at(100), result.final_cost, mean,
               result.final_inliers_convex, result.final_inliers,
               result.seconds, n > 0 ? result.seconds / n : 0.0, num_threads);
  return true;
}

}  // namespace bal
}  // namespace ceres_asker
