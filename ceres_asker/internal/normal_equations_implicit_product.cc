// The implicit Schur product of NormalEquationsSolver's iterative path
// (ITERATIVE_SCHUR, CGNR): y = S x over the reduced unknowns, computed
// through the eliminated blocks from the raw Jacobians, as Ceres'
// ImplicitSchurComplement does. The conjugate gradients that call it are
// reduced_system_conjugate_gradients.cc.
//
// With Ã_i = α_i M_i J_i P_i, M_i = I − (β_i/‖r_i‖²) r_i r_iᵀ (symmetric),
// Ã_xᵀ Ã_y = α_i² P_xᵀ J_xᵀ M_i² J_y P_y and M_i² = I − c_i r_i r_iᵀ with
// c_i = (2β_i − β_i²)/‖r_i‖²: so one product needs, per residual block, the
// raw J_F P_F x, one dot product with r_i and the transposed products, and
// per eliminated block its stored (Ãᵀ_E Ã_E + D_E)⁻¹ (the back-substitution
// needs it too). The reduced matrix is never formed. The rows without an
// eliminated block (all of them in CGNR) keep their Ã from the step's
// accumulation pass instead, and their product is Ãᵀ (Ã x).
#include <algorithm>

#include "ceres_asker/internal/normal_equations_scratch.h"
#include "ceres_asker/internal/normal_equations_solver.h"

namespace ceres_asker {
namespace internal {
namespace {

// out (p) += J (p × n, row-major) · d (n).
template <int kN>
inline void AddProduct(const double* __restrict J, const double* __restrict d,
                       int p, int runtime_n, double* __restrict out) {
  const int n = kN > 0 ? kN : runtime_n;
  for (int row = 0; row < p; ++row) {
    double sum = 0.0;
    for (int c = 0; c < n; ++c) sum += J[row * n + c] * d[c];
    out[row] += sum;
  }
}

// out (n) += Jᵀ (n × p) · t (p).
template <int kN>
inline void AddTransposedProduct(const double* __restrict J,
                                 const double* __restrict t, int p,
                                 int runtime_n, double* __restrict out) {
  const int n = kN > 0 ? kN : runtime_n;
  for (int row = 0; row < p; ++row) {
    const double tr = t[row];
    for (int c = 0; c < n; ++c) out[c] += J[row * n + c] * tr;
  }
}

}  // namespace

void NormalEquationsSolver::ApplyReduced(const double* x, double* y) {
  const int num_e = static_cast<int>(e_size_.size());
  const int num_free = static_cast<int>(free_rows_.size());
  // One parallel pass per product: conjugate gradients call this once or
  // twice per iteration, tens of times per step. Small problems run it on
  // one thread (product_threads_).
  for (int t = 0; t < product_threads_; ++t) {
    std::fill(scratch_[t]->product.begin(), scratch_[t]->product.end(), 0.0);
  }
  ParallelFor(data_.pool(), num_e + num_free, product_threads_, [&](int c, int k) {
    ThreadScratch* s = scratch_[c].get();
    if (k >= num_e) return ApplyFree(k - num_e, x, s);
    if (!product_rows_.empty()) {
      return kernel_ == Kernel::k2x3x6 ? ApplyEliminatedRows<6>(k, x, s)
                                       : ApplyEliminatedRows<9>(k, x, s);
    }
    switch (kernel_) {
      case Kernel::k2x3x6: return ApplyEliminated<2, 3, 6>(k, x, s);
      case Kernel::k2x3x9: return ApplyEliminated<2, 3, 9>(k, x, s);
      case Kernel::kGeneral: return ApplyEliminated<0, 0, 0>(k, x, s);
    }
  });
  // D_F x plus the threads' parts, summed in thread order (the reduced
  // system is small: the cameras).
  for (int k = 0; k < reduced_size_; ++k) y[k] = damping_[k] * x[k];
  for (int t = 0; t < product_threads_; ++t) {
    const double* part = scratch_[t]->product.data();
    for (int k = 0; k < reduced_size_; ++k) y[k] += part[k];
  }
}

template <int kF>
void NormalEquationsSolver::AddReducedProduct(const ResidualBlock& b, int p,
                                              const double* x, double* ambient,
                                              double* q) const {
  const std::vector<ParameterBlock>& params = data_.parameters();
  for (size_t slot = 0; slot < b.parameter_blocks.size(); ++slot) {
    const int j = b.parameter_blocks[slot];
    if (role_[j] != kReduced) continue;
    const ParameterBlock& pf = params[j];
    const double* d = x + f_offset_[index_[j]];
    if (pf.manifold != nullptr) {
      std::fill(ambient, ambient + pf.size, 0.0);
      AddProduct<0>(data_.plus_jacobian(j), d, pf.size, pf.tangent_size, ambient);
      AddProduct<0>(b.jacobian_pointers[slot], ambient, p, pf.size, q);
    } else {
      AddProduct<kF>(b.jacobian_pointers[slot], d, p, pf.size, q);
    }
  }
}

template <int kF>
void NormalEquationsSolver::AddReducedTransposedProduct(const ResidualBlock& b, int p,
                                                        const double* t, double* ambient,
                                                        double* product) const {
  const std::vector<ParameterBlock>& params = data_.parameters();
  for (size_t slot = 0; slot < b.parameter_blocks.size(); ++slot) {
    const int j = b.parameter_blocks[slot];
    if (role_[j] != kReduced) continue;
    const ParameterBlock& pf = params[j];
    double* out = product + f_offset_[index_[j]];
    if (pf.manifold != nullptr) {
      std::fill(ambient, ambient + pf.size, 0.0);
      AddTransposedProduct<0>(b.jacobian_pointers[slot], t, p, pf.size, ambient);
      AddTransposedProduct<0>(data_.plus_jacobian(j), ambient, pf.size, pf.tangent_size,
                              out);
    } else {
      AddTransposedProduct<kF>(b.jacobian_pointers[slot], t, p, pf.size, out);
    }
  }
}

inline void NormalEquationsSolver::WeighTwoRows(int i, const double* u,
                                               double* out) const {
  // WeighRow's arithmetic, unrolled.
  const BlockModel& m = (*models_)[i];
  const double* r = data_.residuals(i);
  const double r2 = data_.squared_norm(i);
  const double ru = r[0] * u[0] + r[1] * u[1];
  const double c = r2 > 0.0 ? (2.0 * m.beta - m.beta * m.beta) / r2 * ru : 0.0;
  const double alpha2 = m.alpha * m.alpha;
  out[0] = alpha2 * (u[0] - c * r[0]);
  out[1] = alpha2 * (u[1] - c * r[1]);
}

void NormalEquationsSolver::WeighRow(int i, const double* u, int p,
                                     double* out) const {
  const BlockModel& m = (*models_)[i];
  const double* r = data_.residuals(i);
  const double r2 = data_.squared_norm(i);
  double ru = 0.0;
  for (int row = 0; row < p; ++row) ru += r[row] * u[row];
  const double c = r2 > 0.0 ? (2.0 * m.beta - m.beta * m.beta) / r2 * ru : 0.0;
  const double alpha2 = m.alpha * m.alpha;
  for (int row = 0; row < p; ++row) out[row] = alpha2 * (u[row] - c * r[row]);
}

template <int kP, int kE, int kF>
void NormalEquationsSolver::ApplyEliminated(int e, const double* x,
                                            ThreadScratch* s) const {
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();
  const int n = kE > 0 ? kE : e_size_[e];
  const ParameterBlock& pe = data_.parameters()[e_param_[e]];
  const double* Einv = e_matrices_.data() + e_matrix_offset_[e];
  const double* P = pe.manifold != nullptr ? data_.plus_jacobian(e_param_[e]) : nullptr;
  // z = Ãᵀ_E Ã_F x (tangent of e), then w = E⁻¹ z.
  double* z = s->inverse.data();
  double* w = z + n;
  double* t = s->step.data();
  double* ambient = s->ambient.data();
  std::fill(z, z + n, 0.0);
  const int first = e_rows_start_[e], last = e_rows_start_[e + 1];
  auto jacobian_of_e = [&](const ResidualBlock& b) -> const double* {
    for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
      if (role_[b.parameter_blocks[k]] == kEliminated) return b.jacobian_pointers[k];
    }
    return nullptr;
  };

  for (int k = first; k < last; ++k) {
    const int i = e_rows_[k];
    const ResidualBlock& b = blocks[i];
    const int p = kP > 0 ? kP : b.num_residuals;
    double* q = s->row_products.data() + static_cast<size_t>(k - first) * max_residuals_;
    std::fill(q, q + p, 0.0);
    AddReducedProduct<kF>(b, p, x, ambient, q);
    WeighRow(i, q, p, t);
    const double* Je = jacobian_of_e(b);
    if (P != nullptr) {
      std::fill(ambient, ambient + pe.size, 0.0);
      AddTransposedProduct<0>(Je, t, p, pe.size, ambient);
      AddTransposedProduct<0>(P, ambient, pe.size, n, z);
    } else {
      AddTransposedProduct<kE>(Je, t, p, n, z);
    }
  }
  for (int r = 0; r < n; ++r) {
    double sum = 0.0;
    for (int c = 0; c < n; ++c) sum += Einv[r * n + c] * z[c];
    // −w: the second pass adds Ã_E (−w) to the stored Ã_F x.
    w[r] = -sum;
  }
  // The rows' Ãᵀ_F (Ã_F x − Ã_E w).
  for (int k = first; k < last; ++k) {
    const int i = e_rows_[k];
    const ResidualBlock& b = blocks[i];
    const int p = kP > 0 ? kP : b.num_residuals;
    double* q = s->row_products.data() + static_cast<size_t>(k - first) * max_residuals_;
    const double* Je = jacobian_of_e(b);
    if (P != nullptr) {
      std::fill(ambient, ambient + pe.size, 0.0);
      AddProduct<0>(P, w, pe.size, n, ambient);
      AddProduct<0>(Je, ambient, p, pe.size, q);
    } else {
      AddProduct<kE>(Je, w, p, n, q);
    }
    WeighRow(i, q, p, t);
    AddReducedTransposedProduct<kF>(b, p, t, ambient, s->product.data());
  }
}

template <int kF>
void NormalEquationsSolver::ApplyEliminatedRows(int e, const double* x,
                                                ThreadScratch* s) const {
  constexpr int kE = 3;
  const double* Einv = e_matrices_.data() + e_matrix_offset_[e];
  const int first = e_rows_start_[e], last = e_rows_start_[e + 1];
  double* q_all = s->row_products.data();
  double t[2];
  double z[kE] = {0.0, 0.0, 0.0};
  for (int k = first; k < last; ++k) {
    const ProductRow& row = product_rows_[k];
    double* q = q_all + 2 * (k - first);
    q[0] = q[1] = 0.0;
    if (row.f_offset >= 0) {
      AddProduct<kF>(row.je + row.jf_delta, x + row.f_offset, 2, kF, q);
    }
    WeighTwoRows(e_rows_[k], q, t);
    AddTransposedProduct<kE>(row.je, t, 2, kE, z);
  }
  double w[kE];
  for (int r = 0; r < kE; ++r) {
    double sum = 0.0;
    for (int c = 0; c < kE; ++c) sum += Einv[r * kE + c] * z[c];
    w[r] = -sum;
  }
  double* product = s->product.data();
  for (int k = first; k < last; ++k) {
    const ProductRow& row = product_rows_[k];
    if (row.f_offset < 0) continue;
    double* q = q_all + 2 * (k - first);
    AddProduct<kE>(row.je, w, 2, kE, q);
    WeighTwoRows(e_rows_[k], q, t);
    AddTransposedProduct<kF>(row.je + row.jf_delta, t, 2, kF, product + row.f_offset);
  }
}

namespace {

// product += Ãᵀ (Ã x) for one row: Ã p × columns (row-major), column c
// at coordinate index[c] of x and of the product. kP, kC: sizes known at
// compile time (0: read at run time), for the pose graphs' edges, whose
// loops are otherwise too short to pay for their overhead.
template <int kP, int kC>
void RowNormalProduct(const double* __restrict a, int runtime_p, int runtime_columns,
                      const int* __restrict index, const double* __restrict x,
                      double* __restrict xg, double* __restrict tg,
                      double* __restrict product) {
  const int p = kP > 0 ? kP : runtime_p;
  const int columns = kC > 0 ? kC : runtime_columns;
  for (int c = 0; c < columns; ++c) {
    xg[c] = x[index[c]];
    tg[c] = 0.0;
  }
  for (int row = 0; row < p; ++row) {
    const double* ar = a + row * columns;
    double q = 0.0;
    for (int c = 0; c < columns; ++c) q += ar[c] * xg[c];
    for (int c = 0; c < columns; ++c) tg[c] += ar[c] * q;
  }
  for (int c = 0; c < columns; ++c) product[index[c]] += tg[c];
}

}  // namespace

void NormalEquationsSolver::ApplyFree(int k, const double* x,
                                      ThreadScratch* s) const {
  const int p = data_.residual_blocks()[free_rows_[k]].num_residuals;
  const int columns = FreeColumns(k);
  const double* a = free_jacobians_.data() + free_jacobian_start_[k];
  const int* index = free_column_index_.data() + free_column_start_[k];
  double* xg = s->gather.data();
  double* tg = xg + max_columns_;
  double* product = s->product.data();
  if (p == 3 && columns == 6) {  // 2-d edges: (x, y, θ) of two poses
    RowNormalProduct<3, 6>(a, p, columns, index, x, xg, tg, product);
  } else if (p == 6 && columns == 12) {  // 3-d edges
    RowNormalProduct<6, 12>(a, p, columns, index, x, xg, tg, product);
  } else {
    RowNormalProduct<0, 0>(a, p, columns, index, x, xg, tg, product);
  }
}

}  // namespace internal
}  // namespace ceres_asker
