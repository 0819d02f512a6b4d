// The pose-graph problem as a ceres::Problem: per pose a position block
// (2 or 3) and an orientation block (θ on AngleManifold, or a quaternion in
// Eigen's x y z w order on ceres::EigenQuaternionManifold), one whitened
// residual per edge (edge_residuals.h), pose 0 and every FIX pose constant
// (the gauge: the result needs no alignment to be compared with another
// solution of the same graph).
//
// Which edges are robust: the loop closures (odometry is trusted, as in the
// literature), or all of them. The kernel's threshold is the one rule this
// example uses: τ² = χ²_dim(0.99), the 99 % quantile of an inlier's ‖r‖² in
// whitened units — 11.34 for 3 DoF, 16.81 for 6 DoF — so no threshold is
// tuned per dataset.
#ifndef CERES_ASKER_EXAMPLES_POSE_GRAPH_PROBLEM_BUILDER_H_
#define CERES_ASKER_EXAMPLES_POSE_GRAPH_PROBLEM_BUILDER_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/loss_function.h"
#include "ceres/problem.h"
#include "examples/pose_graph/pose_graph.h"

namespace ceres_asker {
namespace pose_graph {

// χ²(0.99) quantiles for the two edge dimensions.
constexpr double kChiSquare99Dof3 = 11.344866730144373;
constexpr double kChiSquare99Dof6 = 16.811893829770927;

// How the kernel's threshold τ follows from the edge's dimension (dof = 3 in
// 2D, 6 in 3D); both are rules on the whitened χ² distribution of an inlier,
// never a number per dataset.
enum class ThresholdRule {
  // τ² = χ²_dof(0.99): 99 % of the inliers' ‖r‖² lie below τ².
  kChiSquare99,
  // τ² = 3·χ²_dof(0.99): the smooth truncated kernel is convex for
  // ‖r‖² < τ²/3, so this puts the 99 % quantile in its convex region.
  kConvexChiSquare99,
  // τ² = 2·χ²_dof(0.99): the smooth truncated kernel caps an edge's cost at
  // τ²/4, truncated least squares (GTSAM's GNC-TLS) at χ²/2 for the same
  // threshold value; with 2·χ² the two caps agree, so dropping a loop closure
  // is worth the same to ASKER as to GNC-TLS at probability 0.99. At 1·χ² the
  // cap is half as high, and on a sparse walk dropping true loop closures
  // lowers the objective (docs/POSE_GRAPH.md, synthetic_3d).
  kTlsChiSquare99,
};

// The inlier threshold on ‖r‖ (not squared) for an edge of a graph of this
// dimension: sqrt(χ²_dof(0.99)) by default, √3 times that with
// kConvexChiSquare99, √2 times that with kTlsChiSquare99.
double InlierThreshold(int dimension, ThresholdRule rule = ThresholdRule::kChiSquare99);
// "chi2_99", "convex_chi2_99" and "tls_chi2_99".
bool StringToThresholdRule(const std::string& name, ThresholdRule* rule);

// ASKER's graduation starts at the widened threshold (1 + s₀²)·τ, so a rule
// with a larger τ also gives every outlier more room in the first
// iterations (the convex rule's losses with outliers, docs/POSE_GRAPH.md).
// This is the s₀ that keeps the start width of the χ² rule at
// `chi2_initial_scale`: (1 + s₀²)·τ_rule = (1 + chi2_initial_scale²)·τ_χ².
// The ratio τ_rule / τ_χ² is the same in 2-D and 3-D, so no dimension is
// needed. Returns chi2_initial_scale for kChiSquare99, and 0 when the rule's
// τ alone is already wider than the χ² rule's start.
double HeldStartWidthScale(ThresholdRule rule, double chi2_initial_scale);

enum class Kernel {
  kNone,            // plain least squares
  kSmoothTruncated, // ceres_asker::SmoothTruncatedLoss(τ)
  kCauchy,          // ceres::CauchyLoss(τ)
  kHuber,           // ceres::HuberLoss(τ)
  kDcs,             // DcsLoss(Φ = 1)
};

enum class RobustEdges {
  kLoopClosures,  // odometry plain, loop closures robust
  kAll,           // every edge robust
};

class PoseGraphProblem {
 public:
  // Builds the problem with `initial` as the starting parameters. The
  // problem owns its cost functions, losses and manifolds.
  static std::unique_ptr<PoseGraphProblem> Create(const PoseGraph& graph,
                                                  const Trajectory& initial, Kernel kernel,
                                                  RobustEdges robust_edges, std::string* error) {
    return Create(graph, initial, kernel, robust_edges, ThresholdRule::kChiSquare99, error);
  }
  // The same with τ = InlierThreshold(graph.dimension, rule) for every
  // kernel that has a scale (not DCS, whose Φ = 1).
  static std::unique_ptr<PoseGraphProblem> Create(const PoseGraph& graph,
                                                  const Trajectory& initial, Kernel kernel,
                                                  RobustEdges robust_edges, ThresholdRule rule,
                                                  std::string* error);

  ceres::Problem* problem() { return problem_.get(); }
  // residual_blocks()[e] is edge e's block; is_robust(e) whether it has a loss.
  const std::vector<ceres::ResidualBlockId>& residual_blocks() const { return residual_blocks_; }
  bool is_robust(int edge) const { return is_robust_[edge]; }
  // The blocks of the odometry edges (pose k−1 to pose k): a spanning chain
  // without fill-in, the subset a SUBSET preconditioner can factor cheaply.
  std::vector<ceres::ResidualBlockId> OdometryBlocks() const;
  // The SUBSET preconditioner's blocks: the odometry edges and every other
  // edge whose poses are at most max_index_gap apart in the graph's order
  // (0 or 1: the odometry chain alone). Such local edges give the factor a
  // band of at most max_index_gap poses, while the outliers the literature
  // adds join random pairs and so mostly stay out (docs/POSE_GRAPH.md,
  // "Local edges in the SUBSET preconditioner").
  std::vector<ceres::ResidualBlockId> SubsetBlocks(int max_index_gap) const;
  double tau() const { return tau_; }

  // The current parameters as a trajectory (quaternions normalised).
  Trajectory CurrentTrajectory() const;
  // ‖r_e‖ (whitened) at the current parameters, per edge.
  std::vector<double> ResidualNorms() const;

  double* position(int k) { return &positions_[dimension_ * k]; }
  double* orientation(int k) {
    return dimension_ == 2 ? &orientations_[k] : &orientations_[4 * k];
  }

 private:
  PoseGraphProblem() = default;

  int dimension_ = 2;
  double tau_ = 0.0;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<double> positions_;
  std::vector<double> orientations_;
  std::vector<ceres::ResidualBlockId> residual_blocks_;
  std::vector<bool> is_robust_;
  std::vector<bool> is_odometry_;
  // |from − to| of each edge, in poses.
  std::vector<int> index_gaps_;
};

}  // namespace pose_graph
}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_POSE_GRAPH_PROBLEM_BUILDER_H_
