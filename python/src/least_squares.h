// ceres_asker.least_squares in C++: a Python residual function f: R^n -> R^m
// as a ceres::Problem with one residual block per component.
//
// The library's robust losses act per residual block, so each component f_i
// is its own block (its own loss, its own ASKER scale s_i). All m blocks
// depend on the one parameter block x and share one SharedEvaluation: the
// first block evaluated at a point calls the Python function (and the
// Jacobian, when asked for) once with the whole vector and caches the
// result; the other blocks at that point read their component from the
// cache. So `fun` is called once per point, never once per residual.
#ifndef CERES_ASKER_PYTHON_LEAST_SQUARES_H_
#define CERES_ASKER_PYTHON_LEAST_SQUARES_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ceres_asker_python {

namespace py = pybind11;

/// The cached evaluations of the Python callables, shared by the m
/// per-component cost functions. Thread-safe: Ceres and ceres_asker may
/// evaluate residual blocks in parallel, without the GIL; the GIL is taken
/// only around the calls into Python.
///
/// When a call into Python raises, the exception (with its traceback) is
/// kept, every later evaluation fails at once without calling Python, and
/// the iteration callback stops the solve; least_squares re-raises it.
class SharedEvaluation {
 public:
  /// fun(x) -> float64 array (m,); jac(x, f) -> float64 C-contiguous (m, n).
  /// Both are called with the GIL held. Neither is owned beyond the solve.
  SharedEvaluation(py::object fun, py::object jac, int n, int m);

  /// The sparse form (jac_sparsity): the points this object sees are the
  /// problem's internal vector z, whose entry k is x[permutation[k]]
  /// (parameter blocks group columns); jac(x, f) returns the nnz values of
  /// the sparsity pattern in its CSR order.
  SharedEvaluation(py::object fun, py::object jac, int n, int m,
                   std::vector<int> permutation, int nnz);

  /// Stores f(x) = f, computed by the caller (the initial point's residuals),
  /// and the Jacobian there if jacobian is not null (m x n dense, or the
  /// pattern's values in the sparse form).
  void Seed(const double* x, const double* f, const double* jacobian = nullptr);

  /// Component i at x, and row i of the Jacobian if jacobian_row is not
  /// null. False if a call into Python raised (or had already raised).
  bool Component(const double* x, int i, double* residual,
                 double* jacobian_row);
  /// Sparse form: component i at z and, if values is not null, the
  /// pattern's Jacobian values at z (valid while the mutex is held by the
  /// callback: `read` is called with them under the lock).
  template <typename Read>
  bool SparseComponent(const double* z, int i, double* residual,
                       bool with_jacobian, const Read& read);
  /// Fails the solve with a RuntimeError (with the GIL taken).
  void Fail(const std::string& message);

  /// With one thread every block is evaluated on the solving thread, one
  /// after another, so the lookups need no lock; m lookups per point made
  /// the lock a quarter of a 2000-residual solve (docs/PYTHON.md). Set
  /// before the solve.
  void set_serial(bool serial) { serial_ = serial; }

  bool failed() const { return failed_.load(); }
  /// Keeps the first error only. Call with the GIL held.
  void SetError(py::error_already_set&& error);
  /// Raises the kept error (with the GIL held).
  [[noreturn]] void Rethrow();
  bool error_is(PyObject* type) const;

  int num_function_calls() const { return num_function_calls_; }
  int num_jacobian_calls() const { return num_jacobian_calls_; }

  /// All m residuals at x into f: from the cache, else (unless a call
  /// into Python has already raised) by calling fun once. False if there
  /// are none.
  bool Residuals(const double* x, double* f);

 private:
  struct Entry {
    bool valid = false;
    bool has_jacobian = false;
    std::vector<double> x;
    std::vector<double> f;
    std::vector<double> jacobian;  // m x n, row-major
  };
  // A few points: a trial point that is refused must not evict the current
  // one, whose Jacobian the next step may still ask for.
  static constexpr int kCacheSize = 4;

  Entry* Find(const double* x);
  // The lock of a lookup: held unless serial_.
  std::unique_lock<std::mutex> Lock() {
    return serial_ ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(mutex_);
  }
  Entry* NewEntry(const double* x);
  // The entry at x, a new one filled by calling fun if there is none; null
  // if that raised. With the lock held.
  Entry* FindOrCall(const double* x);
  // Fill entry->f / entry->jacobian by calling Python (takes the GIL).
  bool CallFunction(Entry* entry);
  bool CallJacobian(Entry* entry);

  py::object fun_;
  py::object jac_;
  const int n_;
  const int m_;
  // Sparse form: internal position -> column of x; the pattern's nnz.
  const std::vector<int> permutation_;
  const int jacobian_size_;
  std::mutex mutex_;
  std::array<Entry, kCacheSize> cache_;
  int next_slot_ = 0;
  // The entry the last lookup found: the m lookups at one point hit it.
  int last_slot_ = 0;
  bool serial_ = false;
  std::atomic<bool> failed_{false};
  std::unique_ptr<py::error_already_set> error_;
  int num_function_calls_ = 0;
  int num_jacobian_calls_ = 0;
};

}  // namespace ceres_asker_python

namespace ceres_asker_python {

template <typename Read>
bool SharedEvaluation::SparseComponent(const double* z, int i, double* residual,
                                       bool with_jacobian, const Read& read) {
  if (failed_.load()) return false;
  const std::unique_lock<std::mutex> lock = Lock();
  if (failed_.load()) return false;
  Entry* e = FindOrCall(z);
  if (e == nullptr) return false;
  if (with_jacobian && !e->has_jacobian && !CallJacobian(e)) return false;
  *residual = e->f[i];
  if (with_jacobian) read(e->jacobian.data());
  return true;
}

}  // namespace ceres_asker_python

#endif  // CERES_ASKER_PYTHON_LEAST_SQUARES_H_
