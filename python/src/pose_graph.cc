// Pose graphs with NumPy arrays: read_g2o, write_g2o, chain_odometry,
// optimize_pose_graph and synthetic_pose_graph over the example library
// examples/pose_graph (the g2o reader, the ceres::Problem, the runner's
// methods).
//
// A graph travels as a dict of arrays (python/ceres_asker/_pose_graph.py
// documents them); poses are rows (x, y, θ) in 2-D and (x, y, z, qx, qy, qz,
// qw) in 3-D, g2o's order.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Cholesky>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/pose_graph/chained_odometry.h"
#include "examples/pose_graph/g2o_io.h"
#include "examples/pose_graph/outliers.h"
#include "examples/pose_graph/pose_graph.h"
#include "examples/pose_graph/problem_builder.h"
#include "examples/pose_graph/runner.h"
#include "examples/pose_graph/synthetic_graph.h"
#include "interrupt.h"
#include "results.h"

namespace ceres_asker_python {
namespace {

namespace pg = ceres_asker::pose_graph;
using DoubleArray =
    py::array_t<double, py::array::c_style | py::array::forcecast>;
using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;
using LongArray =
    py::array_t<int64_t, py::array::c_style | py::array::forcecast>;
using BoolArray = py::array_t<bool, py::array::c_style | py::array::forcecast>;

int PoseWidth(int dimension) { return dimension == 2 ? 3 : 7; }
int EdgeDof(int dimension) { return dimension == 2 ? 3 : 6; }

py::array_t<double> PosesArray(const pg::Trajectory& t) {
  const int w = PoseWidth(t.dimension);
  py::array_t<double> a({static_cast<py::ssize_t>(t.size()),
                         static_cast<py::ssize_t>(w)});
  double* p = a.mutable_data();
  for (int k = 0; k < t.size(); ++k, p += w) {
    if (t.dimension == 2) {
      p[0] = t.poses2d[k].p.x();
      p[1] = t.poses2d[k].p.y();
      p[2] = t.poses2d[k].theta;
    } else {
      for (int i = 0; i < 3; ++i) p[i] = t.poses3d[k].p[i];
      for (int i = 0; i < 4; ++i) p[3 + i] = t.poses3d[k].q.coeffs()[i];
    }
  }
  return a;
}

pg::Trajectory TrajectoryFromArray(int dimension, const DoubleArray& a,
                                   int num_poses, const char* name) {
  const int w = PoseWidth(dimension);
  if (a.ndim() != 2 || a.shape(0) != num_poses || a.shape(1) != w) {
    ThrowValueError(std::string("`") + name + "` must have shape (" +
                    std::to_string(num_poses) + ", " + std::to_string(w) +
                    ") for this " + std::to_string(dimension) + "-D graph");
  }
  pg::Trajectory t;
  t.dimension = dimension;
  const double* p = a.data();
  for (int k = 0; k < num_poses; ++k, p += w) {
    for (int i = 0; i < w; ++i) {
      if (!std::isfinite(p[i])) {
        ThrowValueError(std::string("`") + name + "` must be finite; row " +
                        std::to_string(k) + " is not");
      }
    }
    if (dimension == 2) {
      pg::Pose2d pose;
      pose.p = Eigen::Vector2d(p[0], p[1]);
      pose.theta = p[2];
      t.poses2d.push_back(pose);
    } else {
      pg::Pose3d pose;
      pose.p = Eigen::Vector3d(p[0], p[1], p[2]);
      pose.q.coeffs() = Eigen::Vector4d(p[3], p[4], p[5], p[6]);
      if (!(pose.q.norm() > 0.0)) {
        ThrowValueError(std::string("`") + name + "` row " +
                        std::to_string(k) + ": zero quaternion");
      }
      t.poses3d.push_back(pose);
    }
  }
  return t;
}

py::dict GraphDict(const pg::PoseGraph& g) {
  const int d = g.dimension, dof = EdgeDof(d), w = PoseWidth(d);
  const py::ssize_t ne = static_cast<py::ssize_t>(g.edges.size());
  std::vector<int64_t> ids(g.ids.begin(), g.ids.end());
  std::vector<int> from(ne), to(ne), line(ne);
  std::vector<bool> odometry(ne), outlier(ne);
  py::array_t<double> measurements({ne, static_cast<py::ssize_t>(w)});
  py::array_t<double> information(
      {ne, static_cast<py::ssize_t>(dof), static_cast<py::ssize_t>(dof)});
  double* m = measurements.mutable_data();
  double* info = information.mutable_data();
  for (py::ssize_t e = 0; e < ne; ++e) {
    const pg::Edge& edge = g.edges[e];
    from[e] = edge.from;
    to[e] = edge.to;
    line[e] = edge.line;
    odometry[e] = edge.is_odometry;
    outlier[e] = edge.is_outlier;
    double* row = m + e * w;
    if (d == 2) {
      row[0] = edge.measurement2d.p.x();
      row[1] = edge.measurement2d.p.y();
      row[2] = edge.measurement2d.theta;
    } else {
      for (int i = 0; i < 3; ++i) row[i] = edge.measurement3d.p[i];
      for (int i = 0; i < 4; ++i) row[3 + i] = edge.measurement3d.q.coeffs()[i];
    }
    for (int i = 0; i < dof; ++i) {
      for (int j = 0; j < dof; ++j) info[(e * dof + i) * dof + j] = edge.information(i, j);
    }
  }
  py::dict out;
  out["dimension"] = d;
  out["ids"] = Copy(ids);
  out["vertices"] = PosesArray(g.vertices);
  out["has_vertex"] = CopyBools(g.has_vertex);
  out["is_fixed"] = CopyBools(g.is_fixed);
  out["edge_from"] = Copy(from);
  out["edge_to"] = Copy(to);
  out["measurements"] = measurements;
  out["information"] = information;
  out["is_odometry"] = CopyBools(odometry);
  out["is_outlier"] = CopyBools(outlier);
  out["line"] = Copy(line);
  return out;
}

// The dict (GraphDict's keys) as a PoseGraph, every field checked.
pg::PoseGraph GraphFromDict(const py::dict& d) {
  pg::PoseGraph g;
  g.dimension = py::cast<int>(d["dimension"]);
  if (g.dimension != 2 && g.dimension != 3) {
    ThrowValueError("graph: dimension must be 2 or 3, got " +
                    std::to_string(g.dimension));
  }
  const int dim = g.dimension, dof = EdgeDof(dim), w = PoseWidth(dim);
  const LongArray ids = py::cast<LongArray>(d["ids"]);
  const py::ssize_t n = ids.size();
  if (ids.ndim() != 1 || n < 1) ThrowValueError("graph: `ids` must be 1-D, not empty");
  for (py::ssize_t k = 0; k < n; ++k) {
    if (k > 0 && ids.data()[k] <= ids.data()[k - 1]) {
      ThrowValueError("graph: `ids` must be strictly increasing");
    }
    g.ids.push_back(static_cast<int>(ids.data()[k]));
  }
  g.vertices = TrajectoryFromArray(dim, py::cast<DoubleArray>(d["vertices"]),
                                   static_cast<int>(n), "graph.vertices");
  auto bools = [&](const char* key, py::ssize_t size) {
    const BoolArray a = py::cast<BoolArray>(d[key]);
    if (a.ndim() != 1 || a.size() != size) {
      ThrowValueError(std::string("graph: `") + key + "` must have shape (" +
                      std::to_string(size) + ",)");
    }
    return std::vector<bool>(a.data(), a.data() + size);
  };
  g.has_vertex = bools("has_vertex", n);
  g.is_fixed = bools("is_fixed", n);
  const IntArray from = py::cast<IntArray>(d["edge_from"]);
  const py::ssize_t ne = from.size();
  const IntArray to = py::cast<IntArray>(d["edge_to"]);
  const DoubleArray m = py::cast<DoubleArray>(d["measurements"]);
  const DoubleArray info = py::cast<DoubleArray>(d["information"]);
  const std::vector<bool> odometry = bools("is_odometry", ne);
  const std::vector<bool> outlier = bools("is_outlier", ne);
  if (from.ndim() != 1 || to.ndim() != 1 || to.size() != ne) {
    ThrowValueError("graph: `edge_from` and `edge_to` must be 1-D of one length");
  }
  if (m.ndim() != 2 || m.shape(0) != ne || m.shape(1) != w) {
    ThrowValueError("graph: `measurements` must have shape (" +
                    std::to_string(ne) + ", " + std::to_string(w) + ")");
  }
  if (info.ndim() != 3 || info.shape(0) != ne || info.shape(1) != dof ||
      info.shape(2) != dof) {
    ThrowValueError("graph: `information` must have shape (" +
                    std::to_string(ne) + ", " + std::to_string(dof) + ", " +
                    std::to_string(dof) + ")");
  }
  for (py::ssize_t e = 0; e < ne; ++e) {
    pg::Edge edge;
    edge.from = from.data()[e];
    edge.to = to.data()[e];
    if (edge.from < 0 || edge.from >= n || edge.to < 0 || edge.to >= n ||
        edge.from == edge.to) {
      ThrowValueError("graph: edge " + std::to_string(e) + " joins poses " +
                      std::to_string(edge.from) + " and " +
                      std::to_string(edge.to) + " of " + std::to_string(n));
    }
    edge.is_odometry = odometry[e];
    edge.is_outlier = outlier[e];
    const double* row = m.data() + e * w;
    for (int i = 0; i < w; ++i) {
      if (!std::isfinite(row[i])) {
        ThrowValueError("graph: measurement of edge " + std::to_string(e) +
                        " is not finite");
      }
    }
    if (dim == 2) {
      edge.measurement2d.p = Eigen::Vector2d(row[0], row[1]);
      edge.measurement2d.theta = row[2];
    } else {
      edge.measurement3d.p = Eigen::Vector3d(row[0], row[1], row[2]);
      edge.measurement3d.q.coeffs() = Eigen::Vector4d(row[3], row[4], row[5], row[6]);
      if (!(edge.measurement3d.q.norm() > 0.0)) {
        ThrowValueError("graph: edge " + std::to_string(e) + ": zero quaternion");
      }
      edge.measurement3d.q.normalize();
    }
    edge.information.resize(dof, dof);
    for (int i = 0; i < dof; ++i) {
      for (int j = 0; j < dof; ++j) {
        edge.information(i, j) = info.data()[(e * dof + i) * dof + j];
      }
    }
    Eigen::LLT<Eigen::MatrixXd> llt(edge.information);
    if (!edge.information.allFinite() ||
        !edge.information.isApprox(edge.information.transpose()) ||
        llt.info() != Eigen::Success) {
      ThrowValueError("graph: the information matrix of edge " +
                      std::to_string(e) +
                      " is not symmetric positive definite");
    }
    g.edges.push_back(edge);
  }
  return g;
}

py::dict ReadG2o(const std::string& path) {
  pg::PoseGraph graph;
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = pg::ReadG2o(path, &graph, &error);
  }
  if (!ok) ThrowValueError(error);
  return GraphDict(graph);
}

void WriteG2o(const std::string& path, const py::dict& graph_dict,
              const DoubleArray& vertices) {
  const pg::PoseGraph graph = GraphFromDict(graph_dict);
  const pg::Trajectory t =
      TrajectoryFromArray(graph.dimension, vertices, graph.NumPoses(), "vertices");
  std::string error;
  if (!pg::WriteG2o(path, graph, t, &error)) ThrowValueError(error);
}

py::array_t<double> ChainOdometry(const py::dict& graph_dict) {
  const pg::PoseGraph graph = GraphFromDict(graph_dict);
  pg::Trajectory t;
  std::string error;
  if (!pg::ChainOdometry(graph, &t, &error)) ThrowValueError(error);
  return PosesArray(t);
}

// The Ceres baselines (ceres::Solve, RunResult::ceres_summary).
bool RunsOnCeres(pg::PoseGraphMethod method) {
  return method == pg::PoseGraphMethod::kCeresCauchy ||
         method == pg::PoseGraphMethod::kCeresHuber ||
         method == pg::PoseGraphMethod::kDcs ||
         method == pg::PoseGraphMethod::kLeastSquares;
}

// pose_graph::RunMethod with the interrupt check among its callbacks; the
// summary is converted afterwards, with the GIL.
bool RunInterruptible(const pg::PoseGraph& graph, const pg::Trajectory& initial,
                      const pg::RunOptions& options, InterruptCheck* check,
                      pg::RunResult* result, py::dict* summary_out,
                      std::string* error) {
  pg::RunOptions with_check = options;
  with_check.callbacks.push_back(check);
  with_check.ceres_callbacks.push_back(check);
  if (!pg::RunMethod(graph, initial, with_check, result, error)) return false;
  py::gil_scoped_acquire gil;
  // By the method, not by step_linear_solver_used: ceres_asker's methods
  // report "ceres" there too when Ceres solved their steps.
  *summary_out = RunsOnCeres(options.method) ? SummaryDict(result->ceres_summary)
                                             : SummaryDict(result->summary);
  return true;
}

py::dict OptimizePoseGraph(const py::dict& graph_dict,
                           const DoubleArray& initial_array,
                           const std::string& method,
                           const std::string& robust_edges, int max_iterations,
                           double max_time, int num_threads,
                           const std::string& linear_solver,
                           double initial_scale, bool reference,
                           const std::string& preconditioner,
                           const std::string& step_linear_solver,
                           int max_linear_solver_iterations, double eta,
                           bool dynamic_sparsity,
                           const std::string& threshold_rule,
                           py::object callback,
                           const std::string& sparse_linear_algebra_library,
                           int subset_max_index_gap) {
  const pg::PoseGraph graph = GraphFromDict(graph_dict);
  const pg::Trajectory initial = TrajectoryFromArray(
      graph.dimension, initial_array, graph.NumPoses(), "initial");
  pg::RunOptions options;
  if (!pg::StringToPoseGraphMethod(method, &options.method)) {
    ThrowValueError("`method` must be one of asker, irls, gnc, moo, "
                    "ceres_cauchy, ceres_huber, dcs, l2; got '" + method + "'");
  }
  if (robust_edges == "loop_closures") {
    options.robust_edges = pg::RobustEdges::kLoopClosures;
  } else if (robust_edges == "all") {
    options.robust_edges = pg::RobustEdges::kAll;
  } else {
    ThrowValueError("`robust_edges` must be 'loop_closures' or 'all'; got '" +
                    robust_edges + "'");
  }
  options.linear_solver_type =
      LinearSolverTypeFromName(linear_solver, "'SPARSE_NORMAL_CHOLESKY'");
  options.preconditioner_type = PreconditionerTypeFromName(preconditioner, "'JACOBI', 'SUBSET'");
  if (!pg::StringToThresholdRule(threshold_rule, &options.threshold_rule)) {
    ThrowValueError("`threshold_rule` must be 'chi2_99', 'convex_chi2_99' or 'tls_chi2_99'; "
                    "got '" + threshold_rule + "'");
  }
  if (!ceres::StringToSparseLinearAlgebraLibraryType(
          sparse_linear_algebra_library, &options.sparse_linear_algebra_library_type)) {
    ThrowValueError("`sparse_linear_algebra_library` must be a Ceres sparse library "
                    "(e.g. 'SUITE_SPARSE', 'EIGEN_SPARSE'); got '" +
                    sparse_linear_algebra_library + "'");
  }
  CheckPreconditioner(options.linear_solver_type, options.preconditioner_type,
                      /*subset=*/true);
  options.step_linear_solver = StepLinearSolverFromName(step_linear_solver);
  options.max_linear_solver_iterations = max_linear_solver_iterations;
  options.subset_max_index_gap = subset_max_index_gap;
  options.eta = eta;
  options.dynamic_sparsity = dynamic_sparsity;
  options.max_num_iterations = max_iterations;
  options.max_solver_time_in_seconds = max_time;
  options.num_threads = num_threads;
  options.asker_initial_scale = initial_scale;

  InterruptCheck check(std::move(callback));
  pg::RunResult result;
  py::dict summary;
  std::string error;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = reference ? pg::RunMethod(graph, initial, options, &result, &error)
                   : RunInterruptible(graph, initial, options, &check, &result,
                                      &summary, &error);
  }
  if (check.raised() && !check.interrupted()) check.Rethrow();
  if (!ok) ThrowValueError(error);
  if (reference) {
    summary["termination"] = ceres::TerminationTypeToString(result.termination_type);
    summary["message"] = result.message;
    summary["brief_report"] = result.brief_report;
    summary["initial_cost"] = result.initial_cost;
    summary["final_cost"] = result.final_cost;
    summary["num_iterations"] = result.num_iterations;
  }
  py::dict out;
  out["poses"] = PosesArray(result.estimate);
  out["inliers"] = CopyBools(result.accepted);
  out["residual_norms"] = Copy(result.residual_norms);
  out["tau"] = pg::InlierThreshold(graph.dimension, options.threshold_rule);
  out["step_linear_solver_used"] = result.step_linear_solver_used;
  out["cost"] = result.final_cost;
  out["initial_cost"] = result.initial_cost;
  out["time"] = result.time_in_seconds;
  out["summary"] = summary;
  out["interrupted"] = check.interrupted();
  out["stopped_by_callback"] = check.stopped_by_callback();
  return out;
}

py::tuple SyntheticGraph(int dimension, int num_poses, unsigned seed,
                         double outlier_fraction,
                         const std::string& outlier_model,
                         unsigned outlier_seed) {
  if ((dimension != 2 && dimension != 3) || num_poses < 3) {
    ThrowValueError("synthetic_pose_graph: dimension must be 2 or 3 and "
                    "num_poses >= 3");
  }
  pg::SyntheticGraphOptions o;
  o.dimension = dimension;
  o.num_poses = num_poses;
  o.seed = seed;
  pg::Trajectory truth;
  pg::PoseGraph graph = pg::MakeSyntheticGraph(o, &truth);
  pg::OutlierOptions outliers;
  outliers.fraction = outlier_fraction;
  outliers.seed = outlier_seed;
  if (!pg::StringToOutlierModel(outlier_model, &outliers.model)) {
    ThrowValueError("`outlier_model` must be 'uniform' or 'plausible'; got '" +
                    outlier_model + "'");
  }
  std::string error;
  if (outlier_fraction > 0.0 &&
      !pg::AddOutlierLoopClosures(outliers, &graph, &error)) {
    ThrowValueError(error);
  }
  return py::make_tuple(GraphDict(graph), PosesArray(truth));
}

}  // namespace

void RegisterPoseGraph(py::module_& m) {
  m.def("read_g2o", &ReadG2o, py::arg("path"));
  m.def("write_g2o", &WriteG2o, py::arg("path"), py::arg("graph"),
        py::arg("vertices"));
  m.def("chain_odometry", &ChainOdometry, py::arg("graph"));
  m.def("optimize_pose_graph", &OptimizePoseGraph, py::arg("graph"),
        py::arg("initial"), py::arg("method"), py::arg("robust_edges"),
        py::arg("max_iterations"), py::arg("max_time"), py::arg("num_threads"),
        py::arg("linear_solver"), py::arg("initial_scale"),
        py::arg("reference"), py::arg("preconditioner") = "JACOBI",
        py::arg("step_linear_solver") = "native",
        py::arg("max_linear_solver_iterations") = 500, py::arg("eta") = 0.1,
        py::arg("dynamic_sparsity") = false,
        py::arg("threshold_rule") = "chi2_99", py::arg("callback") = py::none(),
        py::arg("sparse_linear_algebra_library") = "SUITE_SPARSE",
        py::arg("subset_max_index_gap") = pg::RunOptions().subset_max_index_gap);
  m.def("synthetic_pose_graph", &SyntheticGraph, py::arg("dimension"),
        py::arg("num_poses"), py::arg("seed"), py::arg("outlier_fraction"),
        py::arg("outlier_model"), py::arg("outlier_seed"));
}

}  // namespace ceres_asker_python
