#include "examples/pose_graph/problem_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "ceres/manifold.h"
#include "ceres_asker/smooth_truncated_loss.h"
#include "examples/pose_graph/angle_manifold.h"
#include "examples/pose_graph/dcs_loss.h"
#include "examples/pose_graph/edge_residuals.h"

namespace ceres_asker {
namespace pose_graph {

namespace {

// τ² of the rule in units of χ²_dof(0.99).
double SquaredThresholdFactor(ThresholdRule rule) {
  switch (rule) {
    case ThresholdRule::kConvexChiSquare99:
      return 3.0;
    case ThresholdRule::kTlsChiSquare99:
      return 2.0;
    case ThresholdRule::kChiSquare99:
      break;
  }
  return 1.0;
}

}  // namespace

double InlierThreshold(int dimension, ThresholdRule rule) {
  const double chi2 = dimension == 2 ? kChiSquare99Dof3 : kChiSquare99Dof6;
  return std::sqrt(SquaredThresholdFactor(rule) * chi2);
}

double HeldStartWidthScale(ThresholdRule rule, double chi2_initial_scale) {
  const double width = (1.0 + chi2_initial_scale * chi2_initial_scale) /
                       std::sqrt(SquaredThresholdFactor(rule));
  return std::sqrt(std::max(0.0, width - 1.0));
}

bool StringToThresholdRule(const std::string& name, ThresholdRule* rule) {
  if (name == "chi2_99") {
    *rule = ThresholdRule::kChiSquare99;
  } else if (name == "convex_chi2_99") {
    *rule = ThresholdRule::kConvexChiSquare99;
  } else if (name == "tls_chi2_99") {
    *rule = ThresholdRule::kTlsChiSquare99;
  } else {
    return false;
  }
  return true;
}

namespace {

ceres::LossFunction* MakeLoss(Kernel kernel, double tau) {
  switch (kernel) {
    case Kernel::kNone:
      return nullptr;
    case Kernel::kSmoothTruncated:
      return new SmoothTruncatedLoss(tau);
    case Kernel::kCauchy:
      return new ceres::CauchyLoss(tau);
    case Kernel::kHuber:
      return new ceres::HuberLoss(tau);
    case Kernel::kDcs:
      return new DcsLoss(1.0);
  }
  return nullptr;
}

}  // namespace

std::unique_ptr<PoseGraphProblem> PoseGraphProblem::Create(const PoseGraph& graph,
                                                           const Trajectory& initial,
                                                           Kernel kernel,
                                                           RobustEdges robust_edges,
                                                           ThresholdRule rule,
                                                           std::string* error) {
  const int n = graph.NumPoses();
  if (graph.dimension != 2 && graph.dimension != 3) {
    *error = "PoseGraphProblem: dimension " + std::to_string(graph.dimension) + ", expected 2 or 3";
    return nullptr;
  }
  if (initial.dimension != graph.dimension || initial.size() != n) {
    *error = "PoseGraphProblem: the initial trajectory has " + std::to_string(initial.size()) +
             " poses of dimension " + std::to_string(initial.dimension) + ", the graph " +
             std::to_string(n) + " of dimension " + std::to_string(graph.dimension);
    return nullptr;
  }
  std::unique_ptr<PoseGraphProblem> result(new PoseGraphProblem);
  PoseGraphProblem& pg = *result;
  pg.dimension_ = graph.dimension;
  pg.tau_ = InlierThreshold(graph.dimension, rule);
  pg.problem_ = std::make_unique<ceres::Problem>();
  const int d = graph.dimension;
  pg.positions_.resize(d * n);
  pg.orientations_.resize(d == 2 ? n : 4 * n);
  for (int k = 0; k < n; ++k) {
    if (d == 2) {
      pg.positions_[2 * k] = initial.poses2d[k].p.x();
      pg.positions_[2 * k + 1] = initial.poses2d[k].p.y();
      pg.orientations_[k] = NormalizeAngle(initial.poses2d[k].theta);
    } else {
      Eigen::Map<Eigen::Vector3d>(&pg.positions_[3 * k]) = initial.poses3d[k].p;
      Eigen::Map<Eigen::Quaterniond>(&pg.orientations_[4 * k]) = initial.poses3d[k].q.normalized();
    }
  }

  ceres::Problem* problem = pg.problem_.get();
  std::vector<bool> added(n, false);
  auto add_pose = [&](int k) {
    if (added[k]) return;
    added[k] = true;
    problem->AddParameterBlock(pg.position(k), d);
    if (d == 2) {
      problem->AddParameterBlock(pg.orientation(k), 1, new AngleManifold);
    } else {
      problem->AddParameterBlock(pg.orientation(k), 4, new ceres::EigenQuaternionManifold);
    }
  };
  for (const Edge& e : graph.edges) {
    if (e.from < 0 || e.from >= n || e.to < 0 || e.to >= n) {
      *error = "PoseGraphProblem: an edge joins poses " + std::to_string(e.from) + " and " +
               std::to_string(e.to) + " of " + std::to_string(n);
      return nullptr;
    }
    add_pose(e.from);
    add_pose(e.to);
    const bool robust = robust_edges == RobustEdges::kAll || !e.is_odometry;
    ceres::CostFunction* cost =
        d == 2 ? Edge2dResidual::Create(e.measurement2d, e.information)
               : new Edge3dCostFunction(e.measurement3d, e.information);
    ceres::LossFunction* loss = robust ? MakeLoss(kernel, pg.tau_) : nullptr;
    pg.residual_blocks_.push_back(problem->AddResidualBlock(
        cost, loss, pg.position(e.from), pg.orientation(e.from), pg.position(e.to),
        pg.orientation(e.to)));
    pg.is_robust_.push_back(robust && loss != nullptr);
    pg.is_odometry_.push_back(e.is_odometry);
    pg.index_gaps_.push_back(std::abs(e.to - e.from));
  }
  for (int k = 0; k < n; ++k) {
    if (!added[k] || !(k == 0 || graph.is_fixed[k])) continue;
    problem->SetParameterBlockConstant(pg.position(k));
    problem->SetParameterBlockConstant(pg.orientation(k));
  }
  return result;
}

std::vector<ceres::ResidualBlockId> PoseGraphProblem::OdometryBlocks() const {
  std::vector<ceres::ResidualBlockId> blocks;
  for (size_t e = 0; e < residual_blocks_.size(); ++e) {
    if (is_odometry_[e]) blocks.push_back(residual_blocks_[e]);
  }
  return blocks;
}

std::vector<ceres::ResidualBlockId> PoseGraphProblem::SubsetBlocks(int max_index_gap) const {
  std::vector<ceres::ResidualBlockId> blocks;
  for (size_t e = 0; e < residual_blocks_.size(); ++e) {
    if (is_odometry_[e] || index_gaps_[e] <= max_index_gap) blocks.push_back(residual_blocks_[e]);
  }
  return blocks;
}

Trajectory PoseGraphProblem::CurrentTrajectory() const {
  Trajectory t;
  t.dimension = dimension_;
  const int n = static_cast<int>(positions_.size()) / dimension_;
  for (int k = 0; k < n; ++k) {
    if (dimension_ == 2) {
      Pose2d p;
      p.p = Eigen::Vector2d(positions_[2 * k], positions_[2 * k + 1]);
      p.theta = NormalizeAngle(orientations_[k]);
      t.poses2d.push_back(p);
    } else {
      Pose3d p;
      p.p = Eigen::Map<const Eigen::Vector3d>(&positions_[3 * k]);
      p.q = Eigen::Map<const Eigen::Quaterniond>(&orientations_[4 * k]).normalized();
      t.poses3d.push_back(p);
    }
  }
  return t;
}

std::vector<double> PoseGraphProblem::ResidualNorms() const {
  std::vector<double> norms;
  norms.reserve(residual_blocks_.size());
  const int m = dimension_ == 2 ? 3 : 6;
  std::vector<double> r(m);
  for (ceres::ResidualBlockId id : residual_blocks_) {
    double cost = 0.0;
    if (!problem_->EvaluateResidualBlock(id, /*apply_loss_function=*/false, &cost, r.data(),
                                         nullptr)) {
      norms.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    double sum = 0.0;
    for (double v : r) sum += v * v;
    norms.push_back(std::sqrt(sum));
  }
  return norms;
}

}  // namespace pose_graph
}  // namespace ceres_asker
