// The direct reduced solver (reduced_system_cholmod.cc): its solve, that
// CHOLMOD's own OpenMP loops use no more threads than it was given, and that
// factoring its own permuted copy gives CHOLMOD's own step to the last bit.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "ceres_asker/internal/reduced_system_solver.h"
#include "cholmod.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// Threads of this process (Linux: /proc/self/task), or -1.
int NumThreadsOfProcess() {
  std::error_code error;
  std::filesystem::directory_iterator it("/proc/self/task", error);
  if (error) return -1;
  int n = 0;
  for (const auto& entry : it) {
    (void)entry;
    ++n;
  }
  return n;
}

// A dense reduced system of num_blocks blocks of size 3, every block
// coupled to every other, so that CHOLMOD's factor is one large supernode
// (the case where its loops start OpenMP teams).
struct DenseSystem {
  explicit DenseSystem(int num_blocks) {
    for (int b = 0; b < num_blocks; ++b) {
      param.push_back(b);
      offset.push_back(3 * b);
      size.push_back(3);
      block_col_start.push_back(static_cast<int>(block_rows.size()));
      for (int a = 0; a <= b; ++a) block_rows.push_back(a);
    }
    block_col_start.push_back(static_cast<int>(block_rows.size()));
    colptr.push_back(0);
    for (int k = 0; k < 3 * num_blocks; ++k) {
      colptr.push_back(colptr.back() + 3 * (k / 3 + 1));
    }
  }
  int n() const { return static_cast<int>(colptr.size()) - 1; }
  // Diagonally dominant, hence positive definite.
  double Entry(int i, int j) const {
    return i == j ? n() : 1.0 / (1.0 + std::abs(i - j));
  }
  ReducedSystemStructure structure() const {
    return {param, offset, size, colptr, block_col_start, block_rows};
  }
  std::vector<int> param, offset, size, colptr, block_col_start, block_rows;
};

// Assembles the system, solves it and returns max |A x - b| (b_i = i + 1).
double SolveAndResidual(const DenseSystem& system, ReducedSystemSolver* solver) {
  const int n = system.n();
  for (int k = 0; k < n; ++k) {
    double* column = solver->values() + system.colptr[k];
    for (int r = 0; r < system.colptr[k + 1] - system.colptr[k]; ++r) {
      column[r] = system.Entry(r, k);
    }
    solver->rhs()[k] = k + 1.0;
  }
  std::string message;
  EXPECT_TRUE(solver->Solve(&message)) << message;
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    double ax = 0.0;
    for (int j = 0; j < n; ++j) ax += system.Entry(i, j) * solver->solution()[j];
    worst = std::max(worst, std::abs(ax - (i + 1.0)));
  }
  return worst;
}

// First in this file: the thread count below is only meaningful in a
// process in which no OpenMP team has been started yet.
TEST(CholmodReducedSolver, UsesOnlyTheThreadsItIsGiven) {
  const int before = NumThreadsOfProcess();
  if (before < 0) GTEST_SKIP() << "no /proc/self/task on this system";
  const DenseSystem system(80);
  std::string error;
  auto solver = CreateReducedSystemSolver(system.structure(), nullptr,
                                          /*num_threads=*/1, &error);
  ASSERT_NE(solver, nullptr) << error;
  for (int repeat = 0; repeat < 3; ++repeat) {
    EXPECT_LT(SolveAndResidual(system, solver.get()), 1e-9);
  }
  // Unbounded, Debian 12's CHOLMOD starts teams of 4 here, and their
  // threads stay in OpenMP's pool.
  EXPECT_EQ(NumThreadsOfProcess(), before);

  auto two = CreateReducedSystemSolver(system.structure(), nullptr,
                                       /*num_threads=*/2, &error);
  ASSERT_NE(two, nullptr) << error;
  EXPECT_LT(SolveAndResidual(system, two.get()), 1e-9);
  EXPECT_LE(NumThreadsOfProcess(), before + 1);
}

TEST(CholmodReducedSolver, RefusesAMatrixThatIsNotPositiveDefinite) {
  const DenseSystem system(4);
  std::string error;
  auto solver = CreateReducedSystemSolver(system.structure(), nullptr, 1, &error);
  ASSERT_NE(solver, nullptr) << error;
  for (int k = 0; k < system.n(); ++k) {
    double* column = solver->values() + system.colptr[k];
    for (int r = 0; r < system.colptr[k + 1] - system.colptr[k]; ++r) {
      column[r] = r == k ? -1.0 : 0.0;
    }
    solver->rhs()[k] = 1.0;
  }
  std::string message;
  EXPECT_FALSE(solver->Solve(&message));
  EXPECT_NE(message.find("not positive definite"), std::string::npos) << message;
}

// A sparse reduced system: num_blocks blocks of size 3 on a chain (block b
// coupled to b - 1, as odometry couples poses) plus num_extra random
// couplings of distant blocks (loop closures), values random but
// diagonally dominant. Block b is also coupled to b - d for each d in
// grid_strides: with {w, w²} the chain runs row by row through a 3-D grid.
struct SparseSystem {
  SparseSystem(int num_blocks, int num_extra, unsigned seed,
               const std::vector<int>& grid_strides = {}) {
    std::mt19937 rng(seed);
    std::vector<std::set<int>> above(num_blocks);  // above[b]: rows a < b
    for (int b = 1; b < num_blocks; ++b) above[b].insert(b - 1);
    for (int d : grid_strides) {
      for (int b = d; b < num_blocks; ++b) above[b].insert(b - d);
    }
    std::uniform_int_distribution<int> pick(0, num_blocks - 1);
    for (int e = 0; e < num_extra; ++e) {
      const int a = pick(rng), b = pick(rng);
      if (std::abs(a - b) > 1) above[std::max(a, b)].insert(std::min(a, b));
    }
    colptr.push_back(0);
    for (int b = 0; b < num_blocks; ++b) {
      param.push_back(b);
      offset.push_back(3 * b);
      size.push_back(3);
      block_col_start.push_back(static_cast<int>(block_rows.size()));
      for (int a : above[b]) block_rows.push_back(a);
      block_rows.push_back(b);
      const int column_rows = 3 * static_cast<int>(above[b].size() + 1);
      for (int c = 0; c < 3; ++c) colptr.push_back(colptr.back() + column_rows);
    }
    block_col_start.push_back(static_cast<int>(block_rows.size()));
    rows.resize(colptr.back());
    FillValues(seed);
  }
  // The same pattern with values (and right-hand side) from another seed.
  SparseSystem WithOtherValues(unsigned seed) const {
    SparseSystem copy = *this;
    copy.FillValues(seed);
    return copy;
  }
  void FillValues(unsigned seed) {
    std::mt19937 rng(seed * 7919u + 1u);
    std::uniform_real_distribution<double> value(-1.0, 1.0);
    values.resize(colptr.back());
    rhs.clear();
    const int num_blocks = static_cast<int>(size.size());
    for (int b = 0; b < num_blocks; ++b) {
      for (int c = 0; c < 3; ++c) {
        const int k = 3 * b + c;
        int at = colptr[k];
        for (int q = block_col_start[b]; q < block_col_start[b + 1]; ++q) {
          for (int r = 0; r < 3; ++r, ++at) {
            rows[at] = 3 * block_rows[q] + r;
            values[at] = rows[at] == k ? 20.0 : value(rng);
          }
        }
      }
    }
    for (int k = 0; k < 3 * num_blocks; ++k) rhs.push_back(value(rng));
  }
  ReducedSystemStructure structure() const {
    return {param, offset, size, colptr, block_col_start, block_rows};
  }
  std::vector<int> param, offset, size, colptr, block_col_start, block_rows, rows;
  std::vector<double> values, rhs;
};

// CHOLMOD left to permute the matrix itself in its factorisation (what the
// solver did before it factored its own permuted copy), with the solver's
// settings and the given ordering: the solution, whether the factor was
// supernodal, and the analysis' flops and nnz(L) and nnz(A) (empty if the
// ordering is not available).
struct OwnSolve {
  std::vector<double> solution;
  bool supernodal = false;
  int ordering = -1;  // what the analysis used (CHOLMOD falls back to AMD)
  double flops = 0.0, lnz = 0.0, anz = 0.0;
};
OwnSolve CholmodsOwnSolve(const SparseSystem& system, int ordering = CHOLMOD_AMD) {
  OwnSolve out;
  cholmod_common common;
  cholmod_start(&common);
  common.print = 0;
  common.nmethods = 1;
  common.method[0].ordering = ordering;
  common.postorder = 1;
  common.supernodal_switch = kCholmodSupernodalSwitch;
  const int n = static_cast<int>(system.rhs.size());
  const int nnz = static_cast<int>(system.values.size());
  cholmod_sparse* a = cholmod_allocate_sparse(n, n, nnz, 1, 1, 1, CHOLMOD_REAL, &common);
  std::copy(system.colptr.begin(), system.colptr.end(), static_cast<int*>(a->p));
  std::copy(system.rows.begin(), system.rows.end(), static_cast<int*>(a->i));
  std::copy(system.values.begin(), system.values.end(), static_cast<double*>(a->x));
  cholmod_dense* b = cholmod_zeros(n, 1, CHOLMOD_REAL, &common);
  std::copy(system.rhs.begin(), system.rhs.end(), static_cast<double*>(b->x));
  cholmod_factor* l = cholmod_analyze(a, &common);
  if (l != nullptr && common.status == CHOLMOD_OK) {
    out.flops = common.fl;
    out.lnz = common.lnz;
    out.anz = common.anz;
    out.ordering = l->ordering;
    cholmod_factorize(a, l, &common);
    out.supernodal = l->is_super;
    cholmod_dense* x = cholmod_solve(CHOLMOD_A, l, b, &common);
    out.solution.assign(static_cast<double*>(x->x), static_cast<double*>(x->x) + n);
    cholmod_free_dense(&x, &common);
  }
  cholmod_free_dense(&b, &common);
  cholmod_free_factor(&l, &common);
  cholmod_free_sparse(&a, &common);
  cholmod_finish(&common);
  return out;
}

// Solves the system with the solver, then the same pattern with other
// values, then the first again, and checks every unknown against
// CHOLMOD's own solves of each (expected, other_expected), bit for bit; and
// that the solver factored its own permuted copy (CHOLMOD's own way is what
// it is compared with, so a fallback would pass unseen).
void ExpectSolution(const SparseSystem& system, const std::vector<double>& expected,
                    const SparseSystem& other, const std::vector<double>& other_expected) {
  std::string error;
  auto solver = CreateReducedSystemSolver(system.structure(), nullptr, 1, &error);
  ASSERT_NE(solver, nullptr) << error;
  EXPECT_TRUE(CholmodFactorsItsOwnPermutedCopy(*solver));
  for (const auto* s : {&system, &other, &system}) {
    const std::vector<double>& want = s == &system ? expected : other_expected;
    std::copy(s->values.begin(), s->values.end(), solver->values());
    std::copy(s->rhs.begin(), s->rhs.end(), solver->rhs());
    std::string message;
    ASSERT_TRUE(solver->Solve(&message)) << message;
    for (size_t k = 0; k < want.size(); ++k) {
      ASSERT_EQ(solver->solution()[k], want[k]) << "unknown " << k;
    }
  }
}

TEST(CholmodReducedSolver, GivesCholmodsOwnStepToTheLastBit) {
  // A chain alone gives a simplicial factor, many couplings a supernodal
  // one; CHOLMOD's choice is checked below so that both forms are covered.
  std::set<bool> forms;
  for (const auto& [blocks, extra] : {std::pair<int, int>{200, 0}, {200, 20},
                                      {150, 400}, {60, 1500}}) {
    for (unsigned seed = 1; seed <= 2; ++seed) {
      SCOPED_TRACE(::testing::Message() << blocks << " blocks, " << extra
                                        << " couplings, seed " << seed);
      const SparseSystem system(blocks, extra, seed);
      const SparseSystem other = system.WithOtherValues(seed + 100);
      const OwnSolve amd = CholmodsOwnSolve(system);
      // These are below the rule for trying nested dissection.
      ASSERT_LT(amd.flops, 500.0 * amd.lnz);
      forms.insert(amd.supernodal);
      ExpectSolution(system, amd.solution, other, CholmodsOwnSolve(other).solution);
    }
  }
  EXPECT_EQ(forms.size(), 2u) << "not both simplicial and supernodal factors";
}

// Below kCholmodSupernodalSwitch flops per entry of L the factor is
// simplicial, above it supernodal: CHOLMOD's own default switch (40) would
// make the systems in between supernodal. The steps stay CHOLMOD's own (to
// the bit, with the same switch) in both bands.
TEST(CholmodReducedSolver, FactorsSimpliciallyBelowTheSupernodalSwitch) {
  ASSERT_GT(kCholmodSupernodalSwitch, 40.0);
  int between = 0, above = 0;
  for (int extra = 10; extra <= 600 && (between < 2 || above < 1); extra += 10) {
    SCOPED_TRACE(::testing::Message() << extra << " couplings");
    const SparseSystem system(200, extra, 3);
    const OwnSolve own = CholmodsOwnSolve(system);
    const double work = own.flops / own.lnz;
    if (work < 40.0) continue;
    std::string error;
    auto solver = CreateReducedSystemSolver(system.structure(), nullptr, 1, &error);
    ASSERT_NE(solver, nullptr) << error;
    const bool expect_supernodal = work >= kCholmodSupernodalSwitch;
    EXPECT_EQ(CholmodFactorIsSupernodal(*solver), expect_supernodal) << work;
    EXPECT_EQ(own.supernodal, expect_supernodal) << work;
    (expect_supernodal ? above : between) += 1;
    ExpectSolution(system, own.solution, system.WithOtherValues(5),
                   CholmodsOwnSolve(system.WithOtherValues(5)).solution);
  }
  EXPECT_GE(between, 2) << "no system between 40 and the switch";
  EXPECT_GE(above, 1) << "no system above the switch";
}

TEST(CholmodReducedSolver, OrdersByNestedDissectionWhereItSavesWork) {
  // Both fill in enough that the factorisation's work per entry of L is
  // above CHOLMOD's test for trying METIS: on a 3-D grid nested dissection
  // needs fewer flops than AMD, on a chain with dense random couplings
  // (no small separators) it does not.
  int chose_metis = 0;
  const int w = 14;
  for (const auto& [blocks, extra, strides] :
       {std::tuple<int, int, std::vector<int>>{w * w * w, 0, {w, w * w}},
        {450, 6000, {}}}) {
    SCOPED_TRACE(::testing::Message() << blocks << " blocks, " << extra
                                      << " couplings, " << strides.size()
                                      << " grid strides");
    const SparseSystem system(blocks, extra, 1, strides);
    const SparseSystem other = system.WithOtherValues(2);
    const OwnSolve amd = CholmodsOwnSolve(system);
    const OwnSolve metis = CholmodsOwnSolve(system, CHOLMOD_METIS);
    // Without METIS, CHOLMOD analyses with AMD instead.
    if (metis.ordering != CHOLMOD_METIS) GTEST_SKIP() << "this CHOLMOD has no METIS";
    ASSERT_GE(amd.flops, 500.0 * amd.lnz);
    ASSERT_GE(amd.lnz, 5.0 * amd.anz);
    const bool metis_wins = metis.flops <= 0.9 * amd.flops;
    chose_metis += metis_wins;
    ExpectSolution(system, metis_wins ? metis.solution : amd.solution, other,
                   CholmodsOwnSolve(other, metis_wins ? CHOLMOD_METIS : CHOLMOD_AMD)
                       .solution);
  }
  EXPECT_EQ(chose_metis, 1) << "expected METIS to win on the grid only";
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
