# Tests of the bundle adjustment support library (examples/bal).
find_package(BZip2 REQUIRED)

ceres_asker_add_test(bal_problem_test bal_problem_test.cc
  LIBS ceres_asker_bal BZip2::BZip2 GTest::gmock)
ceres_asker_add_test(camera_models_test camera_models_test.cc
  LIBS ceres_asker_bal GTest::gmock)
ceres_asker_add_test(synthetic_scene_test synthetic_scene_test.cc
  LIBS ceres_asker_bal GTest::gmock)
ceres_asker_add_test(city_scene_test city_scene_test.cc
  LIBS ceres_asker_bal BZip2::BZip2 GTest::gmock)
ceres_asker_add_test(bundle_adjustment_test bundle_adjustment_test.cc LIBS ceres_asker_ba_runner)
# The native step solver against dense solves, and against Ceres' steps on
# synthetic bundle adjustment (examples/bal).
ceres_asker_add_test(normal_equations_solver_test normal_equations_solver_test.cc
  LIBS ceres_asker_bal)
