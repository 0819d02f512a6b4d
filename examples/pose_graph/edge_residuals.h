// The residual of one pose-graph edge, whitened: r = U e with UᵀU = Ω the
// edge's information (U is the upper Cholesky factor, U = Lᵀ for Ω = L Lᵀ),
// so that ‖r‖² = eᵀ Ω e, the edge's χ² (Mahalanobis) error. This is the unit
// the robust kernels' thresholds are in: for an inlier ‖r‖² ~ χ²(dim).
// (Ceres' own pose_graph examples multiply by L instead, which gives the
// same ‖r‖² only for a diagonal Ω.)
#ifndef CERES_ASKER_EXAMPLES_POSE_GRAPH_EDGE_RESIDUALS_H_
#define CERES_ASKER_EXAMPLES_POSE_GRAPH_EDGE_RESIDUALS_H_

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "Eigen/Geometry"
#include "ceres/autodiff_cost_function.h"
#include "ceres/jet.h"
#include "ceres/sized_cost_function.h"
#include "examples/pose_graph/pose_graph.h"

namespace ceres_asker {
namespace pose_graph {

// U with UᵀU = information (information must be positive definite).
inline Eigen::MatrixXd SqrtInformation(const Eigen::MatrixXd& information) {
  return information.llt().matrixU();
}

template <typename T>
T NormalizeAngleT(const T& theta) {
  // θ − 2π ⌊(θ + π) / 2π⌋, in [−π, π); differentiable almost everywhere.
  const T two_pi(2.0 * M_PI);
  using std::floor;
  return theta - two_pi * floor((theta + T(M_PI)) / two_pi);
}

// 2D edge a → b over (p_a, θ_a, p_b, θ_b):
//   e = (R(θ_a)ᵀ (p_b − p_a) − Δp,  normalise(θ_b − θ_a − Δθ)).
class Edge2dResidual {
 public:
  Edge2dResidual(const Pose2d& measurement, const Eigen::Matrix3d& information)
      : measurement_(measurement), sqrt_information_(SqrtInformation(information)) {}

  template <typename T>
  bool operator()(const T* p_a, const T* theta_a, const T* p_b, const T* theta_b,
                  T* residual) const {
    using std::cos;
    using std::sin;
    const T c = cos(theta_a[0]);
    const T s = sin(theta_a[0]);
    const T dx = p_b[0] - p_a[0];
    const T dy = p_b[1] - p_a[1];
    Eigen::Matrix<T, 3, 1> e;
    e(0) = c * dx + s * dy - T(measurement_.p.x());
    e(1) = -s * dx + c * dy - T(measurement_.p.y());
    e(2) = NormalizeAngleT(theta_b[0] - theta_a[0] - T(measurement_.theta));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residual);
    r = sqrt_information_.template cast<T>() * e;
    return true;
  }

  static ceres::CostFunction* Create(const Pose2d& measurement,
                                     const Eigen::Matrix3d& information) {
    return new ceres::AutoDiffCostFunction<Edge2dResidual, 3, 2, 1, 2, 1>(
        new Edge2dResidual(measurement, information));
  }

 private:
  Pose2d measurement_;
  Eigen::Matrix3d sqrt_information_;
};

// 3D edge a → b over (p_a, q_a, p_b, q_b), quaternions in Eigen's (x, y, z, w)
// storage order (ceres::EigenQuaternionManifold):
//   e = (q_aᵀ(p_b − p_a) − Δp,  2 vec(Δq ⊗ (q_a⁻¹ q_b)⁻¹)),
// the rotation part being the rotation vector of the discrepancy to first
// order (radians). Δq ⊗ … and its negative are the same rotation; the one
// with w ≥ 0 is used, so that a small discrepancy always gives a small error.
// The problem builder uses Edge3dCostFunction below (the same residual with
// its Jacobian written out); this automatic form is its reference in the
// tests.
class Edge3dResidual {
 public:
  Edge3dResidual(const Pose3d& measurement, const Eigen::Matrix<double, 6, 6>& information)
      : measurement_(measurement), sqrt_information_(SqrtInformation(information)) {}

  template <typename T>
  bool operator()(const T* p_a_ptr, const T* q_a_ptr, const T* p_b_ptr, const T* q_b_ptr,
                  T* residual) const {
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(p_a_ptr);
    Eigen::Map<const Eigen::Quaternion<T>> q_a(q_a_ptr);
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_b(p_b_ptr);
    Eigen::Map<const Eigen::Quaternion<T>> q_b(q_b_ptr);
    const Eigen::Quaternion<T> q_a_inverse = q_a.conjugate();
    const Eigen::Quaternion<T> q_ab = q_a_inverse * q_b;
    const Eigen::Matrix<T, 3, 1> p_ab = q_a_inverse * (p_b - p_a);
    Eigen::Quaternion<T> delta = measurement_.q.template cast<T>() * q_ab.conjugate();
    if (delta.w() < T(0.0)) delta.coeffs() = -delta.coeffs();
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = p_ab - measurement_.p.template cast<T>();
    e.template tail<3>() = T(2.0) * delta.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information_.template cast<T>() * e;
    return true;
  }

  static ceres::CostFunction* Create(const Pose3d& measurement,
                                     const Eigen::Matrix<double, 6, 6>& information) {
    return new ceres::AutoDiffCostFunction<Edge3dResidual, 6, 3, 4, 3, 4>(
        new Edge3dResidual(measurement, information));
  }

  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

 private:
  Pose3d measurement_;
  Eigen::Matrix<double, 6, 6> sqrt_information_;
};

// Edge3dResidual with its Jacobians written out: the same residual, and the
// derivatives of the same expressions (Eigen's quaternion product and
// rotation of a vector, taken as they are computed, so also off the unit
// sphere) with respect to the 14 ambient coordinates. The quaternion
// manifold's PlusJacobian is applied afterwards, as to the automatic ones.
// Why: a profile of ASKER on a 400-pose 3-D graph put about 30 % of its time
// in the automatic differentiation of this residual (Jets of 14 partials);
// docs/POSE_GRAPH.md, "The 3-D edge's Jacobian".
class Edge3dCostFunction final : public ceres::SizedCostFunction<6, 3, 4, 3, 4> {
 public:
  Edge3dCostFunction(const Pose3d& measurement, const Eigen::Matrix<double, 6, 6>& information)
      : measurement_(measurement), sqrt_information_(SqrtInformation(information)) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    using Mat3 = Eigen::Matrix3d;
    using Vec3 = Eigen::Vector3d;
    using Quat = Eigen::Quaterniond;
    const Eigen::Map<const Vec3> p_a(parameters[0]);
    const Eigen::Map<const Quat> q_a(parameters[1]);
    const Eigen::Map<const Vec3> p_b(parameters[2]);
    const Eigen::Map<const Quat> q_b(parameters[3]);
    // As Edge3dResidual: p_ab = conj(q_a) ∘ d, Δ = z_q ⊗ conj(q_b) ⊗ q_a
    // (= z_q ⊗ conj(conj(q_a) ⊗ q_b)), sign chosen so that Δ.w ≥ 0.
    const Quat q_a_conjugate = q_a.conjugate();
    const Vec3 d = p_b - p_a;
    const Vec3 p_ab = q_a_conjugate * d;
    const Quat zb = measurement_.q * q_b.conjugate();
    const Quat delta = zb * q_a;
    const double sign = delta.w() < 0.0 ? -1.0 : 1.0;
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = p_ab - measurement_.p;
    e.tail<3>() = (2.0 * sign) * delta.vec();
    Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
    r = sqrt_information_ * e;
    if (jacobians == nullptr) return true;

    // Eigen rotates v by (u, w) as v + 2w (u × v) + 2 u × (u × v): linear in
    // v with the matrix `rotation` below (a rotation on the unit sphere
    // only); its derivatives in u and w follow from
    // u × (u × v) = u (u·v) − v (u·u).
    const Vec3 u = q_a_conjugate.vec();
    const double w = q_a_conjugate.w();
    const Mat3 ux = Skew(u);
    const Mat3 rotation = Mat3::Identity() + 2.0 * w * ux + 2.0 * ux * ux;
    const Mat3 d_p_d_u = -2.0 * w * Skew(d) +
                         2.0 * (u * d.transpose() + u.dot(d) * Mat3::Identity() -
                                2.0 * d * u.transpose());
    const Vec3 d_p_d_w = 2.0 * u.cross(d);
    // Δ is linear in q_a (left product with zb) and in q_b (through its
    // conjugate: z_q ⊗ (conj(q_b) ⊗ q_a) = L(z_q) R(q_a) conj(q_b)).
    const Eigen::Matrix4d d_delta_d_qa = LeftProduct(zb);
    Eigen::Matrix4d d_delta_d_qb = LeftProduct(measurement_.q) * RightProduct(q_a);
    d_delta_d_qb.leftCols<3>() *= -1.0;

    Eigen::Matrix<double, 6, 14> je = Eigen::Matrix<double, 6, 14>::Zero();
    je.block<3, 3>(0, 0) = -rotation;
    // u = −vec(q_a), w = w(q_a).
    je.block<3, 3>(0, 3) = -d_p_d_u;
    je.block<3, 1>(0, 6) = d_p_d_w;
    je.block<3, 3>(0, 7) = rotation;
    je.block<3, 4>(3, 3) = (2.0 * sign) * d_delta_d_qa.topRows<3>();
    je.block<3, 4>(3, 10) = (2.0 * sign) * d_delta_d_qb.topRows<3>();
    const Eigen::Matrix<double, 6, 14> jr = sqrt_information_ * je;
    static constexpr int kOffsets[5] = {0, 3, 7, 10, 14};
    for (int k = 0; k < 4; ++k) {
      if (jacobians[k] == nullptr) continue;
      const int size = kOffsets[k + 1] - kOffsets[k];
      Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[k], 6,
                                                                            size) =
          jr.middleCols(kOffsets[k], size);
    }
    return true;
  }

  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

 private:
  static Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
    return m;
  }
  // p ⊗ q = LeftProduct(p) q = RightProduct(q) p, quaternions as (x, y, z, w).
  static Eigen::Matrix4d LeftProduct(const Eigen::Quaterniond& p) {
    Eigen::Matrix4d m;
    m.topLeftCorner<3, 3>() = p.w() * Eigen::Matrix3d::Identity() + Skew(p.vec());
    m.topRightCorner<3, 1>() = p.vec();
    m.bottomLeftCorner<1, 3>() = -p.vec().transpose();
    m(3, 3) = p.w();
    return m;
  }
  static Eigen::Matrix4d RightProduct(const Eigen::Quaterniond& q) {
    Eigen::Matrix4d m;
    m.topLeftCorner<3, 3>() = q.w() * Eigen::Matrix3d::Identity() - Skew(q.vec());
    m.topRightCorner<3, 1>() = q.vec();
    m.bottomLeftCorner<1, 3>() = -q.vec().transpose();
    m(3, 3) = q.w();
    return m;
  }

  Pose3d measurement_;
  Eigen::Matrix<double, 6, 6> sqrt_information_;
};

}  // namespace pose_graph
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_POSE_GRAPH_EDGE_RESIDUALS_H_
