// Cost of an ASKER iteration against a plain Ceres LM iteration, side by
// side in one process: the same problem, linear solver (SPARSE_SCHUR,
// points eliminated), threads and number of iterations.
//
//   iteration_cost_benchmark [--bal_dir=../shared/data/bal] [--iterations=100]
//                            [--linear_solver=sparse_schur|iterative_schur]
//                            [--preconditioner=schur_jacobi|jacobi]
//                            [--city_observations=N,...] [--city_outliers=0.3]
//                            [--tau=1] [--skip_shadow] [--skip_bal]
//                            [google benchmark flags, e.g.
//                             --benchmark_repetitions=3]
//
// With --linear_solver=iterative_schur both use ITERATIVE_SCHUR with the
// preconditioner given and Ceres' default eta and CG limits, and the
// tables gain the seconds per conjugate-gradient iteration.
// --city_observations adds city-sized scenes (examples/bal/city_scene.h)
// of about that many observations.
//
// Three runs per problem and thread count: plain ceres::Solve ("ceres"),
// ASKER with its native step solver ("asker", the default) and ASKER with
// each step solved by ceres::Solve on the shadow problem ("asker_shadow",
// Options::step_linear_solver = kCeres).
//
// Prints Google Benchmark's table (time per Solve, counters s_per_iter and
// s_per_accepted) and then, per problem and thread count, the median seconds
// per iteration of each and the ratios to Ceres, and the same per kept
// step: a step Ceres rejects costs it no Jacobian evaluation, while ASKER
// keeps almost every step, so both figures matter.
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"
#include "examples/bal/city_scene.h"
#include "examples/bal/synthetic_scene.h"
#include "examples/comma_list.h"

namespace {

using ceres_asker::bal::BalProblem;
using ceres_asker::bal::CameraModel;

int g_iterations = 100;
double g_tau = 1.0;
ceres::LinearSolverType g_linear_solver = ceres::SPARSE_SCHUR;
ceres::PreconditionerType g_preconditioner = ceres::SCHUR_JACOBI;

struct Instance {
  std::string name;
  BalProblem initial;
};

std::vector<Instance>& Instances() {
  static std::vector<Instance> instances;
  return instances;
}

// Builds the robust BA problem over *bal and the options both methods use.
void Setup(BalProblem* bal, const ceres::LossFunction* loss, int threads,
           ceres::Problem* problem, ceres::Solver::Options* options) {
  ceres_asker::bal::BuildProblem(CameraModel::kSsba, bal, loss, problem);
  options->linear_solver_type = g_linear_solver;
  options->preconditioner_type = g_preconditioner;
  options->num_threads = threads;
  options->max_num_iterations = g_iterations;
  options->function_tolerance = 0.0;
  options->gradient_tolerance = 0.0;
  options->parameter_tolerance = 0.0;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < bal->num_points(); ++j) {
    ordering->AddElementToGroup(bal->mutable_point(j), 0);
  }
  for (int i = 0; i < bal->num_cameras(); ++i) {
    ordering->AddElementToGroup(bal->mutable_camera(i), 1);
  }
  options->linear_solver_ordering = ordering;
}

enum class Variant { kCeres, kAsker, kAskerShadow };

const char* VariantName(Variant v) {
  switch (v) {
    case Variant::kCeres: return "ceres";
    case Variant::kAsker: return "asker";
    case Variant::kAskerShadow: return "asker_shadow";
  }
  return "";
}

void RunSolve(benchmark::State& state, const Instance& instance, Variant variant,
              int threads) {
  ceres_asker::SmoothTruncatedLoss loss(g_tau);
  int iterations = 0;
  int accepted = 0;
  int cg_iterations = 0;
  double linear_seconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    BalProblem bal = instance.initial;
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::Solver::Options options;
    Setup(&bal, &loss, threads, &problem, &options);
    state.ResumeTiming();
    if (variant != Variant::kCeres) {
      ceres_asker::Options asker_options;
      asker_options.solver_options = options;
      asker_options.step_linear_solver = variant == Variant::kAsker
                                             ? ceres_asker::StepLinearSolver::kNative
                                             : ceres_asker::StepLinearSolver::kCeres;
      asker_options.max_num_iterations = g_iterations;
      asker_options.function_tolerance = 0.0;
      ceres_asker::Summary summary;
      ceres_asker::Solve(asker_options, &problem, &summary);
      iterations = static_cast<int>(summary.iterations.size()) - 1;
      accepted = summary.num_cooperative_steps;
      cg_iterations = summary.num_linear_solver_iterations;
      linear_seconds = summary.linear_solver_time_in_seconds;
    } else {
      ceres::Solver::Summary summary;
      ceres::Solve(options, &problem, &summary);
      iterations = static_cast<int>(summary.iterations.size()) - 1;
      accepted = summary.num_successful_steps;
      cg_iterations = 0;
      linear_seconds = summary.linear_solver_time_in_seconds;
      for (const ceres::IterationSummary& it : summary.iterations) {
        cg_iterations += it.linear_solver_iterations;
      }
    }
  }
  state.counters["iterations"] = iterations;
  // A rejected Ceres step costs no Jacobian evaluation; every kept step does.
  state.counters["accepted"] = accepted;
  state.counters["s_per_accepted"] = benchmark::Counter(
      static_cast<double>(accepted),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["s_per_iter"] = benchmark::Counter(
      static_cast<double>(iterations),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["cg_iterations"] = cg_iterations;
  // The linear solver's own time (its preconditioner or elimination pass
  // and the conjugate gradients) per conjugate-gradient iteration.
  state.counters["linear_s_per_cg_iter"] =
      linear_seconds / std::max(1, cg_iterations);
  state.counters["s_per_cg_iter"] = benchmark::Counter(
      static_cast<double>(std::max(1, cg_iterations)),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Collects the median of every run to print the ratios at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const bool aggregate = run.run_type == Run::RT_Aggregate;
      if (aggregate && run.aggregate_name != "median") continue;
      const auto it = run.counters.find("s_per_iter");
      const auto acc = run.counters.find("s_per_accepted");
      const auto cg = run.counters.find("s_per_cg_iter");
      if (it == run.counters.end() || acc == run.counters.end()) continue;
      std::string name = run.run_name.function_name;
      seconds_per_iteration_[name] = it->second.value;
      seconds_per_accepted_[name] = acc->second.value;
      if (cg != run.counters.end()) seconds_per_cg_iteration_[name] = cg->second.value;
      const auto lcg = run.counters.find("linear_s_per_cg_iter");
      if (lcg != run.counters.end()) linear_seconds_per_cg_iteration_[name] = lcg->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    Table("Seconds per iteration (median), and the ratio to plain Ceres",
          seconds_per_iteration_);
    Table("Seconds per kept step (median), and the ratio to plain Ceres",
          seconds_per_accepted_);
    if (g_linear_solver == ceres::ITERATIVE_SCHUR) {
      Table("Seconds per conjugate-gradient iteration (median), and the ratio",
            seconds_per_cg_iteration_);
      Table("Linear-solver seconds per conjugate-gradient iteration (median), and the ratio",
            linear_seconds_per_cg_iteration_);
    }
  }

 private:
  static void Table(const char* title, const std::map<std::string, double>& values) {
    std::printf("\n%s\n", title);
    std::printf("%-28s %10s %10s %7s %12s %7s\n", "problem/threads", "ceres", "asker",
                "ratio", "asker_shadow", "ratio");
    for (const auto& [name, ceres_value] : values) {
      if (name.rfind("ceres/", 0) != 0) continue;
      const std::string key = name.substr(6);
      const auto asker = values.find("asker/" + key);
      const auto shadow = values.find("asker_shadow/" + key);
      if (asker == values.end()) continue;
      const double shadow_value = shadow == values.end() ? 0.0 : shadow->second;
      std::printf("%-28s %10.5f %10.5f %7.3f %12.5f %7.3f\n", key.c_str(),
                  ceres_value, asker->second, asker->second / ceres_value,
                  shadow_value, shadow_value / ceres_value);
    }
  }

  std::map<std::string, double> seconds_per_iteration_;
  std::map<std::string, double> seconds_per_accepted_;
  std::map<std::string, double> seconds_per_cg_iteration_;
  std::map<std::string, double> linear_seconds_per_cg_iteration_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string bal_dir = "../shared/data/bal";
  std::string city_sizes;
  double city_outliers = 0.3;
  bool skip_shadow = false, skip_bal = false;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--bal_dir=", 0) == 0) {
      bal_dir = arg.substr(10);
    } else if (arg.rfind("--iterations=", 0) == 0) {
      g_iterations = std::stoi(arg.substr(13));
    } else if (arg.rfind("--linear_solver=", 0) == 0) {
      // Ceres' StringTo*Type upper-case their argument themselves.
      if (!ceres::StringToLinearSolverType(arg.substr(16), &g_linear_solver)) {
        std::fprintf(stderr, "unknown %s\n", arg.c_str());
        return 2;
      }
    } else if (arg.rfind("--preconditioner=", 0) == 0) {
      if (!ceres::StringToPreconditionerType(arg.substr(17), &g_preconditioner)) {
        std::fprintf(stderr, "unknown %s\n", arg.c_str());
        return 2;
      }
    } else if (arg.rfind("--city_observations=", 0) == 0) {
      city_sizes = arg.substr(20);
    } else if (arg.rfind("--city_outliers=", 0) == 0) {
      city_outliers = std::stod(arg.substr(16));
    } else if (arg.rfind("--tau=", 0) == 0) {
      g_tau = std::stod(arg.substr(6));
    } else if (arg.rfind("--skip_shadow", 0) == 0) {
      skip_shadow = true;
    } else if (arg.rfind("--skip_bal", 0) == 0) {
      skip_bal = true;
    } else {
      rest.push_back(argv[i]);
    }
  }
  int rest_argc = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_argc, rest.data());

  for (const auto& [name, file] :
       skip_bal ? std::vector<std::pair<std::string, std::string>>{}
                : std::vector<std::pair<std::string, std::string>>{
           {"ladybug-49", "/ladybug/problem-49-7776-pre.txt.bz2"},
           {"trafalgar-21", "/trafalgar/problem-21-11315-pre.txt.bz2"},
           {"trafalgar-39", "/trafalgar/problem-39-18060-pre.txt.bz2"}}) {
    Instance instance{name, BalProblem()};
    std::string error;
    if (BalProblem::Load(bal_dir + file, &instance.initial, &error)) {
      Instances().push_back(std::move(instance));
    } else {
      std::fprintf(stderr, "skipping %s: %s\n", name.c_str(), error.c_str());
    }
  }
  ceres_asker::bal::SyntheticSceneOptions scene;
  scene.num_cameras = 20;
  scene.num_points = 2000;
  if (!skip_bal) {
    Instances().push_back(
        {"synthetic-20-2000", ceres_asker::bal::MakeSyntheticScene(scene, nullptr)});
  }
  for (const std::string& size : ceres_asker::SplitCommaList(city_sizes)) {
    ceres_asker::bal::CitySceneOptions city;
    city.num_observations = std::stoi(size);
    city.outlier_fraction = city_outliers;
    Instance instance{"city-" + size, BalProblem()};
    std::string error;
    if (!ceres_asker::bal::MakeCityScene(city, &instance.initial, nullptr, nullptr, &error)) {
      std::fprintf(stderr, "city scene: %s\n", error.c_str());
      return 2;
    }
    Instances().push_back(std::move(instance));
  }

  for (const Instance& instance : Instances()) {
    for (int threads : {1, 2}) {
      for (Variant variant : {Variant::kCeres, Variant::kAsker, Variant::kAskerShadow}) {
        if (skip_shadow && variant == Variant::kAskerShadow) continue;
        const std::string name = std::string(VariantName(variant)) + "/" +
                                 instance.name + "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(name.c_str(), [&instance, variant, threads](
                                                       benchmark::State& s) {
          RunSolve(s, instance, variant, threads);
        })->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
      }
    }
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
