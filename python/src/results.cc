#include "results.h"

#include <algorithm>

#include "ceres_asker/internal/preconditioner_check.h"

namespace ceres_asker_python {

py::array_t<bool> CopyBools(const std::vector<bool>& v) {
  py::array_t<bool> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

namespace {

struct Trace {
  std::vector<int> iteration;
  std::vector<double> cost, best_cost, f, h, lambda, time;
  std::vector<std::string> step_kind;

  void Add(int it, double c, double best, double f_value, double h_value,
           double l, double t, const char* kind) {
    iteration.push_back(it);
    cost.push_back(c);
    best_cost.push_back(best);
    f.push_back(f_value);
    h.push_back(h_value);
    lambda.push_back(l);
    time.push_back(t);
    step_kind.emplace_back(kind);
  }
  py::dict ToDict() const {
    py::dict d;
    d["iteration"] = Copy(iteration);
    d["cost"] = Copy(cost);
    d["best_cost"] = Copy(best_cost);
    d["f"] = Copy(f);
    d["h"] = Copy(h);
    d["lambda"] = Copy(lambda);
    d["time"] = Copy(time);
    d["step_kind"] = step_kind;
    return d;
  }
};

}  // namespace

py::dict TraceDict(const ceres_asker::Summary& s) {
  Trace trace;
  for (const ceres_asker::IterationRecord& r : s.iterations) {
    trace.Add(r.iteration, r.cost, r.best_cost, r.f, r.h, r.lambda,
              r.cumulative_time_in_seconds,
              ceres_asker::StepKindToString(r.step_kind));
  }
  return trace.ToDict();
}

py::dict SummaryDict(const ceres_asker::Summary& s) {
  py::dict d;
  d["method"] = ceres_asker::MethodToString(s.method);
  d["termination"] = ceres::TerminationTypeToString(s.termination_type);
  d["message"] = s.message;
  d["usable"] = s.IsSolutionUsable();
  d["initial_cost"] = s.initial_cost;
  d["final_cost"] = s.final_cost;
  d["num_iterations"] =
      std::max(0, static_cast<int>(s.iterations.size()) - 1);
  d["num_cooperative_steps"] = s.num_cooperative_steps;
  d["num_restoration_steps"] = s.num_restoration_steps;
  d["num_rejected_steps"] = s.num_rejected_steps;
  d["num_linear_solver_iterations"] = s.num_linear_solver_iterations;
  d["graduation_end_iteration"] = s.graduation_end_iteration;
  d["final_phase_start_iteration"] = s.final_phase_start_iteration;
  d["step_linear_solver_used"] =
      ceres_asker::StepLinearSolverToString(s.step_linear_solver_used);
  d["linear_solver_type"] = ceres::LinearSolverTypeToString(s.linear_solver_type_given);
  d["time"] = s.total_time_in_seconds;
  d["brief_report"] = s.BriefReport();
  d["full_report"] = s.FullReport();
  d["trace"] = TraceDict(s);
  return d;
}

py::dict SummaryDict(const ceres::Solver::Summary& s) {
  Trace trace;
  double best = s.initial_cost;
  for (const ceres::IterationSummary& it : s.iterations) {
    best = std::min(best, it.cost);
    trace.Add(it.iteration, it.cost, best, it.cost, 0.0,
              it.trust_region_radius > 0.0 ? 1.0 / it.trust_region_radius : 0.0,
              it.cumulative_time_in_seconds,
              it.iteration == 0           ? "none"
              : it.step_is_successful ? "step"
                                      : "rejected");
  }
  py::dict d;
  d["method"] = "ceres";
  d["termination"] = ceres::TerminationTypeToString(s.termination_type);
  d["message"] = s.message;
  d["usable"] = s.IsSolutionUsable();
  d["initial_cost"] = s.initial_cost;
  d["final_cost"] = s.final_cost;
  d["num_iterations"] = std::max(0, static_cast<int>(s.iterations.size()) - 1);
  d["num_cooperative_steps"] = 0;
  d["num_restoration_steps"] = 0;
  d["num_rejected_steps"] = s.num_unsuccessful_steps;
  int linear_solver_iterations = 0;
  for (const ceres::IterationSummary& it : s.iterations) {
    linear_solver_iterations += it.linear_solver_iterations;
  }
  d["num_linear_solver_iterations"] = linear_solver_iterations;
  d["graduation_end_iteration"] = -1;
  d["final_phase_start_iteration"] = -1;
  d["step_linear_solver_used"] = "ceres";
  d["linear_solver_type"] = ceres::LinearSolverTypeToString(s.linear_solver_type_given);
  d["time"] = s.total_time_in_seconds;
  d["brief_report"] = s.BriefReport();
  d["full_report"] = s.FullReport();
  d["trace"] = trace.ToDict();
  return d;
}

void ThrowValueError(const std::string& message) {
  throw py::value_error(message);
}

void CheckPreconditioner(ceres::LinearSolverType solver,
                         ceres::PreconditionerType p, bool subset) {
  std::string mismatch;
  if (!ceres_asker::internal::PreconditionerFitsLinearSolver(solver, p, subset, &mismatch)) {
    ThrowValueError("`preconditioner` " + mismatch);
  }
}

ceres::LinearSolverType LinearSolverTypeFromName(const std::string& name,
                                                 const std::string& examples) {
  ceres::LinearSolverType type;
  if (!ceres::StringToLinearSolverType(name, &type)) {
    ThrowValueError("`linear_solver` must be a Ceres linear solver type (e.g. " + examples +
                    "); got '" + name + "'");
  }
  return type;
}

ceres::PreconditionerType PreconditionerTypeFromName(const std::string& name,
                                                     const std::string& examples) {
  ceres::PreconditionerType type;
  if (!ceres::StringToPreconditionerType(name, &type)) {
    ThrowValueError("`preconditioner` must be a Ceres preconditioner type (e.g. " + examples +
                    "); got '" + name + "'");
  }
  return type;
}

ceres_asker::StepLinearSolver StepLinearSolverFromName(const std::string& name) {
  if (name == "native") return ceres_asker::StepLinearSolver::kNative;
  if (name == "ceres") return ceres_asker::StepLinearSolver::kCeres;
  ThrowValueError("`step_linear_solver` must be 'native' or 'ceres'; got '" + name + "'");
}

}  // namespace ceres_asker_python
