#include "ceres_asker/internal/normal_equations_solver.h"
#include "ceres_asker/internal/normal_equations_scratch.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "Eigen/Core"
#include "ceres/manifold.h"
#include "cholmod.h"

namespace ceres_asker {
namespace internal {

struct NormalEquationsSolver::Cholmod {
  cholmod_common common;
  cholmod_sparse* matrix = nullptr;
  cholmod_factor* factor = nullptr;
  cholmod_dense* rhs = nullptr;
  cholmod_dense* solution = nullptr;
  cholmod_dense* work_y = nullptr;
  cholmod_dense* work_e = nullptr;

  Cholmod() {
    cholmod_start(&common);
    // Failures are reported through Solve()'s message, not printed.
    common.print = 0;
    // One fill-reducing ordering, always the same: the analysis is done
    // once and the factorisation must not depend on a heuristic's mood.
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_AMD;
    common.postorder = 1;
  }
  ~Cholmod() {
    cholmod_free_dense(&work_e, &common);
    cholmod_free_dense(&work_y, &common);
    cholmod_free_dense(&solution, &common);
    cholmod_free_dense(&rhs, &common);
    cholmod_free_factor(&factor, &common);
    cholmod_free_sparse(&matrix, &common);
    cholmod_finish(&common);
  }
};

NormalEquationsSolver::NormalEquationsSolver(
    const ProblemData& data, bool eliminate,
    const ceres::ParameterBlockOrdering* ordering,
    const IterativeOptions* iterative)
    : data_(data), num_threads_(std::max(1, data.num_threads())) {
  if (iterative != nullptr) {
    iterative_ = true;
    iterative_options_ = *iterative;
    diagonal_schur_correction_ = iterative->preconditioner == ceres::SCHUR_JACOBI;
  }
  BuildStructure(eliminate, ordering);
}

NormalEquationsSolver::~NormalEquationsSolver() = default;

void NormalEquationsSolver::ChooseEliminated(
    bool eliminate, const ceres::ParameterBlockOrdering* ordering,
    std::vector<char>* eliminated) {
  const std::vector<ParameterBlock>& params = data_.parameters();
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();
  const int num_params = static_cast<int>(params.size());
  eliminated->assign(num_params, 0);
  if (!eliminate) return;
  auto variable = [&](int j) {
    return !params[j].constant && params[j].tangent_size > 0;
  };

  if (ordering != nullptr && ordering->NumGroups() >= 2) {
    std::unordered_map<const double*, int> index_of;
    for (int j = 0; j < num_params; ++j) index_of[params[j].values] = j;
    for (double* values : ordering->group_to_elements().begin()->second) {
      auto it = index_of.find(values);
      if (it != index_of.end() && variable(it->second)) {
        (*eliminated)[it->second] = 1;
      }
    }
    for (size_t i = 0; i < blocks.size(); ++i) {
      int count = 0;
      for (int j : blocks[i].parameter_blocks) count += (*eliminated)[j];
      if (count > 1) {
        std::ostringstream out;
        out << "the first group of linear_solver_ordering is not an "
               "independent set: residual block "
            << i << " depends on " << count << " of its parameter blocks";
        error_ = out.str();
        return;
      }
    }
    return;
  }

  // The Hessian's block graph, then the greedy independent set.
  std::vector<std::vector<int>> neighbours(num_params);
  for (const ResidualBlock& b : blocks) {
    for (int x : b.parameter_blocks) {
      if (!variable(x)) continue;
      for (int y : b.parameter_blocks) {
        if (y != x && variable(y)) neighbours[x].push_back(y);
      }
    }
  }
  std::vector<int> order;
  for (int j = 0; j < num_params; ++j) {
    std::vector<int>& n = neighbours[j];
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    if (variable(j)) order.push_back(j);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return neighbours[a].size() < neighbours[b].size();
  });
  std::vector<char> excluded(num_params, 0);
  for (int j : order) {
    if (excluded[j]) continue;
    (*eliminated)[j] = 1;
    for (int n : neighbours[j]) excluded[n] = 1;
  }
}

void NormalEquationsSolver::BuildStructure(
    bool eliminate, const ceres::ParameterBlockOrdering* ordering) {
  const std::vector<ParameterBlock>& params = data_.parameters();
  const std::vector<ResidualBlock>& blocks = data_.residual_blocks();
  const int num_params = static_cast<int>(params.size());
  const int num_blocks = static_cast<int>(blocks.size());

  std::vector<char> eliminated;
  ChooseEliminated(eliminate, ordering, &eliminated);
  if (!ok()) return;

  role_.assign(num_params, kConstant);
  index_.assign(num_params, -1);
  for (int j = 0; j < num_params; ++j) {
    const ParameterBlock& p = params[j];
    if (p.constant || p.tangent_size == 0) continue;
    if (eliminated[j]) {
      role_[j] = kEliminated;
      index_[j] = static_cast<int>(e_param_.size());
      e_param_.push_back(j);
      e_size_.push_back(p.tangent_size);
    } else {
      role_[j] = kReduced;
      index_[j] = static_cast<int>(f_param_.size());
      f_param_.push_back(j);
      f_offset_.push_back(reduced_size_);
      f_size_.push_back(p.tangent_size);
      reduced_size_ += p.tangent_size;
    }
  }
  const int num_e = static_cast<int>(e_param_.size());
  const int num_f = static_cast<int>(f_param_.size());

  // Rows of each eliminated block, and the free rows.
  std::vector<int> block_of_row(num_blocks, -1);
  std::vector<int> e_count(num_e + 1, 0);
  slot_start_.assign(num_blocks + 1, 0);
  for (int i = 0; i < num_blocks; ++i) {
    const ResidualBlock& b = blocks[i];
    slot_start_[i + 1] = slot_start_[i] + static_cast<int>(b.parameter_blocks.size());
    int columns = 0;
    for (int j : b.parameter_blocks) {
      if (role_[j] == kEliminated) block_of_row[i] = index_[j];
      if (role_[j] != kConstant) {
        columns += params[j].tangent_size;
        max_ambient_ = std::max(max_ambient_, params[j].size);
      }
    }
    max_residuals_ = std::max(max_residuals_, b.num_residuals);
    max_columns_ = std::max(max_columns_, columns);
    if (block_of_row[i] >= 0) {
      ++e_count[block_of_row[i] + 1];
    } else if (columns > 0) {
      free_rows_.push_back(i);
    }
  }
  e_rows_start_.assign(num_e + 1, 0);
  for (int e = 0; e < num_e; ++e) e_rows_start_[e + 1] = e_rows_start_[e] + e_count[e + 1];
  e_rows_.resize(e_rows_start_[num_e]);
  {
    std::vector<int> fill(e_rows_start_.begin(), e_rows_start_.end() - 1);
    for (int i = 0; i < num_blocks; ++i) {
      if (block_of_row[i] >= 0) e_rows_[fill[block_of_row[i]]++] = i;
    }
  }

  // Chunks: the reduced blocks coupled to each eliminated block, sorted.
  chunk_slot_.assign(slot_start_[num_blocks], -1);
  chunk_start_.assign(num_e + 1, 0);
  std::vector<int> chunk;
  for (int e = 0; e < num_e; ++e) {
    chunk.clear();
    for (int r = e_rows_start_[e]; r < e_rows_start_[e + 1]; ++r) {
      for (int j : blocks[e_rows_[r]].parameter_blocks) {
        if (role_[j] == kReduced) chunk.push_back(index_[j]);
      }
    }
    std::sort(chunk.begin(), chunk.end());
    chunk.erase(std::unique(chunk.begin(), chunk.end()), chunk.end());
    chunk_start_[e + 1] = chunk_start_[e] + static_cast<int>(chunk.size());
    chunk_.insert(chunk_.end(), chunk.begin(), chunk.end());
    for (int r = e_rows_start_[e]; r < e_rows_start_[e + 1]; ++r) {
      const int i = e_rows_[r];
      const ResidualBlock& b = blocks[i];
      for (size_t k = 0; k < b.parameter_blocks.size(); ++k) {
        const int j = b.parameter_blocks[k];
        if (role_[j] != kReduced) continue;
        chunk_slot_[slot_start_[i] + k] = chunk_start_[e] +
            static_cast<int>(std::lower_bound(chunk.begin(), chunk.end(), index_[j]) -
                             chunk.begin());
      }
    }
  }

  // The reduced matrix's block pattern (upper triangle, whole diagonal
  // blocks: CHOLMOD reads only the upper triangle).
  std::vector<std::vector<int>> column_rows(num_f);
  for (int f = 0; f < num_f; ++f) column_rows[f].push_back(f);
  // Kept sorted and unique as they grow: a chunk of k blocks has k² pairs,
  // most of them seen before.
  auto add_pair = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    std::vector<int>& rows = column_rows[b];
    const auto it = std::lower_bound(rows.begin(), rows.end(), a);
    if (it == rows.end() || *it != a) rows.insert(it, a);
  };
  // The iterative path keeps only the diagonal blocks.
  for (int i = 0; i < num_blocks && !iterative_; ++i) {
    const ResidualBlock& b = blocks[i];
    for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
      if (role_[b.parameter_blocks[x]] != kReduced) continue;
      for (size_t y = x + 1; y < b.parameter_blocks.size(); ++y) {
        if (role_[b.parameter_blocks[y]] != kReduced) continue;
        add_pair(index_[b.parameter_blocks[x]], index_[b.parameter_blocks[y]]);
      }
    }
  }
  for (int e = 0; e < num_e && !iterative_; ++e) {
    for (int x = chunk_start_[e]; x < chunk_start_[e + 1]; ++x) {
      for (int y = x + 1; y < chunk_start_[e + 1]; ++y) add_pair(chunk_[x], chunk_[y]);
    }
  }
  // The block pattern in CSR by block column, each block's row offset in
  // its column, and the scalar CSC column pointers.
  block_col_start_.assign(num_f + 1, 0);
  colptr_.assign(reduced_size_ + 1, 0);
  for (int b = 0; b < num_f; ++b) {
    int height = 0;
    for (int a : column_rows[b]) {
      block_rows_.push_back(a);
      block_row_offset_.push_back(height);
      height += f_size_[a];
    }
    block_col_start_[b + 1] = static_cast<int>(block_rows_.size());
    for (int c = 0; c < f_size_[b]; ++c) {
      colptr_[f_offset_[b] + c + 1] = height;
    }
    std::vector<int>().swap(column_rows[b]);
  }
  for (int c = 0; c < reduced_size_; ++c) colptr_[c + 1] += colptr_[c];
  // With few reduced blocks (the cameras of bundle adjustment) a dense
  // table of the offsets is smaller than the pattern itself; otherwise they
  // are looked up in the pattern.
  const size_t table_size = static_cast<size_t>(num_f) * (num_f + 1) / 2;
  if (table_size <= 4 * block_rows_.size() + 4096) {
    pair_table_.assign(table_size, -1);
    for (int b = 0; b < num_f; ++b) {
      for (int k = block_col_start_[b]; k < block_col_start_[b + 1]; ++k) {
        pair_table_[static_cast<size_t>(b) * (b + 1) / 2 + block_rows_[k]] =
            block_row_offset_[k];
      }
    }
  }

  // Storage of what the back-substitution needs.
  e_matrix_offset_.assign(num_e + 1, 0);
  e_vector_offset_.assign(num_e + 1, 0);
  coupling_offset_.assign(chunk_.size() + 1, 0);
  int coupling_total = 0;
  for (int e = 0; e < num_e; ++e) {
    const int n = e_size_[e];
    e_matrix_offset_[e + 1] = e_matrix_offset_[e] + n * n;
    e_vector_offset_[e + 1] = e_vector_offset_[e] + n;
    int chunk_coupling = 0;
    for (int x = chunk_start_[e]; x < chunk_start_[e + 1]; ++x) {
      coupling_offset_[x] = coupling_total;
      coupling_total += f_size_[chunk_[x]] * n;
      chunk_coupling += f_size_[chunk_[x]] * n;
    }
    max_chunk_coupling_ = std::max(max_chunk_coupling_, chunk_coupling);
  }
  coupling_offset_[chunk_.size()] = coupling_total;
  e_matrices_.assign(e_matrix_offset_[num_e], 0.0);
  e_vectors_.assign(e_vector_offset_[num_e], 0.0);
  int max_e = 0;
  for (int n : e_size_) max_e = std::max(max_e, n);
  for (int e = 0; e < num_e; ++e) {
    max_rows_per_eliminated_ =
        std::max(max_rows_per_eliminated_, e_rows_start_[e + 1] - e_rows_start_[e]);
  }

  // CHOLMOD: the pattern, its analysis, the dense vectors.
  cholmod_ = std::make_unique<Cholmod>();
  const int nnz = colptr_[reduced_size_];
  if (iterative_) {
    product_threads_ = std::max(
        1, std::min(num_threads_,
                    num_blocks / std::max(1, iterative_options_.min_blocks_per_product_thread)));
    damping_.assign(reduced_size_, 0.0);
    reduced_rhs_.assign(reduced_size_, 0.0);
    reduced_solution_.assign(reduced_size_, 0.0);
    cg_ = std::make_unique<ConjugateGradients>(reduced_size_);
  } else if (reduced_size_ > 0) {
    cholmod_common* c = &cholmod_->common;
    cholmod_->matrix = cholmod_allocate_sparse(reduced_size_, reduced_size_, nnz,
                                               /*sorted=*/1, /*packed=*/1,
                                               /*stype=*/1, CHOLMOD_REAL, c);
    if (cholmod_->matrix == nullptr) {
      error_ = "CHOLMOD could not allocate the reduced matrix";
      return;
    }
    int* p = static_cast<int*>(cholmod_->matrix->p);
    int* rows = static_cast<int*>(cholmod_->matrix->i);
    std::copy(colptr_.begin(), colptr_.end(), p);
    for (int b = 0; b < num_f; ++b) {
      for (int c2 = 0; c2 < f_size_[b]; ++c2) {
        int* out = rows + colptr_[f_offset_[b] + c2];
        for (int k = block_col_start_[b]; k < block_col_start_[b + 1]; ++k) {
          const int a = block_rows_[k];
          for (int r = 0; r < f_size_[a]; ++r) *out++ = f_offset_[a] + r;
        }
      }
    }
    std::fill_n(static_cast<double*>(cholmod_->matrix->x), nnz, 0.0);
    cholmod_->factor = cholmod_analyze(cholmod_->matrix, c);
    cholmod_->rhs = cholmod_zeros(reduced_size_, 1, CHOLMOD_REAL, c);
    if (cholmod_->factor == nullptr || cholmod_->rhs == nullptr) {
      error_ = "CHOLMOD could not analyse the reduced matrix";
      return;
    }
  }

  kernel_ = ChooseKernel();
  if (UseProductRows()) {
    // The Jacobian pointers are fixed for the ProblemData's life, and a
    // block's Jacobians are stored one after another.
    product_rows_.resize(e_rows_.size());
    for (size_t k = 0; k < e_rows_.size(); ++k) {
      const ResidualBlock& b = data_.residual_blocks()[e_rows_[k]];
      ProductRow& row = product_rows_[k];
      const double* jf = nullptr;
      for (size_t slot = 0; slot < b.parameter_blocks.size(); ++slot) {
        const int j = b.parameter_blocks[slot];
        if (role_[j] == kEliminated) row.je = b.jacobian_pointers[slot];
        if (role_[j] == kReduced) {
          jf = b.jacobian_pointers[slot];
          row.f_offset = f_offset_[index_[j]];
        }
      }
      if (jf != nullptr) row.jf_delta = static_cast<int>(jf - row.je);
    }
  }


  scratch_.resize(num_threads_);
  for (int t = 0; t < num_threads_; ++t) {
    auto s = std::make_unique<ThreadScratch>();
    s->a.assign(static_cast<size_t>(max_residuals_) * max_columns_, 0.0);
    s->e.assign(max_residuals_, 0.0);
    s->step.assign(max_residuals_, 0.0);
    s->ambient.assign(static_cast<size_t>(max_residuals_) * max_ambient_, 0.0);
    int max_slots = 0;
    for (int i = 0; i < num_blocks; ++i) {
      max_slots = std::max(max_slots, slot_start_[i + 1] - slot_start_[i]);
    }
    s->slot_column.assign(max_slots, -1);
    s->slot_width.assign(max_slots, 0);
    s->w.assign(max_chunk_coupling_, 0.0);
    s->couplings.assign(max_chunk_coupling_, 0.0);
    // The inversions of E and (iterative) of the preconditioner's blocks,
    // and the iterative product's two vectors of an eliminated block.
    int max_f = 0;
    for (int f : f_size_) max_f = std::max(max_f, f);
    s->inverse.assign(std::max({static_cast<size_t>(max_e) * max_e, static_cast<size_t>(2 * max_e),
                                static_cast<size_t>(max_f) * max_f}),
                      0.0);
    if (t == 0 && !iterative_) {
      s->values = reduced_size_ > 0 ? static_cast<double*>(cholmod_->matrix->x) : nullptr;
    } else {
      s->own_values.assign(nnz, 0.0);
      s->values = s->own_values.data();
    }
    s->gradient.assign(reduced_size_, 0.0);
    s->column_norms.assign(reduced_size_, 0.0);
    s->schur_rhs.assign(reduced_size_, 0.0);
    if (iterative_) {
      s->product.assign(reduced_size_, 0.0);
      s->row_products.assign(
          static_cast<size_t>(std::max(1, max_rows_per_eliminated_)) * max_residuals_, 0.0);
    }
    scratch_[t] = std::move(s);
  }
}

bool NormalEquationsSolver::UseProductRows() const {
  if (!iterative_ || !iterative_options_.product_rows || kernel_ == Kernel::kGeneral) {
    return false;
  }
  const std::vector<ParameterBlock>& params = data_.parameters();
  for (size_t e = 0; e < e_size_.size(); ++e) {
    if (params[e_param_[e]].manifold != nullptr) return false;
    for (int k = e_rows_start_[e]; k < e_rows_start_[e + 1]; ++k) {
      int reduced = 0;
      for (int j : data_.residual_blocks()[e_rows_[k]].parameter_blocks) {
        if (role_[j] != kReduced) continue;
        if (params[j].manifold != nullptr || ++reduced > 1) return false;
      }
    }
  }
  return true;
}

NormalEquationsSolver::Kernel NormalEquationsSolver::ChooseKernel() const {
  if (e_size_.empty()) return Kernel::kGeneral;
  int f = -1;
  for (size_t e = 0; e < e_size_.size(); ++e) {
    if (e_size_[e] != 3) return Kernel::kGeneral;
    for (int k = e_rows_start_[e]; k < e_rows_start_[e + 1]; ++k) {
      const ResidualBlock& b = data_.residual_blocks()[e_rows_[k]];
      if (b.num_residuals != 2) return Kernel::kGeneral;
      for (int j : b.parameter_blocks) {
        if (role_[j] != kReduced) continue;
        const int size = data_.parameters()[j].tangent_size;
        if (f < 0) f = size;
        if (size != f) return Kernel::kGeneral;
      }
    }
  }
  if (f == 6) return Kernel::k2x3x6;
  if (f == 9) return Kernel::k2x3x9;
  return Kernel::kGeneral;
}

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
    E[r * n + r] += std::max(lambda, floor * E[r * n + r]);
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
    const BlockModel& m = (*models_)[i];
    const double* r = data_.residuals(i);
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
    const double r2 = data_.squared_norm(i);
    double rz = 0.0;
    for (int row = 0; row < p; ++row) rz += r[row] * z[row];
    const double c = r2 > 0.0 ? (2.0 * m.beta - m.beta * m.beta) / r2 * rz : 0.0;
    const double alpha2 = m.alpha * m.alpha;
    for (int row = 0; row < p; ++row) z[row] = alpha2 * (z[row] - c * r[row]);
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

bool NormalEquationsSolver::SolveReducedDirectly(double* tangent_delta,
                                                 std::string* message) {
  cholmod_common* cc = &cholmod_->common;
  cholmod_factorize(cholmod_->matrix, cholmod_->factor, cc);
  cholmod_factor* L = cholmod_->factor;
  size_t minor = L->minor;
  if (!L->is_super && !L->is_ll && cc->status == CHOLMOD_OK) {
    // A simplicial LDLᵀ stops only at an exactly zero pivot; a matrix
    // that is not positive definite must not pass for one whose step is
    // merely inaccurate (Ceres' Cholesky solvers report it too).
    const int* p = static_cast<const int*>(L->p);
    const double* x = static_cast<const double*>(L->x);
    for (size_t j = 0; j < L->n && minor == L->n; ++j) {
      if (!(x[p[j]] > 0.0)) minor = j;
    }
  }
  if (cc->status == CHOLMOD_NOT_POSDEF || minor < L->n) {
    if (message != nullptr) {
      std::ostringstream out;
      out << "CHOLMOD: the reduced matrix (" << reduced_size_
          << " unknowns) is not positive definite at column " << minor;
      *message = out.str();
    }
    return false;
  }
  if (cc->status != CHOLMOD_OK ||
      !cholmod_solve2(CHOLMOD_A, cholmod_->factor, cholmod_->rhs, nullptr,
                      &cholmod_->solution, nullptr, &cholmod_->work_y,
                      &cholmod_->work_e, cc)) {
    if (message != nullptr) {
      *message = "CHOLMOD failed with status " + std::to_string(cc->status);
    }
    return false;
  }
  const double* x = static_cast<const double*>(cholmod_->solution->x);
  for (int b = 0; b < static_cast<int>(f_size_.size()); ++b) {
    const ParameterBlock& q = data_.parameters()[f_param_[b]];
    std::copy(x + f_offset_[b], x + f_offset_[b] + f_size_[b],
              tangent_delta + q.tangent_offset);
  }
  last_iterations_ = 1;
  return true;
}

int NormalEquationsSolver::PairOffset(int a, int b) const {
  if (!pair_table_.empty()) {
    return pair_table_[static_cast<size_t>(b) * (b + 1) / 2 + a];
  }
  const int* rows = block_rows_.data();
  const int* it = std::lower_bound(rows + block_col_start_[b],
                                   rows + block_col_start_[b + 1], a);
  return block_row_offset_[it - rows];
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
    ParallelFor(pool, num_blocks, [&](int, int i) {
      (*models)[i] = modeler->Model(i, data_.squared_norm(i));
    });
  }
  ParallelFor(pool, num_e, [&](int c, int e) {
    ThreadScratch* s = scratch_[c].get();
    if (s->failed_block >= 0) return;
    if (!Eliminate(e, lambda, relative_damping_floor, s)) s->failed_block = e_param_[e];
  });
  ParallelFor(pool, num_free, [&](int c, int k) {
    ThreadScratch* s = scratch_[c].get();
    ModelJacobian<0>(free_rows_[k], (*models)[free_rows_[k]], s);
    AccumulateReduced<0, 0>(free_rows_[k], s);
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
    double* rhs = iterative_ ? reduced_rhs_.data()
                             : static_cast<double*>(cholmod_->rhs->x);
    for (int b = 0; b < static_cast<int>(f_size_.size()); ++b) {
      for (int c = 0; c < f_size_[b]; ++c) {
        const int k = f_offset_[b] + c;
        // The diagonal entry sits in column k at the diagonal block's row
        // offset, which is the last block of the column.
        double* column = total->values + colptr_[k + 1] - f_size_[b];
        const double d =
            std::max(lambda, relative_damping_floor * total->column_norms[k]);
        column[c] += d;
        if (iterative_) damping_[k] = d;
        rhs[k] = total->schur_rhs[k] - total->gradient[k];
      }
    }
    const bool solved = iterative_
                            ? SolveReducedIteratively(tangent_delta, message)
                            : SolveReducedDirectly(tangent_delta, message);
    if (!solved) return false;
  } else {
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
