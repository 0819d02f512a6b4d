// The direct reduced solver (reduced_system_cholmod.cc): its solve, and
// that CHOLMOD's own OpenMP loops use no more threads than it was given.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ceres_asker/internal/reduced_system_solver.h"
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

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
