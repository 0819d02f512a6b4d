#include "least_squares.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace ceres_asker_python {

SharedEvaluation::SharedEvaluation(py::object fun, py::object jac, int n,
                                   int m)
    : fun_(std::move(fun)),
      jac_(std::move(jac)),
      n_(n),
      m_(m),
      jacobian_size_(n * m) {}

SharedEvaluation::SharedEvaluation(py::object fun, py::object jac, int n,
                                   int m, std::vector<int> permutation,
                                   int nnz)
    : fun_(std::move(fun)),
      jac_(std::move(jac)),
      n_(n),
      m_(m),
      permutation_(std::move(permutation)),
      jacobian_size_(nnz) {}

void SharedEvaluation::Fail(const std::string& message) {
  py::gil_scoped_acquire gil;
  PyErr_SetString(PyExc_RuntimeError, message.c_str());
  SetError(py::error_already_set());
}

SharedEvaluation::Entry* SharedEvaluation::Find(const double* x) {
  // Bitwise equality (as memcmp), inline: n is small and this runs m times
  // per point. The last entry found first.
  auto same = [this, x](const Entry& e) {
    if (!e.valid) return false;
    const double* y = e.x.data();
    for (int k = 0; k < n_; ++k) {
      if (std::memcmp(&y[k], &x[k], sizeof(double)) != 0) return false;
    }
    return true;
  };
  if (same(cache_[last_slot_])) return &cache_[last_slot_];
  for (int slot = 0; slot < kCacheSize; ++slot) {
    if (same(cache_[slot])) {
      last_slot_ = slot;
      return &cache_[slot];
    }
  }
  return nullptr;
}

SharedEvaluation::Entry* SharedEvaluation::NewEntry(const double* x) {
  last_slot_ = next_slot_;
  Entry* e = &cache_[next_slot_];
  next_slot_ = (next_slot_ + 1) % kCacheSize;
  e->valid = false;
  e->has_jacobian = false;
  e->x.assign(x, x + n_);
  return e;
}

void SharedEvaluation::Seed(const double* x, const double* f,
                            const double* jacobian) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry* e = NewEntry(x);
  e->f.assign(f, f + m_);
  e->valid = true;
  if (jacobian != nullptr) {
    e->jacobian.assign(jacobian, jacobian + static_cast<size_t>(jacobian_size_));
    e->has_jacobian = true;
  }
}

SharedEvaluation::Entry* SharedEvaluation::FindOrCall(const double* x) {
  Entry* e = Find(x);
  if (e != nullptr) return e;
  e = NewEntry(x);
  if (!CallFunction(e)) return nullptr;
  e->valid = true;
  return e;
}

bool SharedEvaluation::Residuals(const double* x, double* f) {
  std::lock_guard<std::mutex> lock(mutex_);
  // After a call into Python raised, only what is cached.
  const Entry* e = failed_.load() ? Find(x) : FindOrCall(x);
  if (e == nullptr) return false;
  std::copy(e->f.begin(), e->f.end(), f);
  return true;
}

void SharedEvaluation::SetError(py::error_already_set&& error) {
  if (error_ == nullptr) {
    error_ = std::make_unique<py::error_already_set>(std::move(error));
  }
  failed_.store(true);
}

void SharedEvaluation::Rethrow() { throw py::error_already_set(*error_); }

bool SharedEvaluation::error_is(PyObject* type) const {
  return error_ != nullptr && error_->matches(type);
}

namespace {

// Python raised, or returned something the wrapper should have refused:
// turn the latter into a Python exception so that both travel the same way.
py::error_already_set MakeError(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  return py::error_already_set();
}

// x in the caller's order: z itself, or x[permutation[k]] = z[k].
py::array_t<double> UserPoint(const std::vector<double>& z,
                              const std::vector<int>& permutation) {
  // A fresh array each call: fun may keep it.
  py::array_t<double> x(static_cast<py::ssize_t>(z.size()));
  double* p = x.mutable_data();
  if (permutation.empty()) {
    std::copy(z.begin(), z.end(), p);
  } else {
    for (size_t k = 0; k < z.size(); ++k) p[permutation[k]] = z[k];
  }
  return x;
}

}  // namespace

bool SharedEvaluation::CallFunction(Entry* entry) {
  py::gil_scoped_acquire gil;
  try {
    py::array_t<double> x = UserPoint(entry->x, permutation_);
    py::object out = fun_(x);
    auto f = py::array_t<double, py::array::c_style | py::array::forcecast>::
        ensure(out);
    if (!f || f.ndim() != 1 || f.shape(0) != m_) {
      SetError(MakeError(PyExc_ValueError,
                         "`fun` returned an array of a different shape than "
                         "at the initial point (" +
                             std::to_string(m_) + " residuals)."));
      return false;
    }
    entry->f.assign(f.data(), f.data() + m_);
    ++num_function_calls_;
    return true;
  } catch (py::error_already_set& error) {
    SetError(std::move(error));
    return false;
  }
}

bool SharedEvaluation::CallJacobian(Entry* entry) {
  py::gil_scoped_acquire gil;
  try {
    py::array_t<double> x = UserPoint(entry->x, permutation_);
    py::array_t<double> f(m_, entry->f.data());
    py::object out = jac_(x, f);
    auto J = py::array_t<double, py::array::c_style | py::array::forcecast>::
        ensure(out);
    const bool sparse = !permutation_.empty();
    if (sparse && (!J || J.ndim() != 1 || J.shape(0) != jacobian_size_)) {
      SetError(MakeError(PyExc_ValueError,
                         "internal: the sparse Jacobian values have the wrong "
                         "size (expected the pattern's " +
                             std::to_string(jacobian_size_) + ")."));
      return false;
    }
    if (!sparse && (!J || J.ndim() != 2 || J.shape(0) != m_ || J.shape(1) != n_)) {
      SetError(MakeError(PyExc_ValueError,
                         "The return value of `jac` has wrong shape: expected (" +
                             std::to_string(m_) + ", " + std::to_string(n_) +
                             ")."));
      return false;
    }
    entry->jacobian.assign(J.data(), J.data() + static_cast<size_t>(jacobian_size_));
    entry->has_jacobian = true;
    ++num_jacobian_calls_;
    return true;
  } catch (py::error_already_set& error) {
    SetError(std::move(error));
    return false;
  }
}

bool SharedEvaluation::Component(const double* x, int i, double* residual,
                                 double* jacobian_row) {
  if (failed_.load()) return false;
  const std::unique_lock<std::mutex> lock = Lock();
  if (failed_.load()) return false;
  Entry* e = FindOrCall(x);
  if (e == nullptr) return false;
  if (jacobian_row != nullptr && !e->has_jacobian && !CallJacobian(e)) {
    return false;
  }
  *residual = e->f[i];
  if (jacobian_row != nullptr) {
    const double* row = e->jacobian.data() + static_cast<size_t>(i) * n_;
    std::copy(row, row + n_, jacobian_row);
  }
  return true;
}

}  // namespace ceres_asker_python
