// Small 3-vector and rotation helpers shared by the synthetic scene
// generators (synthetic_scene.cc, city_scene.cc).
#ifndef CERES_ASKER_EXAMPLES_BAL_SCENE_GEOMETRY_H_
#define CERES_ASKER_EXAMPLES_BAL_SCENE_GEOMETRY_H_

#include <cmath>

#include "ceres/rotation.h"

namespace ceres_asker {
namespace bal {

inline double Dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void Cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

inline void Normalize(double v[3]) {
  const double n = std::sqrt(Dot(v, v));
  for (int i = 0; i < 3; ++i) v[i] /= n;
}

// camera's rotation (BAL angle-axis, camera[0..2]) <- R(delta) * R(camera).
inline void ComposeRotation(const double delta[3], double camera[9]) {
  double D[9], R[9], out[9];
  ceres::AngleAxisToRotationMatrix(delta, ceres::RowMajorAdapter3x3(D));
  ceres::AngleAxisToRotationMatrix(camera, ceres::RowMajorAdapter3x3(R));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out[3 * i + j] = D[3 * i] * R[j] + D[3 * i + 1] * R[3 + j] + D[3 * i + 2] * R[6 + j];
    }
  }
  const double* const_out = out;
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(const_out), camera);
}

}  // namespace bal
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_BAL_SCENE_GEOMETRY_H_
