// Cost of an iteration on curve fitting's shape: m scalar residual blocks
// r_i = a x_i + b − y_i on one 2-parameter block, each with the smooth
// truncated loss (τ = 1), 45 % of the points on two other lines. This is
// the problem ceres_asker.least_squares builds from a NumPy residual (one
// block per component), and Ceres' own curve_fitting example's shape.
//
//   curve_fit_benchmark [--residuals=2000,20000] [--repetitions=11]
//                       [--threads=1]
//
// Per size, ASKER (defaults) and plain ceres::Solve (DENSE_QR, the same
// loss, tolerances 0, 100 iterations at most) alternate, one Solve each per
// repetition, and the medians of the seconds per iteration and of the whole
// Solve are printed with their ratio. The problem is rebuilt (outside the
// timed part) before every Solve.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/comma_list.h"

namespace {

class LineResidual final : public ceres::SizedCostFunction<1, 2> {
 public:
  LineResidual(double x, double y) : x_(x), y_(y) {}
  bool Evaluate(double const* const* p, double* r, double** jacobians) const override {
    r[0] = p[0][0] * x_ + p[0][1] - y_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      jacobians[0][0] = x_;
      jacobians[0][1] = 1.0;
    }
    return true;
  }

 private:
  const double x_, y_;
};

struct Points {
  std::vector<double> x, y;
};

// y = 2x + 1 with noise 0.05; 45 % outliers, half on y = −x + 4, half on
// y = x/2 − 3 (python/tests/robust_problems.py's line problem).
Points MakePoints(int m) {
  std::mt19937 rng(0);
  std::uniform_real_distribution<double> uniform(-5.0, 5.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  Points p;
  const int outliers = m * 45 / 100;
  for (int i = 0; i < m; ++i) {
    const double x = uniform(rng);
    double y;
    if (i < m - outliers) {
      y = 2.0 * x + 1.0;
    } else if (i < m - outliers / 2) {
      y = -x + 4.0;
    } else {
      y = 0.5 * x - 3.0;
    }
    p.x.push_back(x);
    p.y.push_back(y + noise(rng));
  }
  return p;
}

struct Run {
  double seconds = 0.0;
  int iterations = 0;
  double final_cost = 0.0;
};

Run SolveOnce(const Points& points, bool asker, int threads) {
  double ab[2] = {-0.5, 3.0};  // near the outliers' first line
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres_asker::SmoothTruncatedLoss loss(1.0);
  for (size_t i = 0; i < points.x.size(); ++i) {
    problem.AddResidualBlock(new LineResidual(points.x[i], points.y[i]), &loss, ab);
  }
  Run run;
  const auto start = std::chrono::steady_clock::now();
  if (asker) {
    ceres_asker::Options options;
    options.solver_options.num_threads = threads;
    ceres_asker::Summary summary;
    ceres_asker::Solve(options, &problem, &summary);
    run.iterations = static_cast<int>(summary.iterations.size()) - 1;
    run.final_cost = summary.final_cost;
  } else {
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.num_threads = threads;
    options.max_num_iterations = 100;
    options.function_tolerance = 0.0;
    options.gradient_tolerance = 0.0;
    options.parameter_tolerance = 0.0;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    run.iterations = static_cast<int>(summary.iterations.size()) - 1;
    run.final_cost = summary.final_cost;
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "2000,20000";
  int repetitions = 11, threads = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--residuals=", 0) == 0) {
      sizes = arg.substr(12);
    } else if (arg.rfind("--repetitions=", 0) == 0) {
      repetitions = std::max(1, std::stoi(arg.substr(14)));
    } else if (arg.rfind("--threads=", 0) == 0) {
      threads = std::max(1, std::stoi(arg.substr(10)));
    } else {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  std::printf("%-10s %-6s %10s %12s %12s %14s\n", "residuals", "method", "iterations",
              "solve (ms)", "us/iteration", "final cost");
  for (const std::string& size : ceres_asker::SplitCommaList(sizes)) {
    const Points points = MakePoints(std::stoi(size));
    std::vector<double> per_iteration[2], solve[2];
    Run last[2];
    for (int r = 0; r < repetitions; ++r) {
      for (int method = 0; method < 2; ++method) {
        last[method] = SolveOnce(points, method == 0, threads);
        solve[method].push_back(last[method].seconds);
        per_iteration[method].push_back(last[method].seconds /
                                        std::max(1, last[method].iterations));
      }
    }
    for (int method = 0; method < 2; ++method) {
      std::printf("%-10s %-6s %10d %12.3f %12.1f %14.6g\n", size.c_str(),
                  method == 0 ? "asker" : "ceres", last[method].iterations,
                  1e3 * Median(solve[method]), 1e6 * Median(per_iteration[method]),
                  last[method].final_cost);
    }
    std::printf("%-10s asker/ceres per iteration %.3f (medians of %d, %d thread%s)\n",
                size.c_str(), Median(per_iteration[0]) / Median(per_iteration[1]),
                repetitions, threads, threads == 1 ? "" : "s");
  }
  return 0;
}
