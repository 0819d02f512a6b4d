// NormalEquationsSolver's structure, built once per problem: which
// parameter blocks are eliminated (the first group of the user's ordering,
// or a greedy maximal independent set as Ceres chooses its Schur ordering),
// the residual blocks of each eliminated block and the reduced blocks they
// couple, the block pattern of the reduced matrix, the kernel sizes, the
// iterative products' row table, the per-thread scratch and the
// ReducedSystemSolver that owns the reduced system's arrays. Everything
// Solve() touches is sized here.
#include <algorithm>
#include <unordered_map>

#include "ceres_asker/internal/normal_equations_scratch.h"
#include "ceres_asker/internal/normal_equations_solver.h"

namespace ceres_asker {
namespace internal {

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

namespace {

// Block (a, b) into the upper triangle's pattern, kept sorted and unique as
// it grows: a chunk of k blocks has k² pairs, most of them seen before.
void AddBlockPair(int a, int b, std::vector<std::vector<int>>* column_rows) {
  if (a > b) std::swap(a, b);
  std::vector<int>& rows = (*column_rows)[b];
  const auto it = std::lower_bound(rows.begin(), rows.end(), a);
  if (it == rows.end() || *it != a) rows.insert(it, a);
}

}  // namespace

void NormalEquationsSolver::AddRowPairs(const ResidualBlock& b,
                                        std::vector<std::vector<int>>* column_rows) const {
  for (size_t x = 0; x < b.parameter_blocks.size(); ++x) {
    if (role_[b.parameter_blocks[x]] != kReduced) continue;
    for (size_t y = x + 1; y < b.parameter_blocks.size(); ++y) {
      if (role_[b.parameter_blocks[y]] != kReduced) continue;
      AddBlockPair(index_[b.parameter_blocks[x]], index_[b.parameter_blocks[y]], column_rows);
    }
  }
}

void NormalEquationsSolver::CompressBlockPattern(std::vector<std::vector<int>>* column_rows,
                                                 std::vector<int>* col_start,
                                                 std::vector<int>* rows,
                                                 std::vector<int>* row_offset,
                                                 std::vector<int>* colptr) const {
  const int num_f = static_cast<int>(f_param_.size());
  col_start->assign(num_f + 1, 0);
  colptr->assign(reduced_size_ + 1, 0);
  for (int b = 0; b < num_f; ++b) {
    int height = 0;
    for (int a : (*column_rows)[b]) {
      rows->push_back(a);
      row_offset->push_back(height);
      height += f_size_[a];
    }
    (*col_start)[b + 1] = static_cast<int>(rows->size());
    for (int c = 0; c < f_size_[b]; ++c) (*colptr)[f_offset_[b] + c + 1] = height;
    std::vector<int>().swap((*column_rows)[b]);
  }
  for (int c = 0; c < reduced_size_; ++c) (*colptr)[c + 1] += (*colptr)[c];
}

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
  // The scalar rows (ScalarRow): one residual, one non-constant parameter
  // block, no manifold. (Every free row's blocks are reduced or constant.)
  {
    std::vector<ScalarRow> rows(free_rows_.size());
    for (size_t k = 0; k < free_rows_.size(); ++k) {
      const ResidualBlock& b = blocks[free_rows_[k]];
      if (b.num_residuals != 1) continue;
      int slot = -1, free = 0;
      for (int x = 0; x < static_cast<int>(b.parameter_blocks.size()); ++x) {
        if (role_[b.parameter_blocks[x]] == kConstant) continue;
        ++free;
        slot = x;
      }
      if (free != 1 || params[b.parameter_blocks[slot]].manifold != nullptr) continue;
      rows[k].slot = slot;
      rows[k].fx = index_[b.parameter_blocks[slot]];
      ++num_scalar_rows_;
    }
    if (num_scalar_rows_ > 0) scalar_rows_ = std::move(rows);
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
  // The iterative path keeps only the diagonal blocks.
  for (int i = 0; i < num_blocks && !iterative_; ++i) AddRowPairs(blocks[i], &column_rows);
  for (int e = 0; e < num_e && !iterative_; ++e) {
    for (int x = chunk_start_[e]; x < chunk_start_[e + 1]; ++x) {
      for (int y = x + 1; y < chunk_start_[e + 1]; ++y) {
        AddBlockPair(chunk_[x], chunk_[y], &column_rows);
      }
    }
  }
  CompressBlockPattern(&column_rows, &block_col_start_, &block_rows_, &block_row_offset_,
                       &colptr_);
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
  for (ScalarRow& row : scalar_rows_) {
    if (row.slot >= 0) row.diagonal = PairOffset(row.fx, row.fx);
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

  const int nnz = colptr_[reduced_size_];
  if (iterative_) {
    const int num_free = static_cast<int>(free_rows_.size());
    free_jacobian_start_.assign(num_free + 1, 0);
    free_slot_start_.assign(num_free + 1, 0);
    free_column_start_.assign(num_free + 1, 0);
    for (int k = 0; k < num_free; ++k) {
      const ResidualBlock& b = blocks[free_rows_[k]];
      int columns = 0;
      for (int j : b.parameter_blocks) {
        if (role_[j] != kReduced) continue;
        free_slot_block_.push_back(index_[j]);
        columns += f_size_[index_[j]];
        for (int c = 0; c < f_size_[index_[j]]; ++c) {
          free_column_index_.push_back(f_offset_[index_[j]] + c);
        }
      }
      free_column_start_[k + 1] = static_cast<int>(free_column_index_.size());
      free_slot_start_[k + 1] = static_cast<int>(free_slot_block_.size());
      free_jacobian_start_[k + 1] =
          free_jacobian_start_[k] + static_cast<size_t>(b.num_residuals) * columns;
    }
    free_jacobians_.assign(free_jacobian_start_[num_free], 0.0);
    product_threads_ = std::max(
        1, std::min(num_threads_,
                    num_blocks / std::max(1, iterative_options_.min_blocks_per_product_thread)));
    damping_.assign(reduced_size_, 0.0);
  }
  // The solver of the reduced system, which owns the arrays it is assembled
  // into (reduced_system_solver.h).
  if (reduced_size_ > 0) {
    const ReducedSystemStructure structure{f_param_,         f_offset_,
                                           f_size_,          colptr_,
                                           block_col_start_, block_rows_};
    IterativeReducedSolverOptions options;
    if (iterative_) {
      options.preconditioner = iterative_options_.preconditioner;
      options.conjugate_gradients.q_tolerance = iterative_options_.eta;
      options.conjugate_gradients.r_tolerance = iterative_options_.r_tolerance;
      options.conjugate_gradients.min_num_iterations =
          iterative_options_.min_num_iterations;
      options.conjugate_gradients.max_num_iterations =
          iterative_options_.max_num_iterations;
      options.apply_reduced = [this](const double* x, double* y) {
        ApplyReduced(x, y);
      };
      options.pool = data_.pool();
      options.num_threads = num_threads_;
      if (iterative_options_.preconditioner == ceres::SUBSET) {
        BuildSubsetStructure();
        if (!ok()) return;
        options.apply_preconditioner = [this](const double* x, double* y) {
          ApplySubset(x, y);
        };
      }
    }
    reduced_solver_ = CreateReducedSystemSolver(
        structure, iterative_ ? &options : nullptr, num_threads_, &error_);
    if (reduced_solver_ == nullptr) return;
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
    // The inversion of E, and the iterative product's two vectors of an
    // eliminated block.
    s->inverse.assign(std::max(static_cast<size_t>(max_e) * max_e,
                               static_cast<size_t>(2 * max_e)),
                      0.0);
    if (t == 0 && reduced_solver_ != nullptr) {
      s->values = reduced_solver_->values();
    } else {
      s->own_values.assign(nnz, 0.0);
      s->values = s->own_values.data();
    }
    s->gradient.assign(reduced_size_, 0.0);
    s->column_norms.assign(reduced_size_, 0.0);
    s->schur_rhs.assign(reduced_size_, 0.0);
    if (iterative_) {
      s->product.assign(reduced_size_, 0.0);
      s->gather.assign(2 * static_cast<size_t>(std::max(1, max_columns_)), 0.0);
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

}  // namespace internal
}  // namespace ceres_asker
