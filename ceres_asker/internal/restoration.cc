#include "ceres_asker/internal/restoration.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ceres_asker {
namespace internal {
namespace {

// ρ(t²) and max(0, ρ'(t²)) of one scaled residual, t² = ‖r‖²/σ².
void Kernel(const ceres::LossFunction* loss, double t2, double* rho0,
            double* weight) {
  double rho[3];
  loss->Evaluate(t2, rho);
  *rho0 = rho[0];
  *weight = std::max(0.0, rho[1]);
}

// The kernels of every block at the scales factor · scales[i], in one batch
// (input.kernels is vectorized): ρ, ρ', ρ'' of block i at [3i, 3i + 3).
const double* BatchedKernels(const RestorationInput& input,
                             const std::vector<double>& scales, double factor) {
  return input.kernels->Evaluate([&](int i) {
    const double si = factor * scales[i];
    const double sigma = 1.0 + si * si;
    return input.squared_norms[i] / (sigma * sigma);
  });
}

bool Batched(const RestorationInput& input) {
  return input.kernels != nullptr && input.kernels->vectorized();
}

}  // namespace

void ScaledObjective(const RestorationInput& input,
                     const std::vector<double>& scales, double* f, double* h) {
  double fsum = input.plain_cost, hsum = 0.0;
  const double* batch = Batched(input) ? BatchedKernels(input, scales, 1.0) : nullptr;
  for (size_t i = 0; i < scales.size(); ++i) {
    const double sigma = 1.0 + scales[i] * scales[i];
    double rho0, w;
    if (batch != nullptr) {
      rho0 = batch[3 * i];
    } else {
      Kernel(input.losses[i], input.squared_norms[i] / (sigma * sigma), &rho0,
             &w);
    }
    fsum += 0.5 * rho0;
    hsum += scales[i] * scales[i];
  }
  *f = fsum;
  *h = hsum;
}

RestorationResult ComputeRestorationStep(const RestorationInput& input,
                                         const Filter& filter, int grid_size,
                                         double max_gamma,
                                         std::vector<double>* new_scales,
                                         std::vector<double>* gradient) {
  const int n = static_cast<int>(input.scales.size());
  const int num_tangent = static_cast<int>(input.plain_gradient.size());
  gradient->resize(num_tangent);
  new_scales->resize(n);
  RestorationResult best;
  double best_angle = std::numeric_limits<double>::infinity();
  std::vector<double>& s = *new_scales;
  for (int g = 0; g < grid_size; ++g) {
    const double gamma =
        grid_size == 1
            ? max_gamma
            : -max_gamma + 2.0 * max_gamma * g / (grid_size - 1);
    double f = input.plain_cost, h = 0.0;
    double grad_s_dot_h = 0.0, grad_s_norm2 = 0.0;
    std::copy(input.plain_gradient.begin(), input.plain_gradient.end(),
              gradient->begin());
    const double* batch =
        Batched(input) ? BatchedKernels(input, input.scales, 1.0 - gamma) : nullptr;
    for (int i = 0; i < n; ++i) {
      const double si = (1.0 - gamma) * input.scales[i];
      const double sigma = 1.0 + si * si;
      const double r2 = input.squared_norms[i];
      double rho0, w;
      if (batch != nullptr) {
        rho0 = batch[3 * i];
        w = std::max(0.0, batch[3 * i + 1]);
      } else {
        Kernel(input.losses[i], r2 / (sigma * sigma), &rho0, &w);
      }
      f += 0.5 * rho0;
      h += si * si;
      // ∂f_i/∂θ = ρ'/σ² · J_iᵀr_i;  ∂f_i/∂s_i = −2 s_i ρ' ‖r_i‖² / σ³.
      const double wt = w / (sigma * sigma);
      if (input.gradients != nullptr) {
        input.gradients->SetWeight(i, wt);
      } else {
        for (int k = input.gradient_rows[i]; k < input.gradient_rows[i + 1];
             ++k) {
          (*gradient)[input.gradient_cols[k]] += wt * input.gradient_values[k];
        }
      }
      const double dfds = -2.0 * si * wt * r2 / sigma;
      grad_s_norm2 += dfds * dfds;
      grad_s_dot_h += dfds * 2.0 * si;
    }
    if (!filter.IsAcceptable(f, h)) continue;
    if (input.gradients != nullptr) input.gradients->AddTo(gradient->data());
    double grad_theta_norm2 = 0.0;
    for (double v : *gradient) grad_theta_norm2 += v * v;
    const double grad_norm = std::sqrt(grad_theta_norm2 + grad_s_norm2);
    const double h_grad_norm = 2.0 * std::sqrt(h);
    double angle = 0.5 * M_PI;  // undefined at a zero gradient
    if (grad_norm > 0.0 && h_grad_norm > 0.0) {
      const double c = grad_s_dot_h / (grad_norm * h_grad_norm);
      angle = std::acos(std::max(-1.0, std::min(1.0, c)));
    }
    if (angle < best_angle) {
      best_angle = angle;
      best.gamma = gamma;
      best.f = f;
      best.h = h;
      best.angle = angle;
      best.found_acceptable = true;
    }
  }
  if (!best.found_acceptable) best.gamma = 0.5;
  for (int i = 0; i < n; ++i) s[i] = (1.0 - best.gamma) * input.scales[i];
  if (!best.found_acceptable) ScaledObjective(input, s, &best.f, &best.h);
  return best;
}

}  // namespace internal
}  // namespace ceres_asker
