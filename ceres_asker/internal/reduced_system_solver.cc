// The factory of the reduced-system solvers (reduced_system_solver.h).
#include "ceres_asker/internal/reduced_system_solver.h"

namespace ceres_asker {
namespace internal {

std::unique_ptr<ReducedSystemSolver> CreateReducedSystemSolver(
    const ReducedSystemStructure& structure,
    const IterativeReducedSolverOptions* iterative, int num_threads,
    std::string* error) {
  if (iterative != nullptr) {
    return CreateConjugateGradientsReducedSolver(structure, *iterative);
  }
  return CreateCholmodReducedSolver(structure, num_threads, error);
}

}  // namespace internal
}  // namespace ceres_asker
