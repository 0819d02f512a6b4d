// Long runs are never silent: with minimizer_progress_to_stdout one line
// per iteration with Ψ, h, λ, the step's kind, its linear-solver (CG)
// iterations and the iteration's time.
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/ceres_asker.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"
#include "examples/bal/synthetic_scene.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

TEST(Progress, OneLinePerIterationWithTheConjugateGradientIterations) {
  bal::SyntheticSceneOptions scene;
  scene.num_cameras = 5;
  scene.num_points = 60;
  bal::BalProblem bal = bal::MakeSyntheticScene(scene, nullptr);
  SmoothTruncatedLoss loss(3.0);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  bal::BuildProblem(bal::CameraModel::kSsba, &bal, &loss, &problem);
  Options options;
  options.max_num_iterations = 6;
  options.minimizer_progress_to_stdout = true;
  options.solver_options.linear_solver_type = ceres::ITERATIVE_SCHUR;
  options.solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
  Summary summary;
  testing::internal::CaptureStdout();
  Solve(options, &problem, &summary);
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(summary.step_linear_solver_used, StepLinearSolver::kNative);
  const std::regex line(
      R"(^ *(\d+) (\S+) +cost +\S+ best +\S+ f +\S+ h +\S+ lambda \S+ ls_iter +(\d+) )"
      R"(filter \d+ +[0-9.]+s \(total [0-9.]+s\)$)");
  std::istringstream in(out);
  std::string text;
  int lines = 0, cg = 0;
  while (std::getline(in, text)) {
    std::smatch m;
    if (!std::regex_match(text, m, line)) continue;
    EXPECT_EQ(std::stoi(m[1]), lines);
    cg += std::stoi(m[3]);
    ++lines;
  }
  EXPECT_EQ(lines, static_cast<int>(summary.iterations.size())) << out;
  EXPECT_EQ(cg, summary.num_linear_solver_iterations);
  EXPECT_GT(cg, lines - 1) << "conjugate gradients take more than one iteration per step";
}

}  // namespace
}  // namespace ceres_asker
