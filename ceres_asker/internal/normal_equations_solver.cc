// NormalEquationsSolver's step (normal_equations_solver.h): the per-block
// model Jacobians, the elimination of each eliminated block into the
// threads' reduced systems, their sum, the damping and right-hand side, the
// reduced solve (by the ReducedSystemSolver the structure chose) and the
// back-substitution of the eliminated blocks.
#include "ceres_asker/internal/normal_equations_solver.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "ceres_asker/internal/normal_equations_scratch.h"

#include "Eigen/Core"
#include "ceres/manifold.h"

namespace ceres_asker {
namespace internal {

template <int kP>
int NormalEquationsSolver::ModelJacobian(int block, const BlockModel& m,
                                         ThreadScratch* s) const {
  const ResidualBlock& b = data_.residual_blocks()[block];
  const std::vector<ParameterBlock>& params = data_.parameters();
  const int p = kP > 0 ? kP : b.num_residuals;
  const double* __restrict r = data_.residuals(block);
  const double r2 = data_.squared_norm(block);
  const double beta_over_r2 = r2 > 0.0 ? m.beta / r2 : 0.0;
  const int num_slots = static_cast<int>(b.parameter_blocks.size());
  int columns = 0;
  for (int k = 0; k < num_slots; ++k) {
    const int j = b.parameter_blocks[k];
    if (role_[j] == kConstant) {
      s->slot_column[k] = -1;
      s->slot_width[k] = 0;
      continue;
    }
    s->slot_column[k] = columns;
    s->slot_width[k] = params[j].tangent_size;
    columns += params[j].tangent_size;
  }
  s->columns = columns;
  double* __restrict a = s->a.data();
  for (int k = 0; k < num_slots; ++k) {
    if (s->slot_column[k] < 0) continue;
    const ParameterBlock& q = params[b.parameter_blocks[k]];
    const double* __restrict J = b.jacobian_pointers[k];
    const int n = q.size;
    // Straight into A, or (manifold blocks) into the ambient scratch first.
    double* out = q.manifold == nullptr ? a + s->slot_column[k] : s->ambient.data();
    ModelJacobianBlock(m, beta_over_r2, r, p, J, n, out,
                       q.manifold == nullptr ? columns : n);
    if (q.manifold != nullptr) {
      const double* P = data_.plus_jacobian(b.parameter_blocks[k]);
      const int t = q.tangent_size;
      for (int row = 0; row < p; ++row) {
        for (int c = 0; c < t; ++c) {
          double v = 0.0;
          for (int x = 0; x < n; ++x) v += out[row * n + x] * P[x * t + c];
          a[row * columns + s->slot_column[k] + c] = v;
        }
      }
    }
  }
  for (int row = 0; row < p; ++row) s->e[row] = m.epsilon * r[row];
  return columns;
}

template <int kP, int kF>
void NormalEquationsSolver::AccumulateReduced(int block,
                                              ThreadScratch* s) const {
  const ResidualBlock& b = data_.residual_blocks()[block];
  const int p = kP > 0 ? kP : b.num_residuals;
  const int columns = s->columns;
  const double* a = s->a.data();
  const int num_slots = static_cast<int>(b.parameter_blocks.size());
  for (int x = 0; x < num_slots; ++x) {
    const int jx = b.parameter_blocks[x];
    if (role_[jx] != kReduced) continue;
    const int fx = index_[jx];
    const int cx = s->slot_column[x];
    const int wx = kF > 0 ? kF : s->slot_width[x];
    double* g = s->gradient.data() + f_offset_[fx];
    double* norms = s->column_norms.data() + f_offset_[fx];
    if constexpr (kP > 0 && kF > 0) {
      {
        // A block with one reduced parameter block (bundle adjustment:
        // camera and point): its only pair is the diagonal block.
        bool single = true;
        for (int y = 0; y < num_slots; ++y) {
          if (y != x && role_[b.parameter_blocks[y]] == kReduced) single = false;
        }
        if (single) {
          using Stride = Eigen::OuterStride<>;
          Eigen::Map<const Eigen::Matrix<double, kP, kF, Eigen::RowMajor>, 0, Stride>
              af(a + cx, Stride(columns));
          Eigen::Map<const Eigen::Matrix<double, kP, 1>> ev(s->e.data());
          Eigen::Map<Eigen::Matrix<double, kF, 1>>(g).noalias() += af.transpose() * ev;
          Eigen::Map<Eigen::Matrix<double, 1, kF>>(norms) +=
              af.colwise().squaredNorm();
          const int first = colptr_[f_offset_[fx]];
          const int height = colptr_[f_offset_[fx] + 1] - first;
          Eigen::Map<Eigen::Matrix<double, kF, kF>, 0, Stride> block(
              s->values + first + PairOffset(fx, fx), Stride(height));
          block.noalias() += af.transpose() * af;
          return;
        }
      }
    }
    for (int c = 0; c < wx; ++c) {
      double dot = 0.0, sq = 0.0;
      for (int row = 0; row < p; ++row) {
        const double v = a[row * columns + cx + c];
        dot += v * s->e[row];
        sq += v * v;
      }
      g[c] += dot;
      norms[c] += sq;
    }
    for (int y = x; y < num_slots; ++y) {
      const int jy = b.parameter_blocks[y];
      if (role_[jy] != kReduced) continue;
      const int fy = index_[jy];
      if (iterative_ && fy != fx) continue;  // the diagonal blocks only
      const int offset = PairOffset(std::min(fx, fy), std::max(fx, fy));
      // Block (row ru, column cu) of the upper triangle gets A_ruᵀ A_cu.
      const bool swap = fx > fy;
      const int ru = swap ? y : x, cu = swap ? x : y;
      const int fc = swap ? fx : fy;
      const int col0 = s->slot_column[cu], row0 = s->slot_column[ru];
      const int wc = kF > 0 ? kF : s->slot_width[cu];
      const int wr = kF > 0 ? kF : s->slot_width[ru];
      for (int c = 0; c < wc; ++c) {
        double* column = s->values + colptr_[f_offset_[fc] + c] + offset;
        for (int r = 0; r < wr; ++r) {
          double v = 0.0;
          for (int row = 0; row < p; ++row) {
            v += a[row * columns + row0 + r] * a[row * columns + col0 + c];
          }
          column[r] += v;
        }
      }
    }
  }
}

template <int kP, int kE, int kF>
bool NormalEquationsSolver::EliminateBlock(int e, double lambda, double floor,
                                           ThreadScratch* s) {
  // With kP, kE, kF > 0 every size is a compile-time constant and the small
  // products are Eigen's fixed-size ones.
  constexpr bool kFixed = kP > 0 && kE > 0 && kF > 0;
  const int n = kE > 0 ? kE : e_size_[e];
  double* __restrict E = e_matrices_.data() + e_matrix_offset_[e];
  double* __restrict g = e_vectors_.data() + e_vector_offset_[e];
  const int c0 = chunk_start_[e], c1 = chunk_start_[e + 1];
  // The couplings live only while their block is eliminated (the
  // back-substitution recomputes what it needs from the Jacobians), so the
  // memory they take is one chunk's per thread, not one per observation.
  double* couplings = s->couplings.data() - coupling_offset_[c0];
  std::fill(E, E + n * n, 0.0);
  std::fill(g, g + n, 0.0);
  std::fill(s->couplings.begin(),
            s->couplings.begin() + (coupling_offset_[c1] - coupling_offset_[c0]), 0.0);
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();

  // E = Σ A_eᵀ A_e, g = Σ A_eᵀ ẽ and, per coupled reduced block x,
  // C_x = Σ A_eᵀ A_x (n × f_x, row-major).
  for (int k = e_rows_start_[e]; k < e_rows_start_[e + 1]; ++k) {
    const int i = e_rows_[k];
    const ResidualBlock& b = blocks[i];
    const int p = kP > 0 ? kP : b.num_residuals;
    // The models were computed by Solve() before this pass.
    ModelJacobian<kP>(i, (*models_)[i], s);
    const int columns = s->columns;
    const double* __restrict a = s->a.data();
    const double* __restrict ev = s->e.data();
    int ce = -1;
    for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
      if (role_[b.parameter_blocks[x]] == kEliminated) ce = s->slot_column[x];
    }
    if constexpr (kFixed) {
      using Stride = Eigen::OuterStride<>;
      Eigen::Map<const Eigen::Matrix<double, kP, kE, Eigen::RowMajor>, 0, Stride>
          ae(a + ce, Stride(columns));
      Eigen::Map<const Eigen::Matrix<double, kP, 1>> evm(ev);
      Eigen::Map<Eigen::Matrix<double, kE, kE, Eigen::RowMajor>> em(E);
      Eigen::Map<Eigen::Matrix<double, kE, 1>> gm(g);
      em.noalias() += ae.transpose() * ae;
      gm.noalias() += ae.transpose() * evm;
      for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
        const int slot = chunk_slot_[slot_start_[i] + x];
        if (slot < 0) continue;
        Eigen::Map<const Eigen::Matrix<double, kP, kF, Eigen::RowMajor>, 0, Stride>
            ax(a + s->slot_column[x], Stride(columns));
        Eigen::Map<Eigen::Matrix<double, kE, kF, Eigen::RowMajor>> cm(
            couplings + coupling_offset_[slot]);
        cm.noalias() += ae.transpose() * ax;
      }
      AccumulateReduced<kP, kF>(i, s);
      continue;
    }
    for (int r = 0; r < n; ++r) {
      double dot = 0.0;
      for (int row = 0; row < p; ++row) dot += a[row * columns + ce + r] * ev[row];
      g[r] += dot;
      for (int c = 0; c <= r; ++c) {
        double v = 0.0;
        for (int row = 0; row < p; ++row) {
          v += a[row * columns + ce + r] * a[row * columns + ce + c];
        }
        E[r * n + c] += v;
      }
    }
    for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
      const int slot = chunk_slot_[slot_start_[i] + x];
      if (slot < 0) continue;
      double* __restrict C = couplings + coupling_offset_[slot];
      const int cx = s->slot_column[x];
      const int fx = kF > 0 ? kF : s->slot_width[x];
      for (int row = 0; row < p; ++row) {
        const double* __restrict ax = a + row * columns + cx;
        for (int m = 0; m < n; ++m) {
          const double am = a[row * columns + ce + m];
          for (int r = 0; r < fx; ++r) C[m * fx + r] += am * ax[r];
        }
      }
    }
    AccumulateReduced<kP, kF>(i, s);
  }
  for (int r = 0; r < n; ++r) {
    s->gradient_max = std::max(s->gradient_max, std::abs(g[r]));
    // The generic loop fills the lower triangle, the fixed one all of E.
    if constexpr (!kFixed) {
      for (int c = 0; c < r; ++c) E[c * n + r] = E[r * n + c];
    }
    const double damping =
        scale_damping_
            ? lambda * UpdateDampingScale(
                           E[r * n + r],
                           &eliminated_damping_scale_[e_vector_offset_[e] + r])
            : lambda;
    E[r * n + r] += std::max(damping, floor * E[r * n + r]);
  }
  if (!InvertPositiveDefinite<kE>(E, n, s->inverse.data())) return false;

  // V_x = E⁻¹ C_x (n × f_x). The right-hand side gains V_xᵀ g and block
  // (x, y) of the reduced matrix loses V_xᵀ C_y = C_xᵀ E⁻¹ C_y.
  double* __restrict w = s->w.data();
  const int base = coupling_offset_[c0];
  if constexpr (kFixed) {
    using EMatrix = Eigen::Matrix<double, kE, kE, Eigen::RowMajor>;
    using Coupling = Eigen::Matrix<double, kE, kF, Eigen::RowMajor>;
    Eigen::Map<const EMatrix> einv(E);
    Eigen::Map<const Eigen::Matrix<double, kE, 1>> gm(g);
    for (int x = c0; x < c1; ++x) {
      Eigen::Map<const Coupling> cm(couplings + coupling_offset_[x]);
      Eigen::Map<Coupling> vm(w + coupling_offset_[x] - base);
      vm.noalias() = einv * cm;
      Eigen::Map<Eigen::Matrix<double, kF, 1>>(s->schur_rhs.data() +
                                               f_offset_[chunk_[x]])
          .noalias() += vm.transpose() * gm;
    }
    for (int x = c0; x < c1 && diagonal_schur_correction_; ++x) {
      Eigen::Map<const Coupling> vm(w + coupling_offset_[x] - base);
      for (int y = x; y < (iterative_ ? x + 1 : c1); ++y) {
        const int by = chunk_[y];
        const int first = colptr_[f_offset_[by]];
        const int height = colptr_[f_offset_[by] + 1] - first;
        Eigen::Map<Eigen::Matrix<double, kF, kF>, 0, Eigen::OuterStride<>> block(
            s->values + first + PairOffset(chunk_[x], by),
            Eigen::OuterStride<>(height));
        Eigen::Map<const Coupling> cm(couplings + coupling_offset_[y]);
        block.noalias() -= vm.transpose() * cm;
      }
    }
    return true;
  }
  for (int x = c0; x < c1; ++x) {
    const int fx = kF > 0 ? kF : f_size_[chunk_[x]];
    const double* __restrict C = couplings + coupling_offset_[x];
    double* __restrict V = w + coupling_offset_[x] - base;
    double* __restrict rhs = s->schur_rhs.data() + f_offset_[chunk_[x]];
    for (int k = 0; k < n; ++k) {
      double* __restrict vk = V + k * fx;
      for (int r = 0; r < fx; ++r) vk[r] = 0.0;
      for (int m = 0; m < n; ++m) {
        const double em = E[k * n + m];
        for (int r = 0; r < fx; ++r) vk[r] += em * C[m * fx + r];
      }
      for (int r = 0; r < fx; ++r) rhs[r] += vk[r] * g[k];
    }
  }
  for (int x = c0; x < c1 && diagonal_schur_correction_; ++x) {
    const int fx = kF > 0 ? kF : f_size_[chunk_[x]];
    const double* __restrict V = w + coupling_offset_[x] - base;
    for (int y = x; y < (iterative_ ? x + 1 : c1); ++y) {
      const int by = chunk_[y];
      const int fy = kF > 0 ? kF : f_size_[by];
      const double* __restrict C = couplings + coupling_offset_[y];
      // Every column of a block column has the same height.
      const int first = colptr_[f_offset_[by]];
      const int height = colptr_[f_offset_[by] + 1] - first;
      double* __restrict block = s->values + first + PairOffset(chunk_[x], by);
      for (int c = 0; c < fy; ++c) {
        double* __restrict column = block + c * height;
        for (int k = 0; k < n; ++k) {
          const double ck = C[k * fy + c];
          const double* __restrict vk = V + k * fx;
          for (int r = 0; r < fx; ++r) column[r] -= vk[r] * ck;
        }
      }
    }
  }
  return true;
}

void NormalEquationsSolver::BackSubstitute(int e, double* tangent_delta,
                                           ThreadScratch* s) const {
  switch (kernel_) {
    case Kernel::k2x3x6: return BackSubstitute<2, 3>(e, tangent_delta, s);
    case Kernel::k2x3x9: return BackSubstitute<2, 3>(e, tangent_delta, s);
    case Kernel::kGeneral: break;
  }
  BackSubstitute<0, 0>(e, tangent_delta, s);
}

template <int kP, int kE>
void NormalEquationsSolver::BackSubstitute(int e, double* tangent_delta,
                                           ThreadScratch* s) const {
  // With Ã = α M J P and M = I − (β/‖r‖²) r rᵀ (symmetric),
  // Ã_eᵀ Σ_x Ã_x δ_x = α² P_eᵀ J_eᵀ M² Σ_x J_x P_x δ_x, and
  // M² = I − ((2β − β²)/‖r‖²) r rᵀ: computed from the raw Jacobians,
  // without forming Ã again.
  const int n = kE > 0 ? kE : e_size_[e];
  const double* E = e_matrices_.data() + e_matrix_offset_[e];
  double* rhs = s->inverse.data();
  std::copy(e_vectors_.data() + e_vector_offset_[e],
            e_vectors_.data() + e_vector_offset_[e] + n, rhs);
  const std::vector<ParameterBlock>& params = data_.parameters();
  const ParameterBlock& pe = params[e_param_[e]];
  double* z = s->step.data();
  double* ambient = s->ambient.data();
  for (int k = e_rows_start_[e]; k < e_rows_start_[e + 1]; ++k) {
    const int i = e_rows_[k];
    const ResidualBlock& b = data_.residual_blocks()[i];
    const int p = kP > 0 ? kP : b.num_residuals;
    std::fill(z, z + p, 0.0);
    int slot_e = -1;
    for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
      const int j = b.parameter_blocks[x];
      if (role_[j] == kEliminated) slot_e = static_cast<int>(x);
      if (role_[j] != kReduced) continue;
      const ParameterBlock& q = params[j];
      const double* d = tangent_delta + q.tangent_offset;
      if (q.manifold != nullptr) {
        const double* P = data_.plus_jacobian(j);
        for (int a = 0; a < q.size; ++a) {
          double sum = 0.0;
          for (int c = 0; c < q.tangent_size; ++c) sum += P[a * q.tangent_size + c] * d[c];
          ambient[a] = sum;
        }
        d = ambient;
      }
      const double* J = b.jacobian_pointers[x];
      for (int row = 0; row < p; ++row) {
        double sum = 0.0;
        for (int c = 0; c < q.size; ++c) sum += J[row * q.size + c] * d[c];
        z[row] += sum;
      }
    }
    WeighRow(i, z, p, z);  // in place: WeighRow reads all of u first
    const double* J = b.jacobian_pointers[slot_e];
    if (pe.manifold == nullptr) {
      for (int col = 0; col < n; ++col) {
        double sum = 0.0;
        for (int row = 0; row < p; ++row) sum += J[row * n + col] * z[row];
        rhs[col] += sum;
      }
    } else {
      for (int a = 0; a < pe.size; ++a) {
        double sum = 0.0;
        for (int row = 0; row < p; ++row) sum += J[row * pe.size + a] * z[row];
        ambient[a] = sum;
      }
      const double* P = data_.plus_jacobian(e_param_[e]);
      for (int col = 0; col < n; ++col) {
        double sum = 0.0;
        for (int a = 0; a < pe.size; ++a) sum += P[a * n + col] * ambient[a];
        rhs[col] += sum;
      }
    }
  }
  double* out = tangent_delta + pe.tangent_offset;
  for (int r = 0; r < n; ++r) {
    double sum = 0.0;
    for (int c = 0; c < n; ++c) sum += E[r * n + c] * rhs[c];
    out[r] = -sum;
  }
}

void NormalEquationsSolver::AccumulateScalarRow(int block, const ScalarRow& row,
                                                const BlockModel& m,
                                                ThreadScratch* s) const {
  // ModelJacobian<0> and AccumulateReduced<0, 0> for p = 1 and one slot,
  // operation for operation (the accumulations start from 0.0 as theirs
  // do, so that even the sign of a zero is theirs).
  const ResidualBlock& b = data_.residual_blocks()[block];
  const double* r = data_.residuals(block);
  const double r2 = data_.squared_norm(block);
  const double beta_over_r2 = r2 > 0.0 ? m.beta / r2 : 0.0;
  const int w = f_size_[row.fx];
  double* __restrict a = s->a.data();
  ModelJacobianBlock(m, beta_over_r2, r, 1, b.jacobian_pointers[row.slot], w, a, w);
  const double e = m.epsilon * r[0];
  double* g = s->gradient.data() + f_offset_[row.fx];
  double* norms = s->column_norms.data() + f_offset_[row.fx];
  for (int c = 0; c < w; ++c) {
    double dot = 0.0, sq = 0.0;
    dot += a[c] * e;
    sq += a[c] * a[c];
    g[c] += dot;
    norms[c] += sq;
  }
  for (int c = 0; c < w; ++c) {
    double* column = s->values + colptr_[f_offset_[row.fx] + c] + row.diagonal;
    for (int rr = 0; rr < w; ++rr) {
      double v = 0.0;
      v += a[rr] * a[c];
      column[rr] += v;
    }
  }
}

void NormalEquationsSolver::StoreFreeJacobian(int k, const ThreadScratch& s) {
  if (free_jacobians_.empty()) return;
  const double* a = s.a.data();
  std::copy(a, a + (free_jacobian_start_[k + 1] - free_jacobian_start_[k]),
            free_jacobians_.data() + free_jacobian_start_[k]);
}

int NormalEquationsSolver::PairOffset(int a, int b) const {
  if (!pair_table_.empty()) {
    return pair_table_[static_cast<size_t>(b) * (b + 1) / 2 + a];
  }
  return BlockRowOffset(block_col_start_, block_rows_, block_row_offset_, a, b);
}

bool NormalEquationsSolver::Eliminate(int e, double lambda, double floor,
                                      ThreadScratch* s) {
  // The sizes of bundle adjustment with 2-d residuals, 3-d points and 6- or
  // 9-d cameras are compiled in, so that their loops unroll.
  switch (kernel_) {
    case Kernel::k2x3x6: return EliminateBlock<2, 3, 6>(e, lambda, floor, s);
    case Kernel::k2x3x9: return EliminateBlock<2, 3, 9>(e, lambda, floor, s);
    case Kernel::kGeneral: break;
  }
  return EliminateBlock<0, 0, 0>(e, lambda, floor, s);
}

void NormalEquationsSolver::ScaleDampingByColumnNorms() {
  scale_damping_ = true;
  damping_scales_set_ = false;
  reduced_damping_scale_.assign(reduced_size_, 0.0);
  eliminated_damping_scale_.assign(e_vectors_.size(), 0.0);
}

bool NormalEquationsSolver::Solve(const BlockModeler* modeler,
                                  std::vector<BlockModel>* models,
                                  double lambda, double relative_damping_floor,
                                  double* tangent_delta,
                                  double* gradient_max_norm,
                                  std::string* message) {
  const int num_blocks = static_cast<int>(data_.residual_blocks().size());
  const int num_e = static_cast<int>(e_size_.size());
  const int num_free = static_cast<int>(free_rows_.size());
  const int nnz = colptr_[reduced_size_];
  models_ = models;
  bool failed = false;

  // Four passes, each split into one fixed chunk per thread: chunk c
  // accumulates into scratch_[c] whichever thread runs it.
  ThreadPool* pool = data_.pool();
  ParallelFor(pool, num_threads_, [&](int, int t) {
    ThreadScratch* s = scratch_[t].get();
    if (s->values != nullptr) std::fill(s->values, s->values + nnz, 0.0);
    std::fill(s->gradient.begin(), s->gradient.end(), 0.0);
    std::fill(s->column_norms.begin(), s->column_norms.end(), 0.0);
    std::fill(s->schur_rhs.begin(), s->schur_rhs.end(), 0.0);
    s->gradient_max = 0.0;
    s->failed_block = -1;
  });
  if (modeler != nullptr) {
    modeler->PrepareModels();
    ParallelFor(pool, num_blocks, [&](int, int i) {
      (*models)[i] = modeler->Model(i, data_.squared_norm(i));
    });
  }
  ParallelFor(pool, num_e, [&](int c, int e) {
    ThreadScratch* s = scratch_[c].get();
    if (s->failed_block >= 0) return;
    if (!Eliminate(e, lambda, relative_damping_floor, s)) s->failed_block = e_param_[e];
  });
  const bool scalar_rows = scalar_rows_enabled_ && !scalar_rows_.empty();
  ParallelFor(pool, num_free, [&](int c, int k) {
    ThreadScratch* s = scratch_[c].get();
    const int i = free_rows_[k];
    if (scalar_rows && scalar_rows_[k].slot >= 0) {
      AccumulateScalarRow(i, scalar_rows_[k], (*models)[i], s);
    } else {
      ModelJacobian<0>(i, (*models)[i], s);
      AccumulateReduced<0, 0>(i, s);
    }
    StoreFreeJacobian(k, *s);
  });
  double gradient_max = 0.0;
  int failed_block = -1;
  for (const auto& s : scratch_) {
    gradient_max = std::max(gradient_max, s->gradient_max);
    if (failed_block < 0) failed_block = s->failed_block;
  }
  failed = failed_block >= 0;

  // The threads' accumulators, summed in thread order.
  ThreadScratch* total = scratch_[0].get();
  if (num_threads_ > 1) {
    ParallelFor(pool, nnz, [&](int, int k) {
      double v = total->values[k];
      for (int t = 1; t < num_threads_; ++t) v += scratch_[t]->values[k];
      total->values[k] = v;
    });
    for (int t = 1; t < num_threads_; ++t) {
      for (int k = 0; k < reduced_size_; ++k) {
        total->gradient[k] += scratch_[t]->gradient[k];
        total->column_norms[k] += scratch_[t]->column_norms[k];
        total->schur_rhs[k] += scratch_[t]->schur_rhs[k];
      }
    }
  }
  for (int k = 0; k < reduced_size_; ++k) {
    gradient_max = std::max(gradient_max, std::abs(total->gradient[k]));
  }
  *gradient_max_norm = gradient_max;
  if (failed) {
    if (message != nullptr) {
      std::ostringstream out;
      out << "the damped normal matrix of eliminated parameter block "
          << failed_block << " is not positive definite";
      *message = out.str();
    }
    return false;
  }

  if (reduced_size_ > 0) {
    // D_F on the diagonal (of the matrix CHOLMOD factors, or of the
    // preconditioner's blocks) and the reduced right-hand side.
    double* rhs = reduced_solver_->rhs();
    for (int b = 0; b < static_cast<int>(f_size_.size()); ++b) {
      for (int c = 0; c < f_size_[b]; ++c) {
        const int k = f_offset_[b] + c;
        // The diagonal entry sits in column k at the diagonal block's row
        // offset, which is the last block of the column.
        double* column = total->values + colptr_[k + 1] - f_size_[b];
        const double c_k = total->column_norms[k];
        const double damping =
            scale_damping_ ? lambda * UpdateDampingScale(c_k, &reduced_damping_scale_[k])
                           : lambda;
        const double d = std::max(damping, relative_damping_floor * c_k);
        column[c] += d;
        if (iterative_) damping_[k] = d;
        rhs[k] = total->schur_rhs[k] - total->gradient[k];
      }
    }
    damping_scales_set_ = scale_damping_;
    if (subset_solver_ != nullptr && !FactorSubset(message)) {
      last_iterations_ = 0;
      return false;
    }
    const bool solved = reduced_solver_->Solve(message);
    last_iterations_ = reduced_solver_->num_iterations();
    if (!solved) return false;
    if (subset_failed_) {
      if (message != nullptr) {
        *message = "the SUBSET preconditioner's solve failed after its factorisation";
      }
      return false;
    }
    const double* x = reduced_solver_->solution();
    for (int b = 0; b < static_cast<int>(f_size_.size()); ++b) {
      const ParameterBlock& q = data_.parameters()[f_param_[b]];
      std::copy(x + f_offset_[b], x + f_offset_[b] + f_size_[b],
                tangent_delta + q.tangent_offset);
    }
  } else {
    damping_scales_set_ = scale_damping_;
    last_iterations_ = 0;
  }

  // Back-substitution: δ_e = −E⁻¹ (g_e + Σ_rows A_eᵀ Σ_x A_x δ_x).
  ParallelFor(pool, num_e, [&](int c, int e) {
    BackSubstitute(e, tangent_delta, scratch_[c].get());
  });
  return true;
}

}  // namespace internal
}  // namespace ceres_asker
