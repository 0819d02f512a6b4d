// r = a x + b − y for the line (a, b): the tests' robust line fits.
#ifndef CERES_ASKER_TESTS_LINE_RESIDUAL_H_
#define CERES_ASKER_TESTS_LINE_RESIDUAL_H_

namespace ceres_asker {
namespace testing_util {

struct LineResidual {
  LineResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* line, T* r) const {
    r[0] = line[0] * x + line[1] - y;
    return true;
  }
  double x, y;
};

// The same residual written out for a CostFunction::Evaluate of (a, b):
// r[0], and its Jacobian row where J and J[0] are not null.
inline void EvaluateLine(double x, double y, double a, double b, double* r, double** J) {
  r[0] = a * x + b - y;
  if (J != nullptr && J[0] != nullptr) {
    J[0][0] = x;
    J[0][1] = 1.0;
  }
}

}  // namespace testing_util
}  // namespace ceres_asker

#endif  // CERES_ASKER_TESTS_LINE_RESIDUAL_H_
