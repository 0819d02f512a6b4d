// One robust pose-graph method on a graph, from a given start: the methods of
// ceres_asker (ASKER, IRLS, GNC, LM-MOO, all with the smooth truncated kernel
// at the χ² threshold) through ceres_asker::Solve, and the Ceres users'
// choices (Cauchy, Huber, DCS, or plain least squares) through ceres::Solve.
// Every method gets the same problem, linear solver, threads and iteration
// budget.
#ifndef CERES_ASKER_EXAMPLES_POSE_GRAPH_RUNNER_H_
#define CERES_ASKER_EXAMPLES_POSE_GRAPH_RUNNER_H_

#include <string>
#include <vector>

#include "ceres/types.h"
#include "ceres/solver.h"
#include "ceres_asker/options.h"
#include "ceres_asker/summary.h"
#include "examples/pose_graph/pose_graph.h"
#include "examples/pose_graph/problem_builder.h"

namespace ceres_asker {
namespace pose_graph {

enum class PoseGraphMethod {
  kAsker,
  kIrls,
  kGnc,
  kMoo,
  kCeresCauchy,
  kCeresHuber,
  kDcs,
  kLeastSquares,  // plain Levenberg–Marquardt, no kernel: the reference
};

const char* PoseGraphMethodToString(PoseGraphMethod method);
// "asker", "irls", "gnc", "moo", "ceres_cauchy", "ceres_huber", "dcs", "l2".
bool StringToPoseGraphMethod(const std::string& name, PoseGraphMethod* method);
// The kernel the method puts on the robust edges (kNone for l2).
Kernel MethodKernel(PoseGraphMethod method);

struct RunOptions {
  PoseGraphMethod method = PoseGraphMethod::kAsker;
  RobustEdges robust_edges = RobustEdges::kLoopClosures;
  // The linear algebra of every step (docs/POSE_GRAPH.md, "Linear solver
  // for large graphs", for what was measured). With CGNR and
  // preconditioner SUBSET the subset is the odometry edges (a chain, whose
  // normal matrix a sparse Cholesky factors without fill-in) and the edges
  // spanning at most subset_max_index_gap poses (PoseGraphProblem::SubsetBlocks).
  ceres::LinearSolverType linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  ceres::SparseLinearAlgebraLibraryType sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  ceres::PreconditionerType preconditioner_type = ceres::JACOBI;
  // Solver::Options::max_linear_solver_iterations and eta (CGNR): CG stops
  // when its residual is below eta times the right-hand side's (Ceres'
  // default 0.1).
  int max_linear_solver_iterations = 500;
  // Edges joining poses at most this far apart in the graph's order join the
  // odometry in the SUBSET preconditioner; 1 keeps the chain alone. 100:
  // docs/POSE_GRAPH.md, "Local edges in the SUBSET preconditioner".
  int subset_max_index_gap = 100;
  double eta = 0.1;
  // Solver::Options::dynamic_sparsity (SPARSE_NORMAL_CHOLESKY): the
  // factorisation's pattern is recomputed every iteration from the entries
  // that are not exactly zero, so a block whose kernel weight is 0 (the
  // truncated kernel past τ) adds no fill-in.
  bool dynamic_sparsity = false;
  // ceres_asker's methods: Options::step_linear_solver (the library's
  // default, kNative, falls back to kCeres where it does not apply).
  StepLinearSolver step_linear_solver = StepLinearSolver::kNative;
  // The kernel threshold's rule (problem_builder.h).
  ThresholdRule threshold_rule = ThresholdRule::kChiSquare99;
  int num_threads = 1;
  int max_num_iterations = 100;
  double max_solver_time_in_seconds = 1e9;
  // ASKER's s₀ (Options::initial_scale); 0 keeps the library's default. A
  // negative value asks for the rule measured in docs/POSE_GRAPH.md: s₀ such
  // that the widened threshold (1 + s₀²)·τ reaches the largest whitened
  // residual of a robust edge at the start, and never below the default.
  double asker_initial_scale = 0.0;
  // ASKER: lower s₀ so that the graduation's start width (1 + s₀²)·τ under
  // threshold_rule equals the χ² rule's at the s₀ asked for above (the
  // library's default when asker_initial_scale is 0):
  // HeldStartWidthScale(threshold_rule, s₀) in problem_builder.h. A wider τ
  // then changes the end of the graduation only, not its start. Not with a
  // negative asker_initial_scale (that rule sets the start from the data).
  bool asker_hold_start_width = false;
  // ASKER's Options::initial_weight_floor; negative keeps the library's
  // default (½). Measured on M3500 and on intel at 90 % in
  // docs/POSE_GRAPH.md ("Targets of the issue"): a trade-off, kept at ½.
  double asker_initial_weight_floor = -1.0;
  bool asker_final_phase_from_best = Options().final_phase_from_best_iterate;
  bool progress_to_stdout = false;
  // Print the solver's full report to stdout.
  bool full_report = false;
  // Not owned; called after every iteration: ceres_asker's methods call
  // callbacks, the Ceres baselines ceres_callbacks (e.g. an interrupt
  // check). A callback that aborts ends the run with its iterate as the
  // result (termination USER_FAILURE), not with an error.
  std::vector<IterationCallback*> callbacks;
  std::vector<ceres::IterationCallback*> ceres_callbacks;
};

struct RunResult {
  Trajectory estimate;
  // The problem's own cost ½ Σ ρ(‖r‖²) at the start and at the result (with
  // the method's kernel).
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_iterations = 0;
  // Linear-solver iterations of the whole run (CG iterations under CGNR).
  int linear_solver_iterations = 0;
  ceres::TerminationType termination_type = ceres::FAILURE;
  std::string message;
  std::string brief_report;
  double time_in_seconds = 0.0;
  // ceres_asker's methods: what solved the steps (Summary's
  // step_linear_solver_used), "ceres" for the Ceres baselines.
  std::string step_linear_solver_used;
  // ceres_asker's methods: the Options::initial_scale (s₀) they ran with.
  double initial_scale = 0.0;
  // ... and the Options::initial_weight_floor they ran with (only ASKER
  // reads it; reported for every library method, as initial_scale is).
  double initial_weight_floor = 0.0;
  // Per edge: kept as an inlier. For ceres_asker's methods a robust edge is
  // kept when its final IRLS weight (Summary::robust_blocks[k].weight) is
  // > 0, i.e. ‖r‖ < τ; for the Ceres baselines, whose Summary has no weights,
  // by the same test on ‖r‖. Plain edges are always kept.
  std::vector<bool> accepted;
  std::vector<double> residual_norms;
  // The whole report of the run: summary for ceres_asker's methods,
  // ceres_summary for the Ceres baselines (the other stays default).
  Summary summary;
  ceres::Solver::Summary ceres_summary;
};

bool RunMethod(const PoseGraph& graph, const Trajectory& initial, const RunOptions& options,
               RunResult* result, std::string* error);

// ½ Σ ρ(‖r‖²) of the graph at `trajectory` with `kernel` on the robust edges:
// the yardstick to compare methods whose own kernels differ (e.g. ASKER's
// result and Cauchy's under the smooth truncated kernel), with τ from `rule`.
// −1 on failure.
double EvaluateCost(const PoseGraph& graph, const Trajectory& trajectory, Kernel kernel,
                    RobustEdges robust_edges,
                    ThresholdRule rule = ThresholdRule::kChiSquare99);

}  // namespace pose_graph
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_POSE_GRAPH_RUNNER_H_
