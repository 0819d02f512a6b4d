// ceres_asker: the graduated filter method ASKER for robust estimation on
// ceres::Problem (Le & Zach, CVPR 2020). Include this one header.
#ifndef CERES_ASKER_CERES_ASKER_H_
#define CERES_ASKER_CERES_ASKER_H_

#include "ceres_asker/options.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "ceres_asker/solve.h"
#include "ceres_asker/summary.h"
#include "ceres_asker/vectorized_loss_function.h"
#include "ceres_asker/version.h"

#endif  // CERES_ASKER_CERES_ASKER_H_
