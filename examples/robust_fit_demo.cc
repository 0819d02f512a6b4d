// Robust line fitting with 40 % structured outliers: plain ceres::Solve with
// a robust loss against ceres_asker::Solve, from the same wrong start.
//
// The inliers lie on y = 2x + 1; the outliers on a second line y = −x + 4.
// Started near the outlier line, ceres::Solve with the smooth truncated
// kernel stays in that basin; ASKER widens every kernel first (s_i = 5)
// and ends on the inlier line.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"

namespace {

struct LineResidual {
  LineResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* line, T* residual) const {
    residual[0] = line[0] * x + line[1] - y;
    return true;
  }
  double x, y;
};

void BuildProblem(const std::vector<double>& xs, const std::vector<double>& ys,
                  const ceres::LossFunction* loss, double* line,
                  ceres::Problem* problem) {
  for (size_t i = 0; i < xs.size(); ++i) {
    problem->AddResidualBlock(
        new ceres::AutoDiffCostFunction<LineResidual, 1, 2>(
            new LineResidual(xs[i], ys[i])),
        const_cast<ceres::LossFunction*>(loss), line);
  }
}

}  // namespace

int main() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-5.0, 5.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> xs, ys;
  for (int i = 0; i < 120; ++i) {
    const double x = ux(rng);
    const bool outlier = i % 5 < 2;  // 40 %
    xs.push_back(x);
    ys.push_back((outlier ? -1.0 * x + 4.0 : 2.0 * x + 1.0) + noise(rng));
  }
  const double start[2] = {-0.8, 3.5};  // near the outlier line
  ceres_asker::SmoothTruncatedLoss loss(/*tau=*/1.0);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;

  double ceres_line[2] = {start[0], start[1]};
  ceres::Problem ceres_problem(problem_options);
  BuildProblem(xs, ys, &loss, ceres_line, &ceres_problem);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 100;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &ceres_problem, &ceres_summary);

  double asker_line[2] = {start[0], start[1]};
  ceres::Problem asker_problem(problem_options);
  BuildProblem(xs, ys, &loss, asker_line, &asker_problem);
  ceres::Solver::Summary asker_summary;
  ceres_asker::Solve(solver_options, &asker_problem, &asker_summary);  // drop-in

  std::printf("truth:        y = %+.3f x %+.3f\n", 2.0, 1.0);
  std::printf("ceres::Solve: y = %+.3f x %+.3f   cost %.4f\n", ceres_line[0],
              ceres_line[1], ceres_summary.final_cost);
  std::printf("ASKER:        y = %+.3f x %+.3f   cost %.4f\n", asker_line[0],
              asker_line[1], asker_summary.final_cost);
  std::printf("%s\n", asker_summary.BriefReport().c_str());
  return 0;
}
