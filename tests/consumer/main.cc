// Uses ceres_asker through its installed headers and CMake package only: the
// robust mean of a few numbers, two of them gross outliers.
#include <cmath>
#include <iostream>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"

namespace {

struct Difference {
  explicit Difference(double y) : y(y) {}
  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    residual[0] = x[0] - T(y);
    return true;
  }
  double y;
};

}  // namespace

int main() {
  const double data[] = {1.02, 0.97, 1.01, 0.99, 1.03, 0.98, 25.0, -40.0};
  const double expected = 1.0;

  double x = 0.0;
  ceres::Problem problem;
  for (double y : data) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Difference, 1, 1>(new Difference(y)),
        new ceres::CauchyLoss(0.1), &x);
  }

  ceres_asker::Options options;
  ceres_asker::Summary summary;
  ceres_asker::Solve(options, &problem, &summary);

  std::cout << "ceres_asker " << ceres_asker::VersionString() << "\n"
            << summary.BriefReport() << "\n"
            << "x = " << x << " (expected " << expected << ")\n";

  if (!summary.IsSolutionUsable()) {
    std::cerr << "FAIL: the solution is not usable\n";
    return 1;
  }
  if (!(std::abs(x - expected) < 0.05)) {
    std::cerr << "FAIL: x is not near " << expected << "\n";
    return 1;
  }
  return 0;
}
