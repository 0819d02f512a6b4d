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
# bundle_adjuster's city flags end to end: generate and write .bz2, and
# nothing else (no method asked for); read it back with the statistics the
# generator was asked for; write it plain. In a fresh temporary directory,
# removed afterwards; the shell's exit status decides.
if(TARGET bundle_adjuster)
  add_test(NAME bundle_adjuster.city_write_bal
    COMMAND sh -c "d=$(mktemp -d) || exit 1; b=$<TARGET_FILE:bundle_adjuster>; \
out=$($b --synthetic_scene=city --city_observations=20000 --city_observations_per_camera=500 \
  --write_bal=$d/city.txt.bz2) && echo \"$out\" && ! echo \"$out\" | grep -q Termination && \
out=$($b --input=$d/city.txt.bz2 --print_statistics --write_bal=$d/city.txt) && echo \"$out\" && \
echo \"$out\" | grep -q 'cameras 40, points [0-9]*, observations 2000[01];' && \
test -s $d/city.txt; rc=$?; rm -rf $d; exit $rc")
endif()
ceres_asker_add_test(progress_test progress_test.cc LIBS ceres_asker_bal)
