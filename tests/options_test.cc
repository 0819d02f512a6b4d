#include "ceres_asker/options.h"

#include <string>

#include "ceres/ceres.h"
#include "ceres_asker/solve.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace {

using ::testing::HasSubstr;

TEST(Options, DefaultsAreValidWithThePaperConstantsAndTheMeasuredFormulation) {
  Options options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  EXPECT_EQ(options.method, Method::kAsker);
  EXPECT_EQ(options.max_num_iterations, 100);
  EXPECT_EQ(options.initial_scale, 5.0);
  EXPECT_EQ(options.mu_f, 0.7);
  EXPECT_EQ(options.mu_h, 0.3);
  EXPECT_EQ(options.filter_margin, 1e-4);
  EXPECT_EQ(options.initial_lambda, 0.1);
  EXPECT_EQ(options.initial_lambda_h, 2.0);
  EXPECT_EQ(options.lambda_h_decrease, 0.9);
  EXPECT_EQ(options.final_lambda_decrease, 3.0);
  EXPECT_EQ(options.restoration_grid_size, 21);
  EXPECT_TRUE(options.half_h_in_step);
  EXPECT_EQ(options.final_irls_iterations, 10);
  EXPECT_EQ(options.final_scale_halvings, 6);
  EXPECT_EQ(options.graduation_stationary_tolerance, 1e-6);
  EXPECT_TRUE(options.final_phase_from_best_iterate);
  EXPECT_EQ(options.scale_handling, ScaleHandling::kEliminated);
}

TEST(Options, ReferencePresetUsesTheAuthorsConventions) {
  const Options options = Options::Reference();
  EXPECT_TRUE(options.IsValid(nullptr));
  EXPECT_EQ(options.initial_lambda, 0.1);
  EXPECT_TRUE(options.half_h_in_step);
  EXPECT_EQ(options.final_irls_iterations, 0);
  EXPECT_EQ(options.final_scale_halvings, 0);
  EXPECT_EQ(options.graduation_stationary_tolerance, 0.0);
  EXPECT_EQ(options.final_lambda_decrease, options.lambda_decrease);
  EXPECT_FALSE(options.final_phase_from_best_iterate);
  EXPECT_EQ(options.initial_weight_floor, 0.0);
}

TEST(Options, PaperPresetIsThePaperAsWritten) {
  const Options options = Options::Paper();
  EXPECT_TRUE(options.IsValid(nullptr));
  EXPECT_EQ(options.initial_lambda, 0.5);
  EXPECT_FALSE(options.half_h_in_step);
  EXPECT_EQ(options.final_irls_iterations, 0);
  EXPECT_EQ(options.final_scale_halvings, 0);
  EXPECT_EQ(options.graduation_stationary_tolerance, 0.0);
  EXPECT_EQ(options.final_lambda_decrease, options.lambda_decrease);
  EXPECT_FALSE(options.final_phase_from_best_iterate);
  EXPECT_EQ(options.initial_weight_floor, 0.0);
}

struct InvalidCase {
  const char* field;
  void (*mutate)(Options*);
  const char* value;
};

class InvalidOptions : public ::testing::TestWithParam<InvalidCase> {};

TEST_P(InvalidOptions, MessageNamesTheFieldAndItsValue) {
  Options options;
  GetParam().mutate(&options);
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr(std::string("Options::") + GetParam().field));
  EXPECT_THAT(error, HasSubstr(GetParam().value));
  EXPECT_THAT(error, HasSubstr("must be"));
}

INSTANTIATE_TEST_SUITE_P(
    EachField, InvalidOptions,
    ::testing::Values(
        InvalidCase{"max_num_iterations", [](Options* o) { o->max_num_iterations = -1; }, "-1"},
        InvalidCase{"max_solver_time_in_seconds", [](Options* o) { o->max_solver_time_in_seconds = -2; }, "-2"},
        InvalidCase{"initial_scale", [](Options* o) { o->initial_scale = -3; }, "-3"},
        InvalidCase{"mu_f", [](Options* o) { o->mu_f = 0; }, "= 0"},
        InvalidCase{"mu_h", [](Options* o) { o->mu_h = -0.5; }, "-0.5"},
        InvalidCase{"filter_margin", [](Options* o) { o->filter_margin = 1.5; }, "1.5"},
        InvalidCase{"initial_lambda", [](Options* o) { o->initial_lambda = 0; }, "= 0"},
        InvalidCase{"min_lambda", [](Options* o) { o->min_lambda = 7; }, "7"},
        InvalidCase{"lambda_decrease", [](Options* o) { o->lambda_decrease = 0.5; }, "0.5"},
        InvalidCase{"lambda_increase", [](Options* o) { o->lambda_increase = 1; }, "= 1"},
        InvalidCase{"final_lambda_decrease", [](Options* o) { o->final_lambda_decrease = 0.9; }, "0.9"},
        InvalidCase{"initial_lambda_h", [](Options* o) { o->initial_lambda_h = -1; }, "-1"},
        InvalidCase{"lambda_h_decrease", [](Options* o) { o->lambda_h_decrease = 2; }, "2"},
        InvalidCase{"final_irls_iterations", [](Options* o) { o->final_irls_iterations = -2; }, "-2"},
        InvalidCase{"final_scale_halvings", [](Options* o) { o->final_scale_halvings = -1; }, "-1"},
        InvalidCase{"relative_damping_floor", [](Options* o) { o->relative_damping_floor = 2; }, "2"},
        InvalidCase{"damping_scaling", [](Options* o) {
                      o->damping_scaling = DampingScaling::kJacobianColumnNorms;
                      o->method = Method::kCeres;
                    }, "jacobian_column_norms"},
        InvalidCase{"restoration_grid_size", [](Options* o) { o->restoration_grid_size = 1; }, "1"},
        InvalidCase{"restoration_max_gamma", [](Options* o) { o->restoration_max_gamma = 3; }, "3"},
        InvalidCase{"constraint_tolerance", [](Options* o) { o->constraint_tolerance = -1; }, "-1"},
        InvalidCase{"function_tolerance", [](Options* o) { o->function_tolerance = -1; }, "-1"},
        InvalidCase{"max_relative_block_step", [](Options* o) { o->max_relative_block_step = -1; }, "-1"},
        InvalidCase{"max_linear_solver_failures", [](Options* o) { o->max_linear_solver_failures = -4; }, "-4"},
        InvalidCase{"irls_initial_lambda", [](Options* o) { o->irls_initial_lambda = 0; }, "= 0"},
        InvalidCase{"irls_min_lambda", [](Options* o) { o->irls_min_lambda = 1; }, "1"},
        InvalidCase{"gnc_levels", [](Options* o) { o->gnc_levels = 0; }, "0"},
        InvalidCase{"moo_cosine_threshold", [](Options* o) { o->moo_cosine_threshold = -2; }, "-2"},
        InvalidCase{"callbacks", [](Options* o) { o->callbacks.push_back(nullptr); }, "null"}),
    [](const ::testing::TestParamInfo<InvalidCase>& info) {
      return std::string(info.param.field);
    });

TEST(Options, InvalidSolverOptionsAreReportedAsSuch) {
  Options options;
  options.solver_options.num_threads = 0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("solver_options"));
  EXPECT_THAT(error, HasSubstr("num_threads"));
}

// Ceres 2.1 accepts these pairs in Solver::Options::IsValid and then
// CHECK-fails in the solve (ending the process); ceres_asker refuses them.
TEST(Options, PreconditionersTheIterativeSolverCannotTakeAreRefused) {
  struct Pair {
    ceres::LinearSolverType solver;
    ceres::PreconditionerType preconditioner;
  };
  for (const Pair& pair : {Pair{ceres::CGNR, ceres::SCHUR_JACOBI},
                           Pair{ceres::CGNR, ceres::CLUSTER_JACOBI},
                           Pair{ceres::ITERATIVE_SCHUR, ceres::SUBSET}}) {
    Options options;
    options.solver_options.linear_solver_type = pair.solver;
    options.solver_options.preconditioner_type = pair.preconditioner;
    std::string error;
    EXPECT_FALSE(options.IsValid(&error));
    EXPECT_THAT(error, HasSubstr(std::string(ceres::PreconditionerTypeToString(
                                     pair.preconditioner)) +
                                 " does not go with " +
                                 ceres::LinearSolverTypeToString(pair.solver)));
  }
  for (ceres::PreconditionerType p : {ceres::IDENTITY, ceres::JACOBI}) {
    Options options;
    options.solver_options.linear_solver_type = ceres::CGNR;
    options.solver_options.preconditioner_type = p;
    EXPECT_TRUE(options.IsValid(nullptr)) << ceres::PreconditionerTypeToString(p);
  }
}

struct Quadratic {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - 3.0;
    return true;
  }
};

TEST(Solve, InvalidOptionsEndWithFailureAndLeaveParametersUntouched) {
  double x = 1.25;
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Quadratic, 1, 1>(new Quadratic),
      new ceres::CauchyLoss(1.0), &x);
  Options options;
  options.mu_h = -1.0;
  Summary summary;
  Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_THAT(summary.message, HasSubstr("Options::mu_h = -1"));
  EXPECT_EQ(x, 1.25);
  EXPECT_TRUE(summary.iterations.empty());
}

TEST(Summary, UntouchedSummarySaysSolveWasNotCalled) {
  Summary summary;
  EXPECT_EQ(summary.message, "ceres_asker::Solve was not called.");
  EXPECT_EQ(summary.initial_cost, -1.0);
  EXPECT_FALSE(summary.IsSolutionUsable());
}

TEST(Method, RoundTripsThroughStrings) {
  for (Method m : {Method::kAsker, Method::kIrls, Method::kGnc, Method::kLmMoo,
                   Method::kCeres}) {
    Method parsed;
    ASSERT_TRUE(StringToMethod(MethodToString(m), &parsed));
    EXPECT_EQ(parsed, m);
  }
  Method parsed;
  EXPECT_FALSE(StringToMethod("newton", &parsed));
}

TEST(DampingScaling, RoundTripsThroughStrings) {
  for (DampingScaling d : {DampingScaling::kIdentity, DampingScaling::kJacobianColumnNorms}) {
    DampingScaling parsed;
    ASSERT_TRUE(StringToDampingScaling(DampingScalingToString(d), &parsed));
    EXPECT_EQ(parsed, d);
  }
  DampingScaling parsed;
  EXPECT_FALSE(StringToDampingScaling("more", &parsed));
}

}  // namespace
}  // namespace ceres_asker
