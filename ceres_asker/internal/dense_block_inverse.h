// The inversion of the small dense symmetric blocks of the native step
// solver: an eliminated block's damped normal matrix, and a diagonal block
// of the reduced matrix when it becomes a block of the SCHUR_JACOBI or
// JACOBI preconditioner. Sizes known at compile time (kN > 0) unroll.
#ifndef CERES_ASKER_INTERNAL_DENSE_BLOCK_INVERSE_H_
#define CERES_ASKER_INTERNAL_DENSE_BLOCK_INVERSE_H_

#include <algorithm>
#include <cmath>

namespace ceres_asker {
namespace internal {

// In-place Cholesky of the n × n row-major symmetric matrix m (the lower
// triangle receives L), then m ← m⁻¹ (full). False if not positive
// definite.
template <int kN>
inline bool InvertPositiveDefinite(double* m, int runtime_n, double* work) {
  const int n = kN > 0 ? kN : runtime_n;
  for (int j = 0; j < n; ++j) {
    double d = m[j * n + j];
    for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    m[j * n + j] = l;
    for (int i = j + 1; i < n; ++i) {
      double s = m[i * n + j];
      for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
      m[i * n + j] = s / l;
    }
  }
  // work ← L⁻¹ (lower), then m ← L⁻ᵀ L⁻¹.
  std::fill(work, work + n * n, 0.0);
  for (int c = 0; c < n; ++c) {
    work[c * n + c] = 1.0 / m[c * n + c];
    for (int i = c + 1; i < n; ++i) {
      double s = 0.0;
      for (int k = c; k < i; ++k) s -= m[i * n + k] * work[k * n + c];
      work[i * n + c] = s / m[i * n + i];
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = 0.0;
      for (int k = i; k < n; ++k) s += work[k * n + i] * work[k * n + j];
      m[i * n + j] = s;
      m[j * n + i] = s;
    }
  }
  return true;
}

}  // namespace internal
}  // namespace ceres_asker

#endif  // CERES_ASKER_INTERNAL_DENSE_BLOCK_INVERSE_H_
