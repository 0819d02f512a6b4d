// Robust pose-graph optimisation of a g2o file (or a generated graph) with
// ASKER or one of its competitors, with wrong loop closures added as the
// literature adds them, and the errors against the outlier-free optimum.
//
//   pose_graph_solver --input=intel.g2o --method=asker \
//       --outlier_fraction=0.5 --outlier_model=uniform --seed=1
//
// Every method starts from the chained odometry. The reference is plain
// Levenberg–Marquardt on the graph without added outliers from the same
// start (or --reference, a CSV this tool wrote with --write_reference). The
// last line of stdout is "RESULT {json}" with the metrics, which
// benchmarks/pose_graph_benchmark.py reads.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "ceres/types.h"
#include "ceres_asker/options.h"
#include "examples/pose_graph/chained_odometry.h"
#include "examples/pose_graph/g2o_io.h"
#include "examples/pose_graph/metrics.h"
#include "examples/pose_graph/outliers.h"
#include "examples/pose_graph/runner.h"
#include "examples/pose_graph/synthetic_graph.h"
#include "gflags/gflags.h"

DEFINE_string(input, "",
              "A g2o file (VERTEX_SE2/EDGE_SE2 or VERTEX_SE3:QUAT/EDGE_SE3:QUAT), or "
              "synthetic_2d / synthetic_3d for a generated city walk with known truth.");
DEFINE_int32(synthetic_num_poses, 400, "Poses of a generated graph.");
DEFINE_int32(synthetic_seed, 7, "Seed of a generated graph.");
DEFINE_double(synthetic_rotation_sigma_deg, 1.0,
              "Rotation noise (degrees per axis) of a generated graph's measurements.");
DEFINE_string(method, "asker", "asker, irls, gnc, moo, ceres_cauchy, ceres_huber, dcs or l2.");
DEFINE_string(robust_edges, "loop_closures",
              "loop_closures (odometry plain) or all (every edge gets the kernel).");
DEFINE_double(outlier_fraction, 0.0,
              "p in [0, 1): wrong loop closures added so that they are this fraction of all "
              "loop closures.");
DEFINE_string(outlier_model, "uniform", "uniform or plausible (see outliers.h).");
DEFINE_int32(seed, 1, "Seed of the outliers.");
DEFINE_int32(num_threads, 1, "Threads for the Jacobians and the linear solver.");
DEFINE_string(linear_solver, "sparse_normal_cholesky",
              "A ceres::LinearSolverType, e.g. sparse_normal_cholesky, sparse_schur, "
              "iterative_schur, cgnr, dense_qr.");
DEFINE_string(sparse_linear_algebra_library, "suite_sparse",
              "A ceres::SparseLinearAlgebraLibraryType: suite_sparse, eigen_sparse, cx_sparse.");
DEFINE_string(preconditioner, "subset",
              "A ceres::PreconditionerType for cgnr: subset (the default: the odometry edges "
              "and the edges spanning at most --subset_max_index_gap poses), jacobi or "
              "identity. Measured in docs/POSE_GRAPH.md: subset needs fewer iterations than "
              "jacobi.");
DEFINE_int32(subset_max_index_gap, 100,
             "SUBSET preconditioner: edges joining poses at most this many apart in the "
             "graph's order join the odometry chain in the subset (1: the chain alone). "
             "Measured in docs/POSE_GRAPH.md, \"Local edges in the SUBSET preconditioner\".");
DEFINE_int32(max_linear_solver_iterations, 500, "CGNR's iteration limit per step.");
DEFINE_double(eta, 0.01,
              "CGNR's forcing term: CG stops at a residual below eta times the right-hand "
              "side's (Ceres' Solver::Options::eta). Ceres' default 0.1 stopped M3500's "
              "Cauchy run at ATE 6.5 m instead of 0.03 m (docs/POSE_GRAPH.md).");
DEFINE_bool(dynamic_sparsity, false,
            "Ceres' dynamic_sparsity for sparse_normal_cholesky: the pattern of every "
            "factorisation leaves out exact zeros (blocks of kernel weight 0).");
DEFINE_string(step_linear_solver, "native",
              "ceres_asker's step solver: native (its own normal equations where they apply) "
              "or ceres (a shadow ceres::Problem, every Ceres linear solver).");
DEFINE_string(threshold_rule, "chi2_99",
              "The kernel threshold: chi2_99 (tau^2 = chi2_dof(0.99)), convex_chi2_99 "
              "(tau^2 = 3 chi2_dof(0.99), the 99 % quantile inside the kernel's convex region) "
              "or tls_chi2_99 (tau^2 = 2 chi2_dof(0.99): the kernel's cap tau^2/4 equals "
              "truncated least squares' chi2/2).");
DEFINE_int32(max_num_iterations, 100, "Iterations of the method.");
DEFINE_double(max_solver_time_in_seconds, 1e9, "Wall-time limit of the method.");
DEFINE_string(output, "", "Write the estimate as CSV (id,x,y,theta or id,x,y,z,qx,qy,qz,qw).");
DEFINE_string(reference, "", "The outlier-free optimum as CSV; computed when empty.");
DEFINE_string(write_reference, "", "Write the outlier-free optimum as CSV.");
DEFINE_string(write_graph, "",
              "Write the graph with the added outliers as g2o, the chained odometry as its "
              "vertices (for other solvers: the benchmark's GTSAM peer reads it).");
DEFINE_string(start, "odometry",
              "odometry (chained odometry, the default) or vertices (the file's VERTEX lines).");
DEFINE_int32(reference_iterations, 500,
             "Iterations of the plain Levenberg-Marquardt run that computes the reference.");
DEFINE_double(initial_scale, 0.0,
              "ASKER's s0: 0 = the library's default (5); a negative value = from the start's "
              "largest loop-closure residual, (1 + s0^2) tau >= max |r| (docs/POSE_GRAPH.md).");
DEFINE_bool(hold_start_width, false,
            "ASKER: lower s0 so that the graduation starts at the chi2_99 rule's width "
            "(1 + s0^2) tau whatever --threshold_rule says; s0 of the chi2_99 rule is "
            "--initial_scale (> 0) or the library's default.");
DEFINE_double(initial_weight_floor, -1.0,
              "ASKER's Options::initial_weight_floor in [0, 1); negative = the library's "
              "default (0.5). 0 starts every scale at s0 (the paper).");
DEFINE_bool(final_phase_from_best, ceres_asker::Options().final_phase_from_best_iterate,
            "ASKER's Options::final_phase_from_best_iterate (default: the library's).");
DEFINE_bool(progress, false, "Print the solver's progress.");
DEFINE_bool(full_report, false, "Print the solver's full report.");

namespace ceres_asker {
namespace pose_graph {
namespace {

int Fail(const std::string& message) {
  std::cerr << "pose_graph_solver: " << message << "\n";
  return 1;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out + "\"";
}

int Main() {
  PoseGraphMethod method;
  if (!StringToPoseGraphMethod(FLAGS_method, &method)) {
    return Fail("--method=" + FLAGS_method +
                " is not one of asker, irls, gnc, moo, ceres_cauchy, ceres_huber, dcs, l2");
  }
  OutlierModel model;
  if (!StringToOutlierModel(FLAGS_outlier_model, &model)) {
    return Fail("--outlier_model=" + FLAGS_outlier_model + " is not uniform or plausible");
  }
  if (!(FLAGS_outlier_fraction >= 0.0 && FLAGS_outlier_fraction < 1.0)) {
    return Fail("--outlier_fraction=" + std::to_string(FLAGS_outlier_fraction) +
                " is not in [0, 1)");
  }
  RobustEdges robust_edges;
  if (FLAGS_robust_edges == "loop_closures") {
    robust_edges = RobustEdges::kLoopClosures;
  } else if (FLAGS_robust_edges == "all") {
    robust_edges = RobustEdges::kAll;
  } else {
    return Fail("--robust_edges=" + FLAGS_robust_edges + " is not loop_closures or all");
  }
  RunOptions run;
  run.method = method;
  run.robust_edges = robust_edges;
  if (!ceres::StringToLinearSolverType(FLAGS_linear_solver, &run.linear_solver_type)) {
    return Fail("--linear_solver=" + FLAGS_linear_solver + " is not a ceres::LinearSolverType");
  }
  if (!ceres::StringToSparseLinearAlgebraLibraryType(FLAGS_sparse_linear_algebra_library,
                                                      &run.sparse_linear_algebra_library_type)) {
    return Fail("--sparse_linear_algebra_library=" + FLAGS_sparse_linear_algebra_library +
                " is not a ceres::SparseLinearAlgebraLibraryType");
  }
  if (!ceres::StringToPreconditionerType(FLAGS_preconditioner, &run.preconditioner_type)) {
    return Fail("--preconditioner=" + FLAGS_preconditioner + " is not a ceres::PreconditionerType");
  }
  if (FLAGS_max_linear_solver_iterations < 1) {
    return Fail("--max_linear_solver_iterations must be ≥ 1");
  }
  run.max_linear_solver_iterations = FLAGS_max_linear_solver_iterations;
  if (FLAGS_subset_max_index_gap < 0) return Fail("--subset_max_index_gap must be ≥ 0");
  run.subset_max_index_gap = FLAGS_subset_max_index_gap;
  if (!(FLAGS_eta > 0.0 && FLAGS_eta < 1.0)) return Fail("--eta must be in (0, 1)");
  run.eta = FLAGS_eta;
  run.dynamic_sparsity = FLAGS_dynamic_sparsity;
  if (FLAGS_step_linear_solver == "native") {
    run.step_linear_solver = StepLinearSolver::kNative;
  } else if (FLAGS_step_linear_solver == "ceres") {
    run.step_linear_solver = StepLinearSolver::kCeres;
  } else {
    return Fail("--step_linear_solver=" + FLAGS_step_linear_solver + " is not native or ceres");
  }
  if (!StringToThresholdRule(FLAGS_threshold_rule, &run.threshold_rule)) {
    return Fail("--threshold_rule=" + FLAGS_threshold_rule +
                " is not chi2_99, convex_chi2_99 or tls_chi2_99");
  }
  if (FLAGS_num_threads < 1) return Fail("--num_threads must be ≥ 1");
  if (FLAGS_max_num_iterations < 1) return Fail("--max_num_iterations must be ≥ 1");
  run.num_threads = FLAGS_num_threads;
  run.max_num_iterations = FLAGS_max_num_iterations;
  run.max_solver_time_in_seconds = FLAGS_max_solver_time_in_seconds;
  run.asker_initial_scale = FLAGS_initial_scale;
  if (FLAGS_hold_start_width && FLAGS_initial_scale < 0.0) {
    return Fail("--hold_start_width needs --initial_scale >= 0");
  }
  run.asker_hold_start_width = FLAGS_hold_start_width;
  run.asker_initial_weight_floor = FLAGS_initial_weight_floor;
  run.asker_final_phase_from_best = FLAGS_final_phase_from_best;
  run.progress_to_stdout = FLAGS_progress;
  run.full_report = FLAGS_full_report;

  std::string error;
  PoseGraph graph;
  if (FLAGS_input == "synthetic_2d" || FLAGS_input == "synthetic_3d") {
    SyntheticGraphOptions options;
    options.dimension = FLAGS_input == "synthetic_2d" ? 2 : 3;
    options.num_poses = FLAGS_synthetic_num_poses;
    options.seed = static_cast<unsigned>(FLAGS_synthetic_seed);
    options.rotation_sigma = FLAGS_synthetic_rotation_sigma_deg * M_PI / 180.0;
    graph = MakeSyntheticGraph(options, nullptr);
  } else if (FLAGS_input.empty()) {
    return Fail("--input is required");
  } else if (!ReadG2o(FLAGS_input, &graph, &error)) {
    return Fail(error);
  }
  Trajectory start;
  if (!ChainOdometry(graph, &start, &error)) return Fail(FLAGS_input + ": " + error);
  if (FLAGS_start == "vertices") {
    for (int k = 0; k < graph.NumPoses(); ++k) {
      if (!graph.has_vertex[k]) {
        return Fail("--start=vertices: pose id " + std::to_string(graph.ids[k]) +
                    " has no VERTEX line");
      }
    }
    start = graph.vertices;
  } else if (FLAGS_start != "odometry") {
    return Fail("--start=" + FLAGS_start + " is not odometry or vertices");
  }

  // The reference: the outlier-free optimum from the same start.
  Trajectory reference;
  double reference_cost = -1.0;
  double reference_time = 0.0;
  bool reference_converged = true;
  if (!FLAGS_reference.empty()) {
    if (!ReadTrajectoryCsv(FLAGS_reference, graph, &reference, &error)) return Fail(error);
  } else {
    RunOptions l2 = run;
    l2.method = PoseGraphMethod::kLeastSquares;
    l2.max_num_iterations = FLAGS_reference_iterations;
    l2.max_solver_time_in_seconds = 1e9;
    l2.progress_to_stdout = false;
    l2.full_report = false;
    RunResult clean;
    if (!RunMethod(graph, start, l2, &clean, &error)) return Fail("reference: " + error);
    reference_time = clean.time_in_seconds;
    reference_converged = clean.termination_type == ceres::CONVERGENCE;
    bool all_vertices = true;
    for (int k = 0; k < graph.NumPoses(); ++k) all_vertices = all_vertices && graph.has_vertex[k];
    if (!reference_converged && all_vertices) {
      // Least squares from odometry can stall far from the optimum on a badly
      // drifted graph (MITb); the file's own vertices are then the better
      // start for the reference, and the lower converged cost wins.
      RunResult from_vertices;
      if (RunMethod(graph, graph.vertices, l2, &from_vertices, &error) &&
          from_vertices.termination_type == ceres::CONVERGENCE &&
          from_vertices.final_cost < clean.final_cost) {
        std::cerr << "pose_graph_solver: the reference from odometry did not converge ("
                  << clean.message << ", cost " << clean.final_cost
                  << "); using the one from the file's vertices (cost "
                  << from_vertices.final_cost << ")\n";
        clean = from_vertices;
        reference_converged = true;
      }
    }
    reference = clean.estimate;
    reference_cost = clean.final_cost;
    if (!reference_converged) {
      std::cerr << "pose_graph_solver: warning: the reference did not converge: " << clean.message
                << "\n";
    }
  }
  if (!FLAGS_write_reference.empty() &&
      !WriteTrajectoryCsv(FLAGS_write_reference, graph, reference, &error)) {
    return Fail(error);
  }

  OutlierOptions outliers;
  outliers.fraction = FLAGS_outlier_fraction;
  outliers.model = model;
  outliers.seed = static_cast<unsigned>(FLAGS_seed);
  const int num_inlier_loop_closures = graph.NumLoopClosures();
  if (!AddOutlierLoopClosures(outliers, &graph, &error)) return Fail(error);
  if (!FLAGS_write_graph.empty() && !WriteG2o(FLAGS_write_graph, graph, start, &error)) {
    return Fail(error);
  }

  RunResult result;
  if (!RunMethod(graph, start, run, &result, &error)) return Fail(error);
  std::cout << result.brief_report << "\n";
  if (!FLAGS_output.empty() && !WriteTrajectoryCsv(FLAGS_output, graph, result.estimate, &error)) {
    return Fail(error);
  }

  const double ate = PositionRmse(result.estimate, reference);
  const double extent = Extent(reference);
  const Classification c = ClassifyLoopClosures(graph, result.accepted);
  std::ostringstream json;
  json.precision(10);
  json << "{\"input\": " << JsonString(FLAGS_input) << ", \"method\": " << JsonString(FLAGS_method)
       << ", \"robust_edges\": " << JsonString(FLAGS_robust_edges)
       << ", \"outlier_fraction\": " << FLAGS_outlier_fraction
       << ", \"outlier_model\": " << JsonString(FLAGS_outlier_model) << ", \"seed\": " << FLAGS_seed
       << ", \"dimension\": " << graph.dimension << ", \"num_poses\": " << graph.NumPoses() << ", \"num_edges\": " << graph.edges.size()
       << ", \"num_inlier_loop_closures\": " << num_inlier_loop_closures
       << ", \"num_outliers\": " << graph.NumLoopClosures() - num_inlier_loop_closures
       << ", \"start_ate\": " << PositionRmse(start, reference) << ", \"ate\": " << ate
       << ", \"rotation_rmse_deg\": " << RotationRmseDegrees(result.estimate, reference)
       << ", \"extent\": " << extent
       << ", \"success\": " << (ate <= kSuccessFraction * extent ? "true" : "false")
       << ", \"precision\": " << c.precision << ", \"recall\": " << c.recall
       << ", \"outliers_accepted\": " << c.outliers_accepted
       << ", \"inliers_rejected\": " << c.true_inliers_rejected
       << ", \"initial_cost\": " << result.initial_cost << ", \"final_cost\": " << result.final_cost
       << ", \"truncated_cost\": "
       << EvaluateCost(graph, result.estimate, Kernel::kSmoothTruncated, robust_edges)
       << ", \"own_cost_at_reference\": "
       << EvaluateCost(graph, reference, MethodKernel(method), robust_edges, run.threshold_rule)
       << ", \"reference_cost\": " << reference_cost
       << ", \"reference_converged\": " << (reference_converged ? "true" : "false")
       << ", \"iterations\": " << result.num_iterations
       << ", \"termination\": " << JsonString(ceres::TerminationTypeToString(result.termination_type))
       << ", \"message\": " << JsonString(result.message) << ", \"time\": " << result.time_in_seconds
       << ", \"num_threads\": " << FLAGS_num_threads
       << ", \"linear_solver\": " << JsonString(FLAGS_linear_solver)
       << ", \"sparse_linear_algebra_library\": "
       << JsonString(FLAGS_sparse_linear_algebra_library)
       << ", \"preconditioner\": " << JsonString(FLAGS_preconditioner)
       << ", \"subset_max_index_gap\": " << FLAGS_subset_max_index_gap
       << ", \"linear_solver_iterations\": " << result.linear_solver_iterations
       << ", \"dynamic_sparsity\": " << (FLAGS_dynamic_sparsity ? "true" : "false")
       << ", \"step_linear_solver_used\": " << JsonString(result.step_linear_solver_used)
       << ", \"threshold_rule\": " << JsonString(FLAGS_threshold_rule)
       << ", \"hold_start_width\": " << (FLAGS_hold_start_width ? "true" : "false")
       << ", \"initial_scale\": " << result.initial_scale
       << ", \"initial_weight_floor\": " << result.initial_weight_floor
       << ", \"reference_time\": " << reference_time << "}";
  std::cout << "RESULT " << json.str() << "\n";
  return 0;
}

}  // namespace
}  // namespace pose_graph
}  // namespace ceres_asker

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Robust pose-graph optimisation with ASKER and its competitors.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  return ceres_asker::pose_graph::Main();
}
