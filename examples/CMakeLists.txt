add_subdirectory(bal)

add_executable(robust_fit_demo robust_fit_demo.cc)
target_link_libraries(robust_fit_demo PRIVATE ceres_asker::ceres_asker)
