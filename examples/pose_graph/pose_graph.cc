#include "examples/pose_graph/pose_graph.h"

#include <cmath>

namespace ceres_asker {
namespace pose_graph {

Eigen::Vector3d Trajectory::Position(int k) const {
  if (dimension == 2) return Eigen::Vector3d(poses2d[k].p.x(), poses2d[k].p.y(), 0.0);
  return poses3d[k].p;
}

int PoseGraph::NumLoopClosures() const {
  int n = 0;
  for (const Edge& e : edges) n += e.is_odometry ? 0 : 1;
  return n;
}

double NormalizeAngle(double theta) {
  // atan2 is exact also for angles many turns away, but its range is
  // [−π, π]: atan2(−0, −1) and −π itself (sin(−π) rounds to −1.2e-16) give
  // −π, which the half-open (−π, π] maps to π.
  const double normalized = std::atan2(std::sin(theta), std::cos(theta));
  return normalized == -M_PI ? M_PI : normalized;
}

Pose2d Compose(const Pose2d& a, const Pose2d& b) {
  const Eigen::Rotation2Dd r(a.theta);
  Pose2d c;
  c.p = a.p + r * b.p;
  c.theta = NormalizeAngle(a.theta + b.theta);
  return c;
}

Pose2d Inverse(const Pose2d& a) {
  Pose2d c;
  c.theta = NormalizeAngle(-a.theta);
  c.p = -(Eigen::Rotation2Dd(c.theta) * a.p);
  return c;
}

Pose3d Compose(const Pose3d& a, const Pose3d& b) {
  Pose3d c;
  c.p = a.p + a.q * b.p;
  c.q = (a.q * b.q).normalized();
  return c;
}

Pose3d Inverse(const Pose3d& a) {
  Pose3d c;
  c.q = a.q.conjugate();
  c.p = -(c.q * a.p);
  return c;
}

Pose2d Between(const Pose2d& from, const Pose2d& to) { return Compose(Inverse(from), to); }
Pose3d Between(const Pose3d& from, const Pose3d& to) { return Compose(Inverse(from), to); }

}  // namespace pose_graph
}  // namespace ceres_asker
