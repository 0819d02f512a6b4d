#include "examples/bal/bal_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace ceres_asker {
namespace bal {
namespace {

// Minimum, median (the lower one for an even count) and maximum of counts.
void Summarize(std::vector<int> counts, int* min, int* median, int* max) {
  if (counts.empty()) return;
  *min = *std::min_element(counts.begin(), counts.end());
  *max = *std::max_element(counts.begin(), counts.end());
  auto middle = counts.begin() + (counts.size() - 1) / 2;
  std::nth_element(counts.begin(), middle, counts.end());
  *median = *middle;
}

}  // namespace

std::string BalStatistics::ToString() const {
  char line[512];
  std::snprintf(line, sizeof(line),
                "cameras %d, points %d, observations %d; track length mean %.2f "
                "(min %d, median %d, max %d); observations per camera mean %.0f "
                "(min %d, median %d, max %d); max |x| %.0f px, max |y| %.0f px",
                num_cameras, num_points, num_observations, mean_track_length,
                min_track_length, median_track_length, max_track_length,
                mean_observations_per_camera, min_observations_per_camera,
                median_observations_per_camera, max_observations_per_camera, max_abs_x,
                max_abs_y);
  return line;
}

BalStatistics ComputeBalStatistics(const BalProblem& problem) {
  BalStatistics s;
  s.num_cameras = problem.num_cameras();
  s.num_points = problem.num_points();
  s.num_observations = problem.num_observations();
  std::vector<int> per_point(problem.num_points(), 0);
  std::vector<int> per_camera(problem.num_cameras(), 0);
  for (int k = 0; k < problem.num_observations(); ++k) {
    ++per_point[problem.point_index()[k]];
    ++per_camera[problem.camera_index()[k]];
    s.max_abs_x = std::max(s.max_abs_x, std::abs(problem.observed_x(k)));
    s.max_abs_y = std::max(s.max_abs_y, std::abs(problem.observed_y(k)));
  }
  per_point.erase(std::remove(per_point.begin(), per_point.end(), 0), per_point.end());
  if (!per_point.empty()) {
    s.mean_track_length = static_cast<double>(s.num_observations) / per_point.size();
    Summarize(std::move(per_point), &s.min_track_length, &s.median_track_length,
              &s.max_track_length);
  }
  if (!per_camera.empty()) {
    s.mean_observations_per_camera = static_cast<double>(s.num_observations) / s.num_cameras;
    Summarize(std::move(per_camera), &s.min_observations_per_camera,
              &s.median_observations_per_camera, &s.max_observations_per_camera);
  }
  return s;
}

}  // namespace bal
}  // namespace ceres_asker
