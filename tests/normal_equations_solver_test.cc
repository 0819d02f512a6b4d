// NormalEquationsSolver (the native step solver) against a dense solve of
// the damped, re-weighted normal equations assembled independently from
// ceres::Problem::Evaluate, on bundle-adjustment-shaped problems (the
// compiled 2×3×6 / 2×3×9 kernels) and on a mixed structure (the general
// path: manifolds, constant blocks, several reduced blocks per row, rows
// without an eliminated block); its structural decisions (orderings,
// independent sets); and, through the public API, native steps against the
// shadow-problem (Ceres) steps and the fallbacks to the latter.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "ceres/ceres.h"
#include "ceres/rotation.h"
#include "ceres_asker/ceres_asker.h"
#include "ceres_asker/internal/block_model.h"
#include "ceres_asker/internal/normal_equations_solver.h"
#include "ceres_asker/internal/problem_data.h"
#include "examples/bal/bal_problem.h"
#include "examples/bal/camera_models.h"
#include "examples/bal/synthetic_scene.h"
#include "gtest/gtest.h"

namespace ceres_asker {
namespace internal {
namespace {

// ---------------------------------------------------------------------------
// The dense reference.
// ---------------------------------------------------------------------------

// Σ Ã_iᵀ Ã_i and Σ Ã_iᵀ ẽ_i over the tangent space, columns at each
// non-constant parameter block's ProblemData::tangent_offset.
struct DenseSystem {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
};

// Assembled from ceres::Problem::Evaluate (raw residuals, Jacobian already
// in tangent space), not from the ProblemData's buffers: the only thing
// taken from the ProblemData is the layout (block order, tangent offsets).
DenseSystem AssembleDense(ceres::Problem* problem, const ProblemData& data,
                          const std::vector<BlockModel>& models) {
  ceres::Problem::EvaluateOptions eo;
  // ProblemData's blocks are the problem's, in GetResidualBlocks' order.
  problem->GetResidualBlocks(&eo.residual_blocks);
  EXPECT_EQ(eo.residual_blocks.size(), data.residual_blocks().size());
  std::vector<std::pair<int, double*>> variable;
  for (const ParameterBlock& p : data.parameters()) {
    if (!p.constant) variable.emplace_back(p.tangent_offset, p.values);
  }
  std::sort(variable.begin(), variable.end());
  int expected_offset = 0;
  for (const auto& [offset, values] : variable) {
    EXPECT_EQ(offset, expected_offset);
    expected_offset += problem->ParameterBlockTangentSize(values);
    eo.parameter_blocks.push_back(values);
  }
  eo.apply_loss_function = false;
  eo.num_threads = 1;
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  EXPECT_TRUE(problem->Evaluate(eo, nullptr, &residuals, nullptr, &crs));
  const int n = data.tangent_size();
  EXPECT_EQ(crs.num_cols, n);
  EXPECT_EQ(crs.num_rows, data.num_residuals());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) {
      J(row, crs.cols[k]) = crs.values[k];
    }
  }
  DenseSystem sys;
  sys.H = Eigen::MatrixXd::Zero(n, n);
  sys.g = Eigen::VectorXd::Zero(n);
  int row = 0;
  for (size_t i = 0; i < data.residual_blocks().size(); ++i) {
    const int p = data.residual_blocks()[i].num_residuals;
    const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(residuals.data() + row, p);
    const double r2 = r.squaredNorm();
    const BlockModel& m = models[i];
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(p, p);
    if (r2 > 0.0) M -= (m.beta / r2) * r * r.transpose();
    const Eigen::MatrixXd A = m.alpha * M * J.middleRows(row, p);
    const Eigen::VectorXd e = m.epsilon * r;
    sys.H += A.transpose() * A;
    sys.g += A.transpose() * e;
    row += p;
  }
  EXPECT_EQ(row, crs.num_rows);
  return sys;
}

// (H + D) δ = −g with D_kk = max(λ, floor · H_kk).
Eigen::VectorXd DenseStep(const DenseSystem& sys, double lambda, double floor) {
  Eigen::MatrixXd K = sys.H;
  for (int k = 0; k < K.rows(); ++k) K(k, k) += std::max(lambda, floor * sys.H(k, k));
  return -K.ldlt().solve(sys.g);
}

std::vector<BlockModel> RandomModels(int num_blocks, std::mt19937* rng) {
  std::uniform_real_distribution<double> alpha(0.1, 1.0), beta(0.0, 1.0),
      epsilon(0.1, 1.0);
  std::vector<BlockModel> models(num_blocks);
  for (BlockModel& m : models) {
    // (0.1, 1]: 1.1 − U[0.1, 1.0) .
    m.alpha = 1.1 - alpha(*rng);
    m.beta = beta(*rng);
    m.epsilon = 1.1 - epsilon(*rng);
  }
  return models;
}

struct NativeStep {
  bool ok = false;
  Eigen::VectorXd delta;
  double gradient_max_norm = -1.0;
  std::string message;
};

NativeStep SolveNative(NormalEquationsSolver* solver, const ProblemData& data,
                       std::vector<BlockModel> models, double lambda,
                       double floor) {
  NativeStep s;
  // NaN everywhere: every tangent coordinate must be written.
  s.delta = Eigen::VectorXd::Constant(data.tangent_size(),
                                      std::numeric_limits<double>::quiet_NaN());
  s.ok = solver->Solve(nullptr, &models, lambda, floor, s.delta.data(),
                       &s.gradient_max_norm, &s.message);
  return s;
}

// ---------------------------------------------------------------------------
// Problems.
// ---------------------------------------------------------------------------

// A smooth, nonlinear "projection" of a 3-d point by an N-parameter camera
// (N = 6 or 9): the shape of bundle adjustment, not its geometry.
template <int N, typename T>
void Project(const T* c, const T* x, T* uv) {
  const T y0 = x[0] + c[2] * x[1] - c[1] * x[2] + c[3];
  const T y1 = x[1] - c[2] * x[0] + c[0] * x[2] + c[4];
  const T z = T(4.0) + x[2] + c[1] * x[0] - c[0] * x[1] + c[5];
  T u = y0 / z, v = y1 / z;
  if constexpr (N == 9) {
    const T q = u * u + v * v;
    const T s = c[6] * (T(1.0) + c[7] * q + c[8] * q * q);
    u *= s;
    v *= s;
  }
  uv[0] = u + T(0.2) * sin(c[0] * x[0]);
  uv[1] = v + T(0.2) * cos(c[1] * x[1]);
}

template <int N>
struct BaObservation {
  BaObservation(double u, double v) : u(u), v(v) {}
  template <typename T>
  bool operator()(const T* c, const T* x, T* r) const {
    Project<N>(c, x, r);
    r[0] -= T(u);
    r[1] -= T(v);
    return true;
  }
  double u, v;
};

// Two cameras and one point, two residuals (a "stereo" observation): a row
// of an eliminated block with two reduced blocks, inside the BA kernels.
template <int N>
struct StereoObservation {
  explicit StereoObservation(double d) : d(d) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* x, T* r) const {
    T ua[2], ub[2];
    Project<N>(a, x, ua);
    Project<N>(b, x, ub);
    r[0] = ua[0] - ub[0] - T(d);
    r[1] = ua[1] - T(0.5) * ub[1];
    return true;
  }
  double d;
};

// Rows without a point: a prior on one camera and a 3-d relative term on two.
template <int N>
struct CameraPrior {
  template <typename T>
  bool operator()(const T* c, T* r) const {
    for (int k = 0; k < N; ++k) r[k] = T(0.3) * c[k] - T(0.01 * k);
    return true;
  }
};
template <int N>
struct CameraPair {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = a[0] - b[0] + T(0.1) * sin(a[3]);
    r[1] = a[4] * b[5] - T(0.05);
    r[2] = a[N - 1] + b[N - 2] * b[1];
    return true;
  }
};

// Bundle-adjustment-shaped problem: cameras of size N, 3-d points each seen
// by 2–4 cameras, 2-d residuals, every third one with a loss.
template <int N>
struct BaLike {
  static constexpr int kCameras = 4;
  static constexpr int kPoints = 12;
  std::vector<double> cameras = std::vector<double>(N * kCameras);
  std::vector<double> points = std::vector<double>(3 * kPoints);
  ceres::CauchyLoss loss{1.0};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  int num_observations = 0;

  // extras: stereo rows, a camera prior, a camera–camera row and a constant
  // camera (all still within the compiled kernels' sizes).
  explicit BaLike(bool extras, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> small(-0.1, 0.1), unit(-1.0, 1.0),
        obs(-0.4, 0.4);
    for (int i = 0; i < kCameras; ++i) {
      double* c = camera(i);
      for (int k = 0; k < 3; ++k) c[k] = small(rng);
      for (int k = 3; k < 6; ++k) c[k] = 0.5 * unit(rng);
      if (N == 9) {
        c[6] = 1.0 + small(rng);
        c[7] = small(rng);
        c[8] = small(rng);
      }
    }
    for (double& x : points) x = unit(rng);
    int count = 0;
    for (int j = 0; j < kPoints; ++j) {
      std::vector<int> cams = {0, 1, 2, 3};
      std::shuffle(cams.begin(), cams.end(), rng);
      const int seen = 2 + j % 3;  // 2, 3 or 4 cameras
      for (int s = 0; s < seen; ++s) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<BaObservation<N>, 2, N, 3>(
                new BaObservation<N>(obs(rng), obs(rng))),
            count % 3 == 0 ? &loss : nullptr, camera(cams[s]), point(j));
        ++count;
      }
      if (extras && j % 4 == 1) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<StereoObservation<N>, 2, N, N, 3>(
                new StereoObservation<N>(obs(rng))),
            &loss, camera(cams[0]), camera(cams[1]), point(j));
        ++count;
      }
    }
    num_observations = count;
    if (extras) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CameraPrior<N>, N, N>(new CameraPrior<N>),
          nullptr, camera(1));
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CameraPair<N>, 3, N, N>(new CameraPair<N>),
          nullptr, camera(2), camera(1));
      // Stereo rows with the constant camera in either slot: one reduced
      // block in a three-block row.
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StereoObservation<N>, 2, N, N, 3>(
              new StereoObservation<N>(obs(rng))),
          nullptr, camera(3), camera(0), point(0));
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StereoObservation<N>, 2, N, N, 3>(
              new StereoObservation<N>(obs(rng))),
          nullptr, camera(1), camera(3), point(2));
      problem.SetParameterBlockConstant(camera(3));
    }
  }
  double* camera(int i) { return cameras.data() + N * i; }
  double* point(int j) { return points.data() + 3 * j; }

  std::shared_ptr<ceres::ParameterBlockOrdering> Ordering(bool points_first) {
    auto o = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int j = 0; j < kPoints; ++j) o->AddElementToGroup(point(j), points_first ? 0 : 1);
    for (int i = 0; i < kCameras; ++i) o->AddElementToGroup(camera(i), points_first ? 1 : 0);
    return o;
  }
};

// The mixed structure of the general path. Parameter blocks: points P_j
// (3), a quaternion Q (4, QuaternionManifold, tangent 3), S (5,
// SubsetManifold fixing coordinate 2, tangent 4), R (2), K (2, constant) and
// U (2, used by no residual block).
struct PointQuatR {  // 3 residuals: (P, Q, R)
  explicit PointQuatR(const double* o) : o{o[0], o[1], o[2]} {}
  template <typename T>
  bool operator()(const T* p, const T* q, const T* r, T* res) const {
    T y[3];
    ceres::QuaternionRotatePoint(q, p, y);
    res[0] = y[0] + r[0] - T(o[0]);
    res[1] = y[1] * (T(1.0) + T(0.5) * r[1]) - T(o[1]);
    res[2] = y[2] + r[0] * r[1] - T(o[2]);
    return true;
  }
  double o[3];
};
struct PointSK {  // 1 residual: (P, S, K)
  explicit PointSK(double o) : o(o) {}
  template <typename T>
  bool operator()(const T* p, const T* s, const T* k, T* res) const {
    res[0] = s[0] * p[0] + s[1] * p[1] + s[2] * p[2] + s[3] * sin(p[0]) + s[4] +
             k[0] * p[1] * p[2] + k[1] - T(o);
    return true;
  }
  double o;
};
struct PointPrior {  // 3 residuals: (P)
  explicit PointPrior(const double* t) : t{t[0], t[1], t[2]} {}
  template <typename T>
  bool operator()(const T* p, T* res) const {
    for (int k = 0; k < 3; ++k) res[k] = T(2.0) * (p[k] - T(t[k]));
    return true;
  }
  double t[3];
};
struct SQ {  // 1 residual: (S, Q)
  template <typename T>
  bool operator()(const T* s, const T* q, T* res) const {
    res[0] = s[0] * q[0] + s[1] * q[1] + s[2] * q[0] + s[3] * q[2] * q[3] + s[4] - T(0.2);
    return true;
  }
};
struct RSQ {  // 3 residuals: (R, S, Q)
  template <typename T>
  bool operator()(const T* r, const T* s, const T* q, T* res) const {
    res[0] = r[0] * s[0] + q[1] - T(0.1);
    res[1] = r[1] * s[1] + q[2] * s[3] + T(0.3);
    res[2] = r[0] + r[1] + q[3] * s[4];
    return true;
  }
};
struct RK {  // 3 residuals: (R, K)
  template <typename T>
  bool operator()(const T* r, const T* k, T* res) const {
    res[0] = r[0] * k[0] - T(0.4);
    res[1] = r[1] * k[1] + T(0.1);
    res[2] = r[0] + r[1] * r[1];
    return true;
  }
};
struct KOnly {  // 1 residual: (K) — no tangent columns at all
  template <typename T>
  bool operator()(const T* k, T* res) const {
    res[0] = k[0] - T(1.0);
    return true;
  }
};

struct Mixed {
  static constexpr int kPoints = 5;
  std::vector<double> points = std::vector<double>(3 * kPoints);
  double q[4], s[5], r[2] = {0.3, -0.2}, k[2] = {1.2, 0.7}, u[2] = {0.5, 0.5};
  ceres::HuberLoss loss{0.5};
  ceres::QuaternionManifold quaternion;
  ceres::SubsetManifold subset{5, {2}};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};

  explicit Mixed(unsigned seed = 3) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (double& x : points) x = unit(rng);
    double norm = 0.0;
    for (double& x : q) {
      x = unit(rng);
      norm += x * x;
    }
    for (double& x : q) x /= std::sqrt(norm);
    for (double& x : s) x = unit(rng);
    for (int j = 0; j < kPoints; ++j) {
      const double o[3] = {unit(rng), unit(rng), unit(rng)};
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointQuatR, 3, 3, 4, 2>(new PointQuatR(o)),
          j % 2 == 0 ? &loss : nullptr, point(j), q, r);
      if (j % 2 == 0) {
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<PointSK, 1, 3, 5, 2>(new PointSK(unit(rng))),
            nullptr, point(j), s, k);
      }
    }
    const double target[3] = {0.1, -0.3, 0.2};
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PointPrior, 3, 3>(new PointPrior(target)),
        &loss, point(0));
    // A prior at its target: r = 0 exactly, so the β term is dropped.
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PointPrior, 3, 3>(new PointPrior(point(1))),
        nullptr, point(1));
    // Blocks listed against their order of first use (Q, R, S): the reduced
    // matrix's upper triangle is reached through transposed pairs.
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SQ, 1, 5, 4>(new SQ),
                             nullptr, s, q);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RSQ, 3, 2, 5, 4>(new RSQ),
                             &loss, r, s, q);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RK, 3, 2, 2>(new RK),
                             nullptr, r, k);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KOnly, 1, 2>(new KOnly),
                             nullptr, k);
    problem.AddParameterBlock(u, 2);
    problem.SetManifold(q, &quaternion);
    problem.SetManifold(s, &subset);
    problem.SetParameterBlockConstant(k);
  }
  double* point(int j) { return points.data() + 3 * j; }

  std::shared_ptr<ceres::ParameterBlockOrdering> Ordering(std::vector<double*> first) {
    auto o = std::make_shared<ceres::ParameterBlockOrdering>();
    std::vector<double*> all = {q, s, r, k, u};
    for (int j = 0; j < kPoints; ++j) all.push_back(point(j));
    for (double* v : all) {
      const bool in_first = std::find(first.begin(), first.end(), v) != first.end();
      o->AddElementToGroup(v, in_first ? 0 : 1);
    }
    return o;
  }
};

// ---------------------------------------------------------------------------
// 1. Dense comparison.
// ---------------------------------------------------------------------------

struct Structure {
  std::string name;
  bool eliminate;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering;
  int expected_eliminated;  // −1: not checked
};

// Solves with every structure, thread count, damping and two random model
// sets (one solver object per structure and thread count, reused across the
// solves) and compares δ and max |g| with the dense reference. *worst_out
// receives the largest relative error of δ; it is left at its value if a
// check stops the comparison early.
// With iterative, the solvers use conjugate gradients, solved to round-off.
void CompareWithDense(ceres::Problem* problem, const std::vector<Structure>& structures,
                      const std::string& what, double* worst_out,
                      const NormalEquationsSolver::IterativeOptions* iterative = nullptr) {
  // CG's residual rule bounds the relative error by cond(S) · 1e-13.
  const double tolerance = iterative == nullptr ? 1e-9 : 1e-6;
  const double kDamping[][2] = {{1e-3, 0.0}, {1.0, 0.0}, {1e-3, 1e-2}, {1.0, 1e-2}};
  double worst = 0.0;
  for (int threads : {1, 2}) {
    ProblemData data(*problem, threads);
    std::string error;
    ASSERT_TRUE(data.Linearize(&error)) << error;
    const int num_blocks = static_cast<int>(data.residual_blocks().size());
    std::mt19937 rng(17);
    std::vector<std::vector<BlockModel>> model_sets = {RandomModels(num_blocks, &rng),
                                                       RandomModels(num_blocks, &rng)};
    std::vector<DenseSystem> systems;
    for (const auto& models : model_sets) systems.push_back(AssembleDense(problem, data, models));
    for (const Structure& st : structures) {
      SCOPED_TRACE(what + ", " + st.name + ", threads " + std::to_string(threads));
      NormalEquationsSolver solver(data, st.eliminate, st.ordering.get(), iterative);
      ASSERT_TRUE(solver.ok()) << solver.error();
      EXPECT_EQ(solver.iterative(), iterative != nullptr);
      if (st.expected_eliminated >= 0) {
        EXPECT_EQ(solver.num_eliminated_blocks(), st.expected_eliminated);
      }
      if (!st.eliminate) {
        EXPECT_EQ(solver.num_eliminated_blocks(), 0);
        EXPECT_EQ(solver.reduced_size(), data.tangent_size());
      }
      for (size_t m = 0; m < model_sets.size(); ++m) {
        for (const auto& damping : kDamping) {
          const double lambda = damping[0], floor = damping[1];
          SCOPED_TRACE("models " + std::to_string(m) + ", lambda " +
                       std::to_string(lambda) + ", floor " + std::to_string(floor));
          const Eigen::VectorXd expected = DenseStep(systems[m], lambda, floor);
          const NativeStep got = SolveNative(&solver, data, model_sets[m], lambda, floor);
          ASSERT_TRUE(got.ok) << got.message;
          ASSERT_TRUE(got.delta.allFinite());
          const double error_norm = (got.delta - expected).norm() / expected.norm();
          worst = std::max(worst, error_norm);
          EXPECT_LT(error_norm, tolerance) << "|delta| " << expected.norm();
          if (iterative != nullptr) {
            EXPECT_GE(solver.last_linear_solver_iterations(), 1);
            EXPECT_LE(solver.last_linear_solver_iterations(),
                      iterative->max_num_iterations);
          } else {
            EXPECT_EQ(solver.last_linear_solver_iterations(), 1);
          }
          const double g_max = systems[m].g.cwiseAbs().maxCoeff();
          EXPECT_NEAR(got.gradient_max_norm, g_max, 1e-12 * g_max);
        }
      }
      // Solve() again with the first setting: nothing of the previous solves
      // may leak into the next, and with two threads the bits must repeat.
      const NativeStep a = SolveNative(&solver, data, model_sets[0], 1e-3, 0.0);
      const NativeStep b = SolveNative(&solver, data, model_sets[0], 1e-3, 0.0);
      ASSERT_TRUE(a.ok && b.ok);
      EXPECT_EQ(0, std::memcmp(a.delta.data(), b.delta.data(),
                               sizeof(double) * a.delta.size()));
      EXPECT_LT((a.delta - DenseStep(systems[0], 1e-3, 0.0)).norm(),
                tolerance * a.delta.norm());
    }
  }
  std::printf("[ %s ] worst relative |delta - dense| = %.3g\n", what.c_str(), worst);
  *worst_out = worst;
}

template <int N>
void CompareBaLike(bool extras, double* worst,
                   const NormalEquationsSolver::IterativeOptions* iterative = nullptr) {
  BaLike<N> ba(extras);
  std::vector<Structure> structures = {
      {"no elimination", false, nullptr, 0},
      {"automatic", true, nullptr, BaLike<N>::kPoints},
      {"ordering {points}, {cameras}", true, ba.Ordering(true), BaLike<N>::kPoints},
  };
  if (!extras) {
    // Cameras are independent too (no row touches two): eliminating them
    // (size N, not 3) leaves the compiled kernels for the general path.
    structures.push_back(
        {"ordering {cameras}, {points}", true, ba.Ordering(false), BaLike<N>::kCameras});
  }
  CompareWithDense(&ba.problem, structures,
                   "BA-like N=" + std::to_string(N) + (extras ? " with extras" : "") +
                       (iterative != nullptr ? " (conjugate gradients)" : ""),
                   worst, iterative);
}

TEST(NormalEquationsSolver, MatchesDenseSolveOnBundleAdjustmentWithSixDimCameras) {
  double worst = 1.0;
  CompareBaLike<6>(false, &worst);
  EXPECT_LT(worst, 1e-9);
}
TEST(NormalEquationsSolver, MatchesDenseSolveOnBundleAdjustmentWithNineDimCameras) {
  double worst = 1.0;
  CompareBaLike<9>(false, &worst);
  EXPECT_LT(worst, 1e-9);
}
TEST(NormalEquationsSolver, MatchesDenseSolveOnBundleAdjustmentWithExtraRowsSixDim) {
  double worst = 1.0;
  CompareBaLike<6>(true, &worst);
  EXPECT_LT(worst, 1e-9);
}
TEST(NormalEquationsSolver, MatchesDenseSolveOnBundleAdjustmentWithExtraRowsNineDim) {
  double worst = 1.0;
  CompareBaLike<9>(true, &worst);
  EXPECT_LT(worst, 1e-9);
}

TEST(NormalEquationsSolver, MatchesDenseSolveOnMixedStructureWithManifolds) {
  Mixed mx;
  std::vector<double*> points;
  for (int j = 0; j < Mixed::kPoints; ++j) points.push_back(mx.point(j));
  const std::vector<Structure> structures = {
      {"no elimination", false, nullptr, 0},
      // U (no residual) and the five points.
      {"automatic", true, nullptr, Mixed::kPoints + 1},
      {"ordering {points}", true, mx.Ordering(points), Mixed::kPoints},
      // A manifold block eliminated (ambient 4, tangent 3), coupled to
      // everything else.
      {"ordering {Q}", true, mx.Ordering({mx.q}), 1},
      {"ordering {S, U}", true, mx.Ordering({mx.s, mx.u}), 2},
      // A constant block in the first group is ignored.
      {"ordering {points, K}", true,
       mx.Ordering([&] {
         std::vector<double*> v = points;
         v.push_back(mx.k);
         return v;
       }()),
       Mixed::kPoints},
  };
  double worst = 1.0;
  CompareWithDense(&mx.problem, structures, "mixed", &worst);
  EXPECT_LT(worst, 1e-9);
}

// Conjugate gradients solved to round-off (the residual rule; no cap that
// could stop them first) give the direct step, with each preconditioner.
NormalEquationsSolver::IterativeOptions ToRoundOff(ceres::PreconditionerType preconditioner) {
  NormalEquationsSolver::IterativeOptions o;
  o.preconditioner = preconditioner;
  o.eta = 0.0;  // the quadratic-model rule never stops them
  o.r_tolerance = 1e-13;
  o.max_num_iterations = 5000;
  o.min_blocks_per_product_thread = 1;  // two threads really share the products
  return o;
}

class IterativeSteps : public ::testing::TestWithParam<ceres::PreconditionerType> {};

TEST_P(IterativeSteps, MatchDenseSolveOnBundleAdjustment) {
  const auto iterative = ToRoundOff(GetParam());
  double worst = 1.0;
  CompareBaLike<6>(false, &worst, &iterative);
  EXPECT_LT(worst, 1e-6);
  worst = 1.0;
  CompareBaLike<9>(true, &worst, &iterative);
  EXPECT_LT(worst, 1e-6);
}

TEST_P(IterativeSteps, MatchDenseSolveOnMixedStructureWithManifolds) {
  const auto iterative = ToRoundOff(GetParam());
  Mixed mx;
  std::vector<double*> points;
  for (int j = 0; j < Mixed::kPoints; ++j) points.push_back(mx.point(j));
  const std::vector<Structure> structures = {
      {"no elimination (CGNR)", false, nullptr, 0},
      {"automatic", true, nullptr, Mixed::kPoints + 1},
      {"ordering {Q}", true, mx.Ordering({mx.q}), 1},
  };
  double worst = 1.0;
  CompareWithDense(&mx.problem, structures, "mixed (conjugate gradients)", &worst, &iterative);
  EXPECT_LT(worst, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Preconditioners, IterativeSteps,
                         ::testing::Values(ceres::IDENTITY, ceres::JACOBI,
                                           ceres::SCHUR_JACOBI),
                         [](const auto& info) {
                           return std::string(
                               ceres::PreconditionerTypeToString(info.param));
                         });

// The products' fast path for bundle adjustment's shape computes the
// general path's arithmetic in the same order: with Ceres' inexact
// termination (eta = 0.1, where a different bit would change the iteration
// count) both give the same step, bit for bit, with 1 and 2 threads and a
// constant camera (rows without a reduced block).
// One solve of both paths: whether each took the path asked for, their CG
// counts and whether the steps are the same bits.
struct ProductRowsCase {
  std::string what;
  bool solved = false, fast_path = false, general_path = true;
  int fast_iterations = -1, general_iterations = -2;
  bool same_bits = false;
  double difference = -1.0;
};

template <int N>
std::vector<ProductRowsCase> CompareProductRowsWithTheGeneralPath() {
  std::vector<ProductRowsCase> cases;
  BaLike<N> ba(false);
  ba.problem.SetParameterBlockConstant(ba.camera(0));
  for (int threads : {1, 2}) {
    ProblemData data(ba.problem, threads);
    std::string error;
    if (!data.Linearize(&error)) return cases;
    std::mt19937 rng(5);
    const std::vector<BlockModel> models =
        RandomModels(static_cast<int>(data.residual_blocks().size()), &rng);
    NormalEquationsSolver::IterativeOptions fast;
    fast.min_blocks_per_product_thread = 1;
    NormalEquationsSolver::IterativeOptions general = fast;
    general.product_rows = false;
    NormalEquationsSolver a(data, true, nullptr, &fast);
    NormalEquationsSolver b(data, true, nullptr, &general);
    for (double lambda : {1e-6, 1e-3, 1.0}) {
      ProductRowsCase c;
      c.what = "N " + std::to_string(N) + ", threads " + std::to_string(threads) +
               ", lambda " + std::to_string(lambda);
      c.fast_path = a.ok() && a.uses_product_rows();
      c.general_path = b.ok() && !b.uses_product_rows();
      const NativeStep x = SolveNative(&a, data, models, lambda, 0.0);
      const NativeStep y = SolveNative(&b, data, models, lambda, 0.0);
      c.solved = x.ok && y.ok;
      c.fast_iterations = a.last_linear_solver_iterations();
      c.general_iterations = b.last_linear_solver_iterations();
      c.same_bits = c.solved && std::memcmp(x.delta.data(), y.delta.data(),
                                            sizeof(double) * x.delta.size()) == 0;
      c.difference = (x.delta - y.delta).norm();
      cases.push_back(c);
    }
  }
  return cases;
}

TEST(NormalEquationsSolver, ProductRowsGiveTheGeneralPathsBits) {
  std::vector<ProductRowsCase> cases = CompareProductRowsWithTheGeneralPath<6>();
  const std::vector<ProductRowsCase> nine = CompareProductRowsWithTheGeneralPath<9>();
  cases.insert(cases.end(), nine.begin(), nine.end());
  ASSERT_EQ(cases.size(), 12u);  // 2 camera sizes × 2 thread counts × 3 λ
  for (const ProductRowsCase& c : cases) {
    SCOPED_TRACE(c.what);
    EXPECT_TRUE(c.fast_path);
    EXPECT_TRUE(c.general_path);
    ASSERT_TRUE(c.solved);
    EXPECT_EQ(c.fast_iterations, c.general_iterations);
    EXPECT_TRUE(c.same_bits) << "|fast − general| = " << c.difference;
  }
}

// Curve fitting's shape: scalar rows (one residual on one reduced,
// manifold-free block; the ScalarRow fast path) beside rows the general
// path keeps (two free blocks, a manifold block, two residuals), and scalar
// rows whose other block is constant (still scalar rows).
struct Quadratic {  // 1 residual: (X)
  explicit Quadratic(double t, double o) : t(t), o(o) {}
  template <typename T>
  bool operator()(const T* x, T* res) const {
    res[0] = x[0] + x[1] * t + x[2] * t * t - T(o);
    return true;
  }
  double t, o;
};
struct QuadraticWith {  // 1 residual: (X, Y), Y constant or not
  explicit QuadraticWith(double t) : t(t) {}
  template <typename T>
  bool operator()(const T* x, const T* y, T* res) const {
    res[0] = x[0] * y[0] + x[2] * t * y[1] - T(0.3);
    return true;
  }
  double t;
};
struct QuatOnly {  // 1 residual: (Q), Q on a manifold
  template <typename T>
  bool operator()(const T* q, T* res) const {
    res[0] = q[0] * q[1] + q[2] - T(0.1) * q[3];
    return true;
  }
};
struct YPrior {  // 2 residuals: (Y)
  template <typename T>
  bool operator()(const T* y, T* res) const {
    res[0] = y[0] - T(0.5);
    res[1] = y[0] * y[1] + T(0.2);
    return true;
  }
};

struct CurveFit {
  static constexpr int kScalar = 20, kWithConstant = 5;
  double x[3] = {0.4, -1.1, 0.7}, y[2] = {1.3, -0.4}, c[2] = {0.9, 0.2};
  double q[4] = {0.5, 0.5, -0.5, 0.5};
  ceres::CauchyLoss loss{1.0};
  ceres::QuaternionManifold quaternion;
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  CurveFit() {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (int i = 0; i < kScalar; ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Quadratic, 1, 3>(
                                   new Quadratic(unit(rng), unit(rng))),
                               i % 3 == 0 ? &loss : nullptr, x);
      if (i % 4 == 0) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<QuadraticWith, 1, 3, 2>(
                                     new QuadraticWith(unit(rng))),
                                 nullptr, x, y);
      }
    }
    for (int i = 0; i < kWithConstant; ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<QuadraticWith, 1, 3, 2>(
                                   new QuadraticWith(unit(rng))),
                               &loss, x, c);
    }
    for (int i = 0; i < 3; ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<QuatOnly, 1, 4>(new QuatOnly),
                               nullptr, q);
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<YPrior, 2, 2>(new YPrior),
                             nullptr, y);
    problem.SetManifold(q, &quaternion);
    problem.SetParameterBlockConstant(c);
  }
};

TEST(NormalEquationsSolver, MatchesDenseSolveOnScalarRows) {
  CurveFit fit;
  double worst = 1.0;
  CompareWithDense(&fit.problem, {{"no elimination", false, nullptr, 0}}, "curve fit", &worst);
  EXPECT_LT(worst, 1e-9);
}

// The scalar rows' fast path against the general path on the same
// problem: the same step, bit for bit (both accumulate in the same order),
// with 1 and 2 threads, at three dampings, with and without the relative
// floor.
TEST(NormalEquationsSolver, ScalarRowsGiveTheGeneralPathsBits) {
  CurveFit fit;
  int compared = 0;
  for (int threads : {1, 2}) {
    ProblemData data(fit.problem, threads);
    std::string error;
    ASSERT_TRUE(data.Linearize(&error)) << error;
    std::mt19937 rng(5);
    const std::vector<BlockModel> models =
        RandomModels(static_cast<int>(data.residual_blocks().size()), &rng);
    NormalEquationsSolver fast(data, false, nullptr);
    NormalEquationsSolver general(data, false, nullptr);
    ASSERT_TRUE(fast.ok() && general.ok());
    general.set_scalar_rows(false);
    EXPECT_EQ(fast.num_scalar_rows(), CurveFit::kScalar + CurveFit::kWithConstant);
    for (double lambda : {1e-6, 1e-3, 1.0}) {
      for (double floor : {0.0, 1e-2}) {
        SCOPED_TRACE("threads " + std::to_string(threads) + ", lambda " +
                     std::to_string(lambda) + ", floor " + std::to_string(floor));
        const NativeStep a = SolveNative(&fast, data, models, lambda, floor);
        const NativeStep b = SolveNative(&general, data, models, lambda, floor);
        ASSERT_TRUE(a.ok && b.ok) << a.message << b.message;
        EXPECT_EQ(0, std::memcmp(a.delta.data(), b.delta.data(),
                                 sizeof(double) * a.delta.size()))
            << "|fast − general| = " << (a.delta - b.delta).norm();
        EXPECT_EQ(a.gradient_max_norm, b.gradient_max_norm);
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 12);
}

// SUBSET (CGNR): M = Σ_{i∈S} Ã_iᵀ Ã_i + D, factored once per step. Solved
// to round-off, the step is the direct one whatever the subset: none (M is
// the damping), every other block, every block.
NormalEquationsSolver::IterativeOptions SubsetToRoundOff(std::vector<int> rows) {
  NormalEquationsSolver::IterativeOptions o = ToRoundOff(ceres::SUBSET);
  o.subset_rows = std::move(rows);
  return o;
}

std::vector<int> EveryKthBlock(ceres::Problem* problem, int k) {
  std::vector<int> rows;
  for (int i = 0; i < problem->NumResidualBlocks(); i += k) rows.push_back(i);
  return rows;
}

TEST(NormalEquationsSolver, SubsetPreconditionedStepsMatchDenseSolve) {
  for (int every : {0, 2, 1}) {
    SCOPED_TRACE("subset: every " + std::to_string(every) + "th block (0: none)");
    Mixed mx;
    const auto iterative =
        SubsetToRoundOff(every == 0 ? std::vector<int>{} : EveryKthBlock(&mx.problem, every));
    double worst = 1.0;
    CompareWithDense(&mx.problem, {{"no elimination (CGNR)", false, nullptr, 0}},
                     "mixed, SUBSET", &worst, &iterative);
    EXPECT_LT(worst, 1e-6);
    BaLike<6> ba(false);
    const auto ba_iterative =
        SubsetToRoundOff(every == 0 ? std::vector<int>{} : EveryKthBlock(&ba.problem, every));
    worst = 1.0;
    CompareWithDense(&ba.problem, {{"no elimination (CGNR)", false, nullptr, 0}},
                     "bundle adjustment, SUBSET", &worst, &ba_iterative);
    EXPECT_LT(worst, 1e-6);
  }
}

// With every block in the subset M is the damped normal matrix itself:
// conjugate gradients end after one iteration, on the direct step.
TEST(NormalEquationsSolver, SubsetOfEveryBlockSolvesInOneIteration) {
  Mixed mx;
  ProblemData data(mx.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  std::mt19937 rng(29);
  const auto models = RandomModels(static_cast<int>(data.residual_blocks().size()), &rng);
  const DenseSystem sys = AssembleDense(&mx.problem, data, models);
  NormalEquationsSolver::IterativeOptions o = SubsetToRoundOff(EveryKthBlock(&mx.problem, 1));
  o.r_tolerance = 1e-9;
  NormalEquationsSolver solver(data, false, nullptr, &o);
  ASSERT_TRUE(solver.ok()) << solver.error();
  const NativeStep step = SolveNative(&solver, data, models, 1e-3, 1e-2);
  ASSERT_TRUE(step.ok) << step.message;
  EXPECT_EQ(solver.last_linear_solver_iterations(), 1);
  const Eigen::VectorXd expected = DenseStep(sys, 1e-3, 1e-2);
  EXPECT_LT((step.delta - expected).norm(), 1e-9 * expected.norm());
}

// The curve fit of MatchesDenseSolveOnScalarRows with conjugate gradients (the stored rows of the products come
// from the scalar rows' fast path here), with JACOBI and with SUBSET on
// every other block.
TEST(NormalEquationsSolver, IterativeStepsMatchDenseSolveOnScalarRows) {
  for (ceres::PreconditionerType p : {ceres::JACOBI, ceres::SUBSET}) {
    SCOPED_TRACE(ceres::PreconditionerTypeToString(p));
    CurveFit fit;
    const auto iterative =
        p == ceres::SUBSET ? SubsetToRoundOff(EveryKthBlock(&fit.problem, 2)) : ToRoundOff(p);
    double worst = 1.0;
    CompareWithDense(&fit.problem, {{"no elimination (CGNR)", false, nullptr, 0}},
                     "curve fit, conjugate gradients", &worst, &iterative);
    EXPECT_LT(worst, 1e-6);
  }
}

// A chain of 2-d points tied by "odometry" (x_{k+1} − x_k) and a few long
// "loop closures": preconditioned by the chain, conjugate gradients need
// about one iteration per loop closure; by the block diagonal (JACOBI),
// about as many as the chain is long. (What the SUBSET preconditioner is
// for: docs/POSE_GRAPH.md, "Linear solver for large graphs".)
struct DifferenceResidual {
  DifferenceResidual(double dx, double dy) : dx(dx), dy(dy) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0] - dx;
    r[1] = b[1] - a[1] - dy;
    return true;
  }
  double dx, dy;
};

// The chain problem: odometry rows first (their ids in odometry), then 8
// loop closures (ids in loop_closures, with a loss when asked for).
struct Chain {
  static constexpr int kPoints = 300;
  std::vector<double> xy = std::vector<double>(2 * kPoints, 0.0);
  ceres::CauchyLoss loss{1.0};
  ceres::Problem problem{[] {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }()};
  std::vector<int> odometry_rows;
  std::vector<ceres::ResidualBlockId> odometry, loop_closures;
  explicit Chain(bool robust_loop_closures) {
    std::mt19937 rng(31);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (int k = 0; k + 1 < kPoints; ++k) {
      odometry_rows.push_back(problem.NumResidualBlocks());
      odometry.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<DifferenceResidual, 2, 2, 2>(
              new DifferenceResidual(1.0 + noise(rng), noise(rng))),
          nullptr, &xy[2 * k], &xy[2 * k + 2]));
    }
    for (int k = 0; k + 100 < kPoints; k += 25) {
      loop_closures.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<DifferenceResidual, 2, 2, 2>(
              new DifferenceResidual(100.0 + noise(rng), noise(rng))),
          robust_loop_closures ? &loss : nullptr, &xy[2 * k], &xy[2 * k + 200]));
    }
    problem.SetParameterBlockConstant(&xy[0]);
  }
};

TEST(NormalEquationsSolver, SubsetOnAChainNeedsFewerIterationsThanJacobi) {
  Chain chain(false);
  ProblemData data(chain.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  std::vector<BlockModel> models(data.residual_blocks().size());  // α = ε = 1, β = 0
  const DenseSystem sys = AssembleDense(&chain.problem, data, models);
  const Eigen::VectorXd expected = DenseStep(sys, 1e-6, 0.0);
  int iterations[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    NormalEquationsSolver::IterativeOptions o =
        k == 0 ? ToRoundOff(ceres::JACOBI) : SubsetToRoundOff(chain.odometry_rows);
    o.r_tolerance = 1e-10;
    NormalEquationsSolver solver(data, false, nullptr, &o);
    ASSERT_TRUE(solver.ok()) << solver.error();
    const NativeStep step = SolveNative(&solver, data, models, 1e-6, 0.0);
    ASSERT_TRUE(step.ok) << step.message;
    EXPECT_LT((step.delta - expected).norm(), 1e-6 * expected.norm()) << k;
    iterations[k] = solver.last_linear_solver_iterations();
  }
  // 8 loop closures: SUBSET's M⁻¹S is the identity plus a rank-16 term.
  EXPECT_LE(iterations[1], 17 + 1);
  EXPECT_GT(iterations[0], 4 * iterations[1]);
}

// The same chain through ceres_asker::Solve, the odometry named by its
// ResidualBlockIds in residual_blocks_for_subset_preconditioner: the ids
// must reach the native solver as the right rows (a wrong mapping names
// other rows and the iterations grow), and ASKER's run must end where the
// direct solver's ends.
TEST(NativeStepLinearSolver, TheSubsetPreconditionerTakesTheUsersOdometry) {
  auto run = [](ceres::LinearSolverType type, ceres::PreconditionerType p,
                std::vector<double>* xy) {
    Chain chain(true);
    Options options;
    options.max_num_iterations = 30;
    options.solver_options.linear_solver_type = type;
    options.solver_options.preconditioner_type = p;
    options.solver_options.eta = 1e-10;
    options.solver_options.max_linear_solver_iterations = 5000;
    if (p == ceres::SUBSET) {
      options.solver_options.residual_blocks_for_subset_preconditioner.insert(
          chain.odometry.begin(), chain.odometry.end());
    }
    Summary summary;
    Solve(options, &chain.problem, &summary);
    *xy = chain.xy;
    return summary;
  };
  std::vector<double> direct_xy, subset_xy, jacobi_xy;
  const Summary direct = run(ceres::SPARSE_NORMAL_CHOLESKY, ceres::JACOBI, &direct_xy);
  const Summary subset = run(ceres::CGNR, ceres::SUBSET, &subset_xy);
  const Summary jacobi = run(ceres::CGNR, ceres::JACOBI, &jacobi_xy);
  for (const Summary* s : {&direct, &subset, &jacobi}) {
    ASSERT_NE(s->termination_type, ceres::FAILURE) << s->message;
    EXPECT_EQ(s->step_linear_solver_used, StepLinearSolver::kNative);
  }
  ASSERT_GT(subset.num_linear_solves, 0);
  EXPECT_LE(subset.num_linear_solver_iterations, 19 * subset.num_linear_solves);
  EXPECT_GT(jacobi.num_linear_solver_iterations, 4 * subset.num_linear_solver_iterations);
  EXPECT_NEAR(subset.final_cost, direct.final_cost, 1e-8 * direct.final_cost);
  double difference = 0.0;
  for (size_t k = 0; k < direct_xy.size(); ++k) {
    difference = std::max(difference, std::abs(subset_xy[k] - direct_xy[k]));
  }
  EXPECT_LT(difference, 1e-6);
}

// SUBSET is CGNR's: with eliminated blocks (ITERATIVE_SCHUR) the solver
// says so instead of preconditioning a system it was not built for.
TEST(NormalEquationsSolver, SubsetWithEliminatedBlocksIsRefused) {
  BaLike<6> ba(false);
  ProblemData data(ba.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  const auto o = SubsetToRoundOff(EveryKthBlock(&ba.problem, 2));
  NormalEquationsSolver solver(data, true, nullptr, &o);
  EXPECT_FALSE(solver.ok());
  EXPECT_NE(solver.error().find("SUBSET"), std::string::npos) << solver.error();
}

// The preconditioner matters: with SCHUR_JACOBI on bundle adjustment the
// same accuracy takes fewer iterations than without one.
TEST(NormalEquationsSolver, SchurJacobiNeedsFewerIterationsThanIdentity) {
  BaLike<9> ba(false);
  ProblemData data(ba.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  std::mt19937 rng(3);
  const auto models = RandomModels(static_cast<int>(data.residual_blocks().size()), &rng);
  int iterations[2] = {0, 0};
  int k = 0;
  for (ceres::PreconditionerType p : {ceres::IDENTITY, ceres::SCHUR_JACOBI}) {
    const auto options = ToRoundOff(p);
    NormalEquationsSolver solver(data, true, nullptr, &options);
    const NativeStep step = SolveNative(&solver, data, models, 1e-6, 0.0);
    ASSERT_TRUE(step.ok) << step.message;
    iterations[k++] = solver.last_linear_solver_iterations();
  }
  EXPECT_LT(iterations[1], iterations[0]);
}

// One conjugate-gradient iteration from x₀ = 0 gives x₁ = (rᵀz / zᵀS z) z
// with z = M⁻¹ b: so the reduced part of a one-iteration step checks the
// implicit product S against the explicit reduced matrix (built densely
// here from the dense system: S = H_FF + D_F − H_FE (H_EE + D_E)⁻¹ H_EF),
// the reduced right-hand side, and each preconditioner M against its
// definition (IDENTITY: I; JACOBI: the block diagonal of H_FF + D_F;
// SCHUR_JACOBI: the block diagonal of S).
TEST(NormalEquationsSolver, OneConjugateGradientIterationMatchesTheExplicitReducedSystem) {
  BaLike<9> ba(true);
  ProblemData data(ba.problem, 2);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  std::mt19937 rng(23);
  const auto models = RandomModels(static_cast<int>(data.residual_blocks().size()), &rng);
  const DenseSystem sys = AssembleDense(&ba.problem, data, models);
  const double lambda = 1e-2, floor = 1e-3;
  const int n = data.tangent_size();
  // Which tangent coordinates are eliminated (the points) and the reduced
  // blocks (cameras, in tangent order).
  std::vector<char> eliminated(n, 0);
  std::vector<std::pair<int, int>> reduced_blocks;  // (offset, size)
  for (const ParameterBlock& p : data.parameters()) {
    if (p.constant) continue;
    bool is_point = false;
    for (int j = 0; j < BaLike<9>::kPoints; ++j) is_point |= p.values == ba.point(j);
    if (is_point) {
      for (int k = 0; k < p.tangent_size; ++k) eliminated[p.tangent_offset + k] = 1;
    } else {
      reduced_blocks.emplace_back(p.tangent_offset, p.tangent_size);
    }
  }
  std::sort(reduced_blocks.begin(), reduced_blocks.end());
  std::vector<int> e_idx, f_idx;
  for (int k = 0; k < n; ++k) (eliminated[k] ? e_idx : f_idx).push_back(k);
  Eigen::MatrixXd K = sys.H;
  for (int k = 0; k < n; ++k) K(k, k) += std::max(lambda, floor * sys.H(k, k));
  auto sub = [&](const std::vector<int>& rows, const std::vector<int>& cols) {
    Eigen::MatrixXd m(rows.size(), cols.size());
    for (size_t r = 0; r < rows.size(); ++r) {
      for (size_t c = 0; c < cols.size(); ++c) m(r, c) = K(rows[r], cols[c]);
    }
    return m;
  };
  const Eigen::MatrixXd kee = sub(e_idx, e_idx), kef = sub(e_idx, f_idx), kff = sub(f_idx, f_idx);
  Eigen::VectorXd ge(e_idx.size()), gf(f_idx.size());
  for (size_t r = 0; r < e_idx.size(); ++r) ge[r] = sys.g[e_idx[r]];
  for (size_t r = 0; r < f_idx.size(); ++r) gf[r] = sys.g[f_idx[r]];
  const Eigen::MatrixXd kee_inv = kee.inverse();
  const Eigen::MatrixXd S = kff - kef.transpose() * kee_inv * kef;
  const Eigen::VectorXd b = -(gf - kef.transpose() * kee_inv * ge);
  // Block diagonals (in f_idx order, which is the reduced blocks' order).
  auto block_diagonal_inverse = [&](const Eigen::MatrixXd& m) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m.rows(), m.cols());
    int at = 0;
    for (const auto& [offset, size] : reduced_blocks) {
      out.block(at, at, size, size) = m.block(at, at, size, size).inverse();
      at += size;
    }
    return out;
  };
  for (ceres::PreconditionerType p : {ceres::IDENTITY, ceres::JACOBI, ceres::SCHUR_JACOBI}) {
    SCOPED_TRACE(ceres::PreconditionerTypeToString(p));
    const Eigen::MatrixXd minv =
        p == ceres::IDENTITY ? Eigen::MatrixXd::Identity(S.rows(), S.cols())
        : p == ceres::JACOBI ? block_diagonal_inverse(kff)
                             : block_diagonal_inverse(S);
    const Eigen::VectorXd z = minv * b;
    const Eigen::VectorXd expected = (b.dot(z) / z.dot(S * z)) * z;
    NormalEquationsSolver::IterativeOptions o;
    o.preconditioner = p;
    o.eta = 0.0;
    o.min_num_iterations = 1;
    o.max_num_iterations = 1;
    o.min_blocks_per_product_thread = 1;
    NormalEquationsSolver solver(data, true, ba.Ordering(true).get(), &o);
    ASSERT_TRUE(solver.ok()) << solver.error();
    const NativeStep step = SolveNative(&solver, data, models, lambda, floor);
    ASSERT_TRUE(step.ok) << step.message;
    EXPECT_EQ(solver.last_linear_solver_iterations(), 1);
    Eigen::VectorXd got(f_idx.size());
    for (size_t r = 0; r < f_idx.size(); ++r) got[r] = step.delta[f_idx[r]];
    EXPECT_LT((got - expected).norm(), 1e-10 * expected.norm())
        << "got " << got.transpose().head(6) << "\nexpected " << expected.transpose().head(6);
    // And the eliminated part is the back-substitution of that reduced step.
    Eigen::VectorXd de(e_idx.size());
    for (size_t r = 0; r < e_idx.size(); ++r) de[r] = step.delta[e_idx[r]];
    const Eigen::VectorXd expected_e = -kee_inv * (ge + kef * got);
    EXPECT_LT((de - expected_e).norm(), 1e-10 * expected_e.norm());
  }
}

// The reference's Jacobian really is ProblemData's (J P) in its column
// layout: a guard on the test itself.
TEST(NormalEquationsSolver, DenseReferenceUsesTheProblemDataLayout) {
  Mixed mx;
  ProblemData data(mx.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  const int num_blocks = static_cast<int>(data.residual_blocks().size());
  std::vector<BlockModel> unit(num_blocks);  // α = ε = 1, β = 0
  const DenseSystem sys = AssembleDense(&mx.problem, data, unit);
  // g = Σ (J P)ᵀ r, which ProblemData computes from its own buffers.
  std::vector<double> gradient(data.tangent_size(), 0.0);
  data.AccumulateGradient(std::vector<double>(num_blocks, 1.0), gradient.data());
  for (int k = 0; k < data.tangent_size(); ++k) {
    EXPECT_NEAR(sys.g[k], gradient[k], 1e-12 * (1.0 + std::abs(gradient[k]))) << k;
  }
  EXPECT_EQ(data.tangent_size(), 5 * 3 + 3 + 4 + 2 + 2);
}

// The models come from a BlockModeler when one is given.
class TestModeler : public BlockModeler {
 public:
  BlockModel Model(int block, double squared_norm) const override {
    BlockModel m;
    m.alpha = 0.3 + 0.1 * (block % 7);
    m.beta = squared_norm / (1.0 + squared_norm);
    m.epsilon = 1.0 / (1.0 + 0.5 * squared_norm);
    return m;
  }
};

TEST(NormalEquationsSolver, ComputesTheModelsWithAModeler) {
  for (int threads : {1, 2}) {
    BaLike<6> ba(true, 5);
    ProblemData data(ba.problem, threads);
    std::string error;
    ASSERT_TRUE(data.Linearize(&error)) << error;
    const int num_blocks = static_cast<int>(data.residual_blocks().size());
    TestModeler modeler;
    std::vector<BlockModel> expected_models(num_blocks);
    for (int i = 0; i < num_blocks; ++i) {
      expected_models[i] = modeler.Model(i, data.squared_norm(i));
    }
    NormalEquationsSolver solver(data, true, nullptr);
    ASSERT_TRUE(solver.ok()) << solver.error();
    std::vector<BlockModel> models(num_blocks);  // overwritten by Solve
    Eigen::VectorXd delta(data.tangent_size());
    double g_max = 0.0;
    std::string message;
    ASSERT_TRUE(solver.Solve(&modeler, &models, 0.01, 1e-3, delta.data(), &g_max, &message))
        << message;
    for (int i = 0; i < num_blocks; ++i) {
      EXPECT_EQ(models[i].alpha, expected_models[i].alpha);
      EXPECT_EQ(models[i].beta, expected_models[i].beta);
      EXPECT_EQ(models[i].epsilon, expected_models[i].epsilon);
    }
    const DenseSystem sys = AssembleDense(&ba.problem, data, expected_models);
    const Eigen::VectorXd expected = DenseStep(sys, 0.01, 1e-3);
    EXPECT_LT((delta - expected).norm(), 1e-9 * expected.norm());
    EXPECT_NEAR(g_max, sys.g.cwiseAbs().maxCoeff(), 1e-12 * g_max);
  }
}

// ScaleDampingByColumnNorms: coordinate k is damped by max(λ·d_k, floor·H_kk)
// with d_k the largest H_kk of this and the earlier solves, on the reduced
// and the eliminated coordinates alike.
TEST(NormalEquationsSolver, ScalesTheDampingByTheLargestColumnNormsSoFar) {
  const double lambda = 0.3, floor = 1e-8;
  auto dense_step = [&](const DenseSystem& sys, const Eigen::VectorXd& d) {
    Eigen::MatrixXd K = sys.H;
    for (int k = 0; k < K.rows(); ++k) {
      K(k, k) += std::max(lambda * d[k], floor * sys.H(k, k));
    }
    return Eigen::VectorXd(-K.ldlt().solve(sys.g));
  };
  for (bool eliminate : {false, true}) {
    SCOPED_TRACE(eliminate ? "points eliminated" : "no elimination");
    BaLike<6> ba(true, 5);
    ProblemData data(ba.problem, 1);
    std::string error;
    ASSERT_TRUE(data.Linearize(&error)) << error;
    const int num_blocks = static_cast<int>(data.residual_blocks().size());
    NormalEquationsSolver solver(data, eliminate, nullptr);
    ASSERT_TRUE(solver.ok()) << solver.error();
    solver.ScaleDampingByColumnNorms();
    std::mt19937 rng(11);
    const std::vector<BlockModel> first = RandomModels(num_blocks, &rng);
    const std::vector<BlockModel> second = RandomModels(num_blocks, &rng);
    const DenseSystem a = AssembleDense(&ba.problem, data, first);
    const DenseSystem b = AssembleDense(&ba.problem, data, second);
    const Eigen::VectorXd da = a.H.diagonal();
    const Eigen::VectorXd db = b.H.diagonal();
    // The second models lower some coordinates' curvature and raise others'.
    ASSERT_GT((da.array() > db.array()).count(), 0);
    ASSERT_GT((da.array() < db.array()).count(), 0);

    NativeStep s = SolveNative(&solver, data, first, lambda, floor);
    ASSERT_TRUE(s.ok) << s.message;
    Eigen::VectorXd expected = dense_step(a, da);
    EXPECT_LT((s.delta - expected).norm(), 1e-9 * expected.norm());

    s = SolveNative(&solver, data, second, lambda, floor);
    ASSERT_TRUE(s.ok) << s.message;
    expected = dense_step(b, da.cwiseMax(db));
    EXPECT_LT((s.delta - expected).norm(), 1e-9 * expected.norm());
    // Not the current norms alone: what a solver without the history gives.
    const Eigen::VectorXd current = dense_step(b, db);
    EXPECT_GT((current - expected).norm(), 1e-6 * expected.norm());
  }
}

// ---------------------------------------------------------------------------
// 2. Not positive definite.
// ---------------------------------------------------------------------------

// r_k = x − y − c_k: only the difference of x and y is observed.
struct Difference {
  explicit Difference(double c) : c(c) {}
  template <typename T>
  bool operator()(const T* x, const T* y, T* r) const {
    r[0] = x[0] - y[0] - T(c);
    r[1] = x[1] - y[1] + T(c);
    return true;
  }
  double c;
};

struct GaugeProblem {
  double x[2] = {0.5, -1.0}, y[2] = {2.0, 0.25};
  ceres::Problem problem;
  GaugeProblem() {
    for (double c : {0.5, 1.0, -0.25, 2.0}) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Difference, 2, 2, 2>(new Difference(c)),
          nullptr, x, y);
    }
  }
};

TEST(NormalEquationsSolver, ReportsAGaugeFreedomAsNotPositiveDefinite) {
  GaugeProblem gp;
  ProblemData data(gp.problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  const std::vector<BlockModel> models(data.residual_blocks().size());
  for (bool eliminate : {false, true}) {
    SCOPED_TRACE(eliminate ? "x eliminated" : "no elimination");
    NormalEquationsSolver solver(data, eliminate, nullptr);
    ASSERT_TRUE(solver.ok()) << solver.error();
    EXPECT_EQ(solver.num_eliminated_blocks(), eliminate ? 1 : 0);
    NativeStep s = SolveNative(&solver, data, models, 0.0, 0.0);
    EXPECT_FALSE(s.ok);
    EXPECT_NE(s.message.find("not positive definite"), std::string::npos) << s.message;
    // The gradient is reported even so: Σ Jᵀ r = (Σ r, −Σ r).
    EXPECT_NEAR(s.gradient_max_norm, 0.5 + 1.0 - 0.25 + 2.0 + 4 * 1.5, 1e-12);
    // Any damping makes it solvable, and the step is the dense one.
    const DenseSystem sys = AssembleDense(&gp.problem, data, models);
    for (const auto& [lambda, floor] : {std::pair{1e-6, 0.0}, std::pair{0.0, 1e-3}}) {
      s = SolveNative(&solver, data, models, lambda, floor);
      ASSERT_TRUE(s.ok) << s.message;
      const Eigen::VectorXd expected = DenseStep(sys, lambda, floor);
      EXPECT_LT((s.delta - expected).norm(), 1e-9 * expected.norm());
    }
  }
}

// A point observed along one direction only: its own 3×3 block is singular.
struct OneDirection {
  template <typename T>
  bool operator()(const T* p, const T* c, T* r) const {
    r[0] = p[0] + p[1] - c[0];
    return true;
  }
};
struct Anchor {
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = c[0] - T(1.0);
    return true;
  }
};

TEST(NormalEquationsSolver, ReportsASingularEliminatedBlockAsNotPositiveDefinite) {
  double p[3] = {0.1, 0.2, 0.3}, c[1] = {0.5};
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OneDirection, 1, 3, 1>(
                               new OneDirection),
                           nullptr, p, c);
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Anchor, 1, 1>(new Anchor),
                           nullptr, c);
  ProblemData data(problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  ordering->AddElementToGroup(p, 0);
  ordering->AddElementToGroup(c, 1);
  NormalEquationsSolver solver(data, true, ordering.get());
  ASSERT_TRUE(solver.ok()) << solver.error();
  ASSERT_EQ(solver.num_eliminated_blocks(), 1);
  EXPECT_EQ(solver.reduced_size(), 1);
  const std::vector<BlockModel> models(data.residual_blocks().size());
  NativeStep s = SolveNative(&solver, data, models, 0.0, 0.0);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("not positive definite"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("eliminated"), std::string::npos) << s.message;
  s = SolveNative(&solver, data, models, 1e-4, 0.0);
  ASSERT_TRUE(s.ok) << s.message;
  const Eigen::VectorXd expected = DenseStep(AssembleDense(&problem, data, models), 1e-4, 0.0);
  EXPECT_LT((s.delta - expected).norm(), 1e-9 * expected.norm());
}

// ---------------------------------------------------------------------------
// 3. Orderings and the eliminated set.
// ---------------------------------------------------------------------------

TEST(NormalEquationsSolver, RefusesAFirstGroupThatIsNotAnIndependentSet) {
  BaLike<6> ba(false);
  ProblemData data(ba.problem, 1);
  // A point and a camera that observes it.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  std::vector<double*> first_row;
  {
    std::vector<ceres::ResidualBlockId> ids;
    ba.problem.GetResidualBlocks(&ids);
    ba.problem.GetParameterBlocksForResidualBlock(ids[0], &first_row);
  }
  for (int i = 0; i < BaLike<6>::kCameras; ++i) {
    const bool first = ba.camera(i) == first_row[0];
    ordering->AddElementToGroup(ba.camera(i), first ? 0 : 1);
  }
  for (int j = 0; j < BaLike<6>::kPoints; ++j) ordering->AddElementToGroup(ba.point(j), 0);
  NormalEquationsSolver solver(data, true, ordering.get());
  EXPECT_FALSE(solver.ok());
  EXPECT_NE(solver.error().find("independent set"), std::string::npos) << solver.error();

  // Without elimination the ordering does not matter.
  NormalEquationsSolver unordered(data, false, ordering.get());
  EXPECT_TRUE(unordered.ok()) << unordered.error();
  EXPECT_EQ(unordered.num_eliminated_blocks(), 0);
}

TEST(NormalEquationsSolver, EliminatesTheFirstGroupOrAnAutomaticIndependentSet) {
  BaLike<6> ba(false);
  ProblemData data(ba.problem, 1);
  const int point_size = 3 * BaLike<6>::kPoints;
  const int camera_size = 6 * BaLike<6>::kCameras;
  ASSERT_EQ(data.tangent_size(), point_size + camera_size);

  NormalEquationsSolver points_first(data, true, ba.Ordering(true).get());
  ASSERT_TRUE(points_first.ok()) << points_first.error();
  EXPECT_EQ(points_first.num_eliminated_blocks(), BaLike<6>::kPoints);
  EXPECT_EQ(points_first.reduced_size(), camera_size);

  NormalEquationsSolver cameras_first(data, true, ba.Ordering(false).get());
  ASSERT_TRUE(cameras_first.ok()) << cameras_first.error();
  EXPECT_EQ(cameras_first.num_eliminated_blocks(), BaLike<6>::kCameras);
  EXPECT_EQ(cameras_first.reduced_size(), point_size);

  // Automatic (no ordering, or one group): the points, as Ceres chooses.
  NormalEquationsSolver automatic(data, true, nullptr);
  ASSERT_TRUE(automatic.ok()) << automatic.error();
  EXPECT_EQ(automatic.num_eliminated_blocks(), BaLike<6>::kPoints);
  EXPECT_EQ(automatic.reduced_size(), camera_size);
  ceres::ParameterBlockOrdering one_group;
  for (int j = 0; j < BaLike<6>::kPoints; ++j) one_group.AddElementToGroup(ba.point(j), 0);
  for (int i = 0; i < BaLike<6>::kCameras; ++i) one_group.AddElementToGroup(ba.camera(i), 0);
  NormalEquationsSolver single(data, true, &one_group);
  ASSERT_TRUE(single.ok()) << single.error();
  EXPECT_EQ(single.num_eliminated_blocks(), BaLike<6>::kPoints);

  NormalEquationsSolver none(data, false, ba.Ordering(true).get());
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none.num_eliminated_blocks(), 0);
  EXPECT_EQ(none.reduced_size(), data.tangent_size());
}

// ---------------------------------------------------------------------------
// 4.–5. Through the public API.
// ---------------------------------------------------------------------------

struct SceneRun {
  Summary summary;
  std::vector<double> costs;                // per iteration
  std::vector<std::vector<double>> states;  // cameras and points, per iteration
  struct Bound {
    int index;  // into a state
    double lower, upper;
  };
  std::vector<Bound> bounds;
};

// Records the iterate (every camera and point) after each iteration.
class StateRecorder : public IterationCallback {
 public:
  StateRecorder(const bal::BalProblem* bal, std::vector<std::vector<double>>* states)
      : bal_(bal), states_(states) {}
  ceres::CallbackReturnType operator()(const IterationRecord&) override {
    std::vector<double> x;
    for (int i = 0; i < bal_->num_cameras(); ++i) {
      x.insert(x.end(), bal_->camera(i), bal_->camera(i) + 9);
    }
    for (int j = 0; j < bal_->num_points(); ++j) {
      x.insert(x.end(), bal_->point(j), bal_->point(j) + 3);
    }
    states_->push_back(std::move(x));
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const bal::BalProblem* bal_;
  std::vector<std::vector<double>>* states_;
};

struct SceneSetup {
  bal::CameraModel camera_model = bal::CameraModel::kSsba;
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;
  bool points_first_ordering = true;
  bool bad_ordering = false;  // a camera in the first group with the points
  bool bound = false;         // a lower bound on one point coordinate
  // Bounds at the start's values on a few coordinates of points and
  // cameras, on the side the solution lies: the projection acts.
  bool active_bounds = false;
  ceres::PreconditionerType preconditioner = ceres::JACOBI;
  double eta = 1e-1;
  int max_linear_solver_iterations = 500;
  bool dynamic_sparsity = false;
  // residual_blocks_for_subset_preconditioner = every subset_stride-th
  // residual block (0: none named).
  int subset_stride = 0;
  // Camera 0 and point 0 held constant: no gauge freedom left, so the
  // steps are well conditioned and native and Ceres agree to round-off.
  // With the 7-dof gauge of bundle adjustment and λ down to 1e-8 the Schur
  // complement loses ~5 digits along the gauge (in either implementation:
  // a hand-written Eigen Schur solve loses as many), which moves the
  // iterates along the gauge by ~1e-4 of their displacement and the costs
  // by ~1e-8.
  bool fix_gauge = true;
  ScaleHandling scale_handling = ScaleHandling::kEliminated;
  int num_points = 70;
  int iterations = 20;
  int num_threads = 1;
};

// A synthetic scene of 5 cameras, ~250 observations, 20 % gross outliers;
// the start is a tenth of the scene's default perturbation away from the
// truth (a few pixels) and τ = 3 px, so that most inliers carry weight from
// the start and every method has something to do.
SceneRun RunScene(Method method, StepLinearSolver step_solver, const SceneSetup& setup) {
  bal::SyntheticSceneOptions scene;
  scene.num_cameras = 5;
  scene.num_points = setup.num_points;
  scene.observation_probability = 0.7;
  scene.outlier_fraction = 0.2;
  scene.seed = 11;
  scene.camera_rotation_perturbation *= 0.1;
  scene.camera_translation_perturbation *= 0.1;
  scene.point_perturbation *= 0.1;
  bal::BalProblem bal = bal::MakeSyntheticScene(scene, nullptr);
  SmoothTruncatedLoss loss(3.0);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  bal::BuildProblem(setup.camera_model, &bal, &loss, &problem);
  if (setup.bound) problem.SetParameterLowerBound(bal.mutable_point(1), 0, -100.0);
  if (setup.active_bounds) {
    bal::BalProblem truth;
    bal::MakeSyntheticScene(scene, &truth);
    auto bound = [&](double* x, const double* t, int k) {
      if (t[k] > x[k]) {
        problem.SetParameterUpperBound(x, k, x[k]);
      } else {
        problem.SetParameterLowerBound(x, k, x[k]);
      }
    };
    for (int j = 1; j < 6; ++j) bound(bal.mutable_point(j), truth.point(j), j % 3);
    bound(bal.mutable_camera(2), truth.camera(2), 4);
  }
  if (setup.fix_gauge) {
    problem.SetParameterBlockConstant(bal.mutable_camera(0));
    problem.SetParameterBlockConstant(bal.mutable_point(0));
  }

  Options options;
  options.method = method;
  options.max_num_iterations = setup.iterations;
  options.final_irls_iterations = 3;
  options.gnc_levels = 3;
  options.function_tolerance = 0.0;
  options.step_linear_solver = step_solver;
  options.scale_handling = setup.scale_handling;
  // Every block at initial_scale, as when these comparisons were measured:
  // on the gauge-free scene the raised scales of a few far blocks let the
  // two paths' round-off grow to 1e-3 in the cost along the way (both end
  // at ~3e-15).
  options.initial_weight_floor = 0.0;
  options.solver_options.linear_solver_type = setup.linear_solver;
  options.solver_options.num_threads = setup.num_threads;
  options.solver_options.preconditioner_type = setup.preconditioner;
  options.solver_options.eta = setup.eta;
  options.solver_options.max_linear_solver_iterations = setup.max_linear_solver_iterations;
  options.solver_options.dynamic_sparsity = setup.dynamic_sparsity;
  if (setup.subset_stride > 0) {
    std::vector<ceres::ResidualBlockId> ids;
    problem.GetResidualBlocks(&ids);
    for (size_t i = 0; i < ids.size(); i += setup.subset_stride) {
      options.solver_options.residual_blocks_for_subset_preconditioner.insert(ids[i]);
    }
  }
  if (setup.points_first_ordering || setup.bad_ordering) {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int j = 0; j < bal.num_points(); ++j) {
      ordering->AddElementToGroup(bal.mutable_point(j), 0);
    }
    for (int i = 0; i < bal.num_cameras(); ++i) {
      ordering->AddElementToGroup(bal.mutable_camera(i),
                                  setup.bad_ordering && i == 1 ? 0 : 1);
    }
    options.solver_options.linear_solver_ordering = ordering;
  }
  SceneRun run;
  // The finite bounds, by StateRecorder's coordinate.
  for (int i = 0; i < bal.num_cameras() + bal.num_points(); ++i) {
    const bool camera = i < bal.num_cameras();
    double* x = camera ? bal.mutable_camera(i) : bal.mutable_point(i - bal.num_cameras());
    const int base = camera ? 9 * i : 9 * bal.num_cameras() + 3 * (i - bal.num_cameras());
    const int size = problem.HasParameterBlock(x) ? problem.ParameterBlockSize(x) : 0;
    for (int k = 0; k < size; ++k) {
      const double lo = problem.GetParameterLowerBound(x, k);
      const double hi = problem.GetParameterUpperBound(x, k);
      if (lo > -1e300 || hi < 1e300) run.bounds.push_back({base + k, lo, hi});
    }
  }
  StateRecorder recorder(&bal, &run.states);
  options.callbacks.push_back(&recorder);
  Solve(options, &problem, &run.summary);
  for (const IterationRecord& r : run.summary.iterations) run.costs.push_back(r.cost);
  return run;
}

double RelativeDifference(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

// Runs the method with native and with Ceres steps and compares the cost of
// every iteration and the final cost (to cost_tolerance, relative) and the
// iterates of iterations 1–5, relative to how far they moved from the start
// (to state_tolerance; skipped if negative). The costs are second order in
// a step's error near a minimum, the iterates first order.
//
// How much a wrong step moves these, measured with Ceres steps on the
// gauge-fixed scene against Ceres steps with a perturbed setting (so that
// the tolerances below mean something): relative_damping_floor 0 instead of
// 1e-8 moves the iterates by 1e-8 (ASKER) to 1e-3 (IRLS); 1e-7 instead of
// 1e-8 by 2e-4 to 3e-3; initial λ 1 % off by 2e-7 (GNC) to 2e-3 (ASKER).
::testing::AssertionResult NativeAgreesWithCeres(Method method, const SceneSetup& setup,
                                                 double cost_tolerance,
                                                 double state_tolerance) {
  const SceneRun native = RunScene(method, StepLinearSolver::kNative, setup);
  const SceneRun ceres = RunScene(method, StepLinearSolver::kCeres, setup);
  auto fail = [&]() {
    return ::testing::AssertionFailure() << MethodToString(method) << ": ";
  };
  if (!native.summary.IsSolutionUsable()) return fail() << native.summary.message;
  if (!ceres.summary.IsSolutionUsable()) return fail() << ceres.summary.message;
  if (native.summary.step_linear_solver_used != StepLinearSolver::kNative ||
      ceres.summary.step_linear_solver_used != StepLinearSolver::kCeres) {
    return fail() << "not the step solvers asked for";
  }
  if (native.summary.initial_cost != ceres.summary.initial_cost) {
    return fail() << "different initial costs";
  }
  // The runs did something.
  if (!(native.summary.final_cost < 0.5 * native.summary.initial_cost)) {
    return fail() << "the cost fell only from " << native.summary.initial_cost << " to "
                  << native.summary.final_cost;
  }
  if (native.costs.size() != static_cast<size_t>(setup.iterations + 1) ||
      native.costs.size() != ceres.costs.size() ||
      native.states.size() != ceres.states.size()) {
    return fail() << "different numbers of iterations";
  }
  double worst_cost = 0.0;
  for (size_t k = 0; k < native.costs.size(); ++k) {
    worst_cost = std::max(worst_cost, RelativeDifference(native.costs[k], ceres.costs[k]));
  }
  const double final_difference =
      RelativeDifference(native.summary.final_cost, ceres.summary.final_cost);
  double worst_state = 0.0;
  for (size_t k = 1; k < native.states.size() && k <= 5; ++k) {
    double diff = 0.0, moved = 0.0;
    for (size_t c = 0; c < native.states[k].size(); ++c) {
      diff += std::pow(native.states[k][c] - ceres.states[k][c], 2);
      moved += std::pow(ceres.states[k][c] - ceres.states[0][c], 2);
    }
    if (!(moved > 0.0)) return fail() << "iteration " << k << " did not move";
    worst_state = std::max(worst_state, std::sqrt(diff / moved));
  }
  std::printf("[ %s, %s%s ] native vs ceres: cost (all %d iterations) %.3g, final cost %.3g "
              "(%.12g), iterates 1-5 %.3g\n",
              MethodToString(method), ceres::LinearSolverTypeToString(setup.linear_solver),
              setup.fix_gauge ? ", gauge fixed" : "", setup.iterations, worst_cost,
              final_difference, native.summary.final_cost, worst_state);
  if (!(worst_cost < cost_tolerance) || !(final_difference < cost_tolerance)) {
    return fail() << "costs differ by " << worst_cost << " (final " << final_difference
                  << "), tolerance " << cost_tolerance;
  }
  if (state_tolerance >= 0.0 && !(worst_state < state_tolerance)) {
    return fail() << "iterates differ by " << worst_state << ", tolerance " << state_tolerance;
  }
  return ::testing::AssertionSuccess();
}

// Gauge fixed, 6-d cameras: measured ≤ 3e-12 (costs) and ≤ 1.3e-9
// (iterates); 9-d cameras, 2 threads: ≤ 4.5e-12 and ≤ 4.4e-9.
constexpr double kFixedCostTolerance = 1e-10;
constexpr double kFixedStateTolerance = 1e-8;
constexpr double kFixedStateTolerance9 = 3e-8;
// GNC, gauge fixed: 2.0e-8 since the back-substitution recomputes Σ Ãᵀ Ã δ
// from the Jacobians (1.3e-9 before; the steps themselves still match a
// dense solve to 1e-14). A 1 % error in the initial λ moves GNC by 2e-7.
constexpr double kFixedStateToleranceGnc = 5e-8;
// Gauge free: measured ≤ 1.8e-8 (costs, IRLS); the iterates differ along
// the gauge by up to 2e-4 of their displacement, so they are not compared.
constexpr double kFreeCostTolerance = 1e-6;

SceneSetup GaugeFree() {
  SceneSetup s;
  s.fix_gauge = false;
  return s;
}

TEST(NativeStepLinearSolver, AgreesWithCeresStepsForAsker) {
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, SceneSetup{}, kFixedCostTolerance, kFixedStateTolerance));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, GaugeFree(), kFreeCostTolerance, -1.0));
}
TEST(NativeStepLinearSolver, AgreesWithCeresStepsForIrls) {
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, SceneSetup{}, kFixedCostTolerance, kFixedStateTolerance));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, GaugeFree(), kFreeCostTolerance, -1.0));
}
TEST(NativeStepLinearSolver, AgreesWithCeresStepsForGnc) {
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kGnc, SceneSetup{}, kFixedCostTolerance, kFixedStateToleranceGnc));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kGnc, GaugeFree(), kFreeCostTolerance, -1.0));
}
TEST(NativeStepLinearSolver, AgreesWithCeresStepsForLmMoo) {
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kLmMoo, SceneSetup{}, kFixedCostTolerance, kFixedStateTolerance));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kLmMoo, GaugeFree(), kFreeCostTolerance, -1.0));
}
TEST(NativeStepLinearSolver, AgreesWithCeresStepsWithNineDimCamerasAndTwoThreads) {
  SceneSetup setup;
  setup.camera_model = bal::CameraModel::kBal;
  setup.points_first_ordering = false;  // automatic elimination
  setup.num_threads = 2;
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, setup, kFixedCostTolerance, kFixedStateTolerance9));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, setup, kFixedCostTolerance, kFixedStateTolerance9));
  // The native steps do not depend on thread timing (Ceres' do: its
  // side of the comparison above varies by ~1e-9 from run to run).
  for (Method method : {Method::kAsker, Method::kIrls}) {
    const SceneRun a = RunScene(method, StepLinearSolver::kNative, setup);
    const SceneRun b = RunScene(method, StepLinearSolver::kNative, setup);
    ASSERT_EQ(a.states.size(), b.states.size());
    for (size_t k = 0; k < a.states.size(); ++k) {
      EXPECT_TRUE(a.states[k] == b.states[k]) << MethodToString(method) << " iteration " << k;
    }
  }
}

// Native for the Schur and normal-Cholesky solvers, with the same steps as
// Ceres'.
TEST(NativeStepLinearSolver, RunsForTheSchurAndNormalCholeskySolvers) {
  for (ceres::LinearSolverType type :
       {ceres::DENSE_SCHUR, ceres::SPARSE_NORMAL_CHOLESKY, ceres::DENSE_NORMAL_CHOLESKY}) {
    SCOPED_TRACE(ceres::LinearSolverTypeToString(type));
    SceneSetup s;
    s.linear_solver = type;
    s.num_points = 30;
    s.iterations = 8;
    // The normal-Cholesky solvers eliminate nothing: no ordering needed.
    s.points_first_ordering = type == ceres::DENSE_SCHUR;
    EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, s, kFixedCostTolerance, kFixedStateTolerance));
    EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, s, kFixedCostTolerance, kFixedStateTolerance));
  }
}

StepLinearSolver UsedFor(SceneSetup setup, StepLinearSolver asked = StepLinearSolver::kNative) {
  setup.num_points = 30;
  // Three graduating iterations, then RunScene's 3 final ones at s = 0, so
  // that the cost has fallen measurably (a graduating step lowers f, not
  // necessarily Ψ).
  setup.iterations = 6;
  const SceneRun run = RunScene(Method::kAsker, asked, setup);
  if (!setup.bad_ordering) {
    // The fallback still solves, with the linear solver asked for (Ceres
    // itself may pick another for the explicit scales' structure).
    EXPECT_EQ(run.summary.termination_type, ceres::NO_CONVERGENCE) << run.summary.message;
    EXPECT_LT(run.summary.final_cost, 0.5 * run.summary.initial_cost);
    if (setup.scale_handling == ScaleHandling::kEliminated) {
      EXPECT_EQ(run.summary.linear_solver_type_used, setup.linear_solver);
    }
  }
  return run.summary.step_linear_solver_used;
}

TEST(NativeStepLinearSolver, FallsBackToCeresWhereItDoesNotApply) {
  {
    SceneSetup s;
    s.linear_solver = ceres::DENSE_QR;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kCeres) << "DENSE_QR";
  }
  {
    SceneSetup s;
    s.linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
    s.points_first_ordering = false;
    s.dynamic_sparsity = true;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kCeres) << "dynamic_sparsity";
  }
  for (ceres::PreconditionerType p : {ceres::CLUSTER_JACOBI, ceres::CLUSTER_TRIDIAGONAL}) {
    SceneSetup s;
    s.linear_solver = ceres::ITERATIVE_SCHUR;
    s.preconditioner = p;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kCeres) << ceres::PreconditionerTypeToString(p);
  }
  {
    SceneSetup s;
    s.bad_ordering = true;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kCeres) << "first group not independent";
  }
  {
    SceneSetup s;
    s.scale_handling = ScaleHandling::kExplicitBlocks;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kCeres) << "explicit scales";
  }
  EXPECT_EQ(UsedFor(SceneSetup{}, StepLinearSolver::kCeres), StepLinearSolver::kCeres);
  for (ceres::LinearSolverType type : {ceres::SPARSE_SCHUR, ceres::DENSE_SCHUR,
                                       ceres::SPARSE_NORMAL_CHOLESKY,
                                       ceres::DENSE_NORMAL_CHOLESKY, ceres::ITERATIVE_SCHUR,
                                       ceres::CGNR}) {
    SceneSetup s;
    s.linear_solver = type;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kNative) << ceres::LinearSolverTypeToString(type);
  }
  for (ceres::PreconditionerType p : {ceres::IDENTITY, ceres::JACOBI, ceres::SCHUR_JACOBI}) {
    SceneSetup s;
    s.linear_solver = ceres::ITERATIVE_SCHUR;
    s.preconditioner = p;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kNative) << ceres::PreconditionerTypeToString(p);
  }
  for (ceres::PreconditionerType p : {ceres::IDENTITY, ceres::JACOBI, ceres::SUBSET}) {
    SceneSetup s;
    s.linear_solver = ceres::CGNR;
    s.points_first_ordering = false;
    s.preconditioner = p;
    s.subset_stride = 3;
    s.eta = 1e-6;  // six CGNR steps at eta = 0.1 do not halve this cost
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kNative)
        << "CGNR, " << ceres::PreconditionerTypeToString(p);
  }
  {
    SceneSetup s;
    s.bound = true;
    EXPECT_EQ(UsedFor(s), StepLinearSolver::kNative) << "a bound";
  }
}

// ITERATIVE_SCHUR and CGNR: the native conjugate gradients and Ceres' run
// the same iterations on the same system with the same termination rule,
// so the inexact steps agree as far as round-off lets the rule stop both
// at the same iteration; with a tight eta both are nearly exact.
TEST(NativeStepLinearSolver, AgreesWithCeresStepsForIterativeSchur) {
  for (ceres::PreconditionerType p : {ceres::JACOBI, ceres::SCHUR_JACOBI}) {
    SCOPED_TRACE(ceres::PreconditionerTypeToString(p));
    SceneSetup s;
    s.linear_solver = ceres::ITERATIVE_SCHUR;
    s.preconditioner = p;
    s.eta = 1e-10;
    s.iterations = 12;
    EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, s, 1e-7, 1e-5));
    EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, s, 1e-7, 1e-5));
  }
}

TEST(NativeStepLinearSolver, AgreesWithCeresStepsForCgnr) {
  SceneSetup s;
  s.linear_solver = ceres::CGNR;
  s.points_first_ordering = false;
  s.eta = 1e-12;
  s.iterations = 12;
  s.max_linear_solver_iterations = 2000;
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, s, 1e-6, 1e-4));
}

// CGNR with SUBSET, on both paths: the user's residual blocks are named in
// residual_blocks_for_subset_preconditioner and must reach the native
// solver as its rows, and the shadow problem as its own blocks. With every
// block in the subset the preconditioner is the damped normal matrix
// itself, CG is exact in one iteration, and the run is the direct solver's.
TEST(NativeStepLinearSolver, TheSubsetPreconditionerSeesTheUsersBlocks) {
  SceneSetup direct;
  direct.linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  direct.points_first_ordering = false;
  direct.iterations = 10;
  SceneSetup subset = direct;
  subset.linear_solver = ceres::CGNR;
  subset.preconditioner = ceres::SUBSET;
  subset.subset_stride = 1;
  const SceneRun a = RunScene(Method::kAsker, StepLinearSolver::kNative, direct);
  for (StepLinearSolver path : {StepLinearSolver::kNative, StepLinearSolver::kCeres}) {
    SCOPED_TRACE(path == StepLinearSolver::kNative ? "native" : "ceres");
    const SceneRun b = RunScene(Method::kAsker, path, subset);
    EXPECT_EQ(b.summary.step_linear_solver_used, path);
    ASSERT_NE(b.summary.termination_type, ceres::FAILURE) << b.summary.message;
    // The preconditioner is the whole matrix: the first CG iteration is
    // exact, and the native solver's q-rule needs a second to see it
    // (Ceres' shadow path stops after one).
    EXPECT_LE(b.summary.num_linear_solver_iterations, 2 * b.summary.num_linear_solves);
    ASSERT_EQ(a.costs.size(), b.costs.size());
    for (size_t k = 0; k < a.costs.size(); ++k) {
      EXPECT_NEAR(b.costs[k], a.costs[k], 1e-8 * a.costs[k]) << "iteration " << k;
    }
  }
}

// A proper subset (every other block): the native SUBSET steps are Ceres'
// to the accuracy a tight eta leaves both.
TEST(NativeStepLinearSolver, AgreesWithCeresStepsForCgnrWithSubset) {
  SceneSetup s;
  s.linear_solver = ceres::CGNR;
  s.preconditioner = ceres::SUBSET;
  s.subset_stride = 2;
  s.points_first_ordering = false;
  s.eta = 1e-12;
  s.iterations = 12;
  s.max_linear_solver_iterations = 2000;
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, s, 1e-6, 1e-4));
  EXPECT_EQ(RunScene(Method::kAsker, StepLinearSolver::kNative, s)
                .summary.step_linear_solver_used,
            StepLinearSolver::kNative);
}

// With Ceres' default eta (0.1) the steps are inexact, and the filter must
// still accept, restore and end where the exact steps end.
TEST(NativeStepLinearSolver, InexactStepsEndWhereExactStepsEnd) {
  SceneSetup exact;
  exact.iterations = 40;
  SceneSetup inexact = exact;
  inexact.linear_solver = ceres::ITERATIVE_SCHUR;
  inexact.preconditioner = ceres::SCHUR_JACOBI;
  const SceneRun a = RunScene(Method::kAsker, StepLinearSolver::kNative, exact);
  const SceneRun b = RunScene(Method::kAsker, StepLinearSolver::kNative, inexact);
  EXPECT_EQ(b.summary.step_linear_solver_used, StepLinearSolver::kNative);
  EXPECT_GT(b.summary.num_cooperative_steps, 0);
  EXPECT_GT(b.summary.num_linear_solver_iterations, b.summary.num_linear_solves);
  EXPECT_EQ(a.summary.num_linear_solver_iterations, a.summary.num_linear_solves);
  EXPECT_LT(b.summary.final_cost, 0.5 * b.summary.initial_cost);
  EXPECT_NEAR(b.summary.final_cost, a.summary.final_cost, 1e-3 * a.summary.final_cost);
  EXPECT_EQ(b.summary.final_h, 0.0);
}

// Bounds on the native path: the trial projected onto the box as Ceres'
// ParameterBlock::Plus projects it, so the iterates are Ceres' (shadow
// problem with the same bounds), and every iterate is feasible.
TEST(NativeStepLinearSolver, AgreesWithCeresStepsWithActiveBounds) {
  SceneSetup s;
  s.active_bounds = true;
  // Measured: costs 6e-11 (ASKER), 3.3e-10 (IRLS); iterates ≤ 5.3e-10.
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kAsker, s, 1e-8, kFixedStateTolerance));
  EXPECT_TRUE(NativeAgreesWithCeres(Method::kIrls, s, 1e-8, kFixedStateTolerance));
  SceneSetup free = s;
  free.active_bounds = false;
  const SceneRun bounded = RunScene(Method::kAsker, StepLinearSolver::kNative, s);
  const SceneRun unbounded = RunScene(Method::kAsker, StepLinearSolver::kNative, free);
  EXPECT_EQ(bounded.summary.step_linear_solver_used, StepLinearSolver::kNative);
  // The bounds change the path (they are active) …
  EXPECT_NE(bounded.summary.final_cost, unbounded.summary.final_cost);
  // … hold at every iterate, and some are active at the end.
  ASSERT_EQ(bounded.bounds.size(), 6u);
  ASSERT_FALSE(bounded.states.empty());
  int active = 0;
  for (const std::vector<double>& state : bounded.states) {
    for (const SceneRun::Bound& b : bounded.bounds) {
      EXPECT_GE(state[b.index], b.lower);
      EXPECT_LE(state[b.index], b.upper);
    }
  }
  for (const SceneRun::Bound& b : bounded.bounds) {
    const double x = bounded.states.back()[b.index];
    active += x == b.lower || x == b.upper ? 1 : 0;
  }
  EXPECT_GE(active, 1);
}

// ---------------------------------------------------------------------------
// Regressions: bugs found by these tests, fixed.
// ---------------------------------------------------------------------------

// With λ = floor = 0 a singular reduced matrix was only reported when
// CHOLMOD met an exactly zero pivot: for small systems CHOLMOD picks a
// simplicial LDLᵀ factorisation, which stops at D_kk == 0 but not at
// D_kk < 0. Here (a gauge freedom: the residuals see only x − y) D comes out
// as (1.37, 0.383, −3.2e-32, 0.383) with status CHOLMOD_OK, and Solve()
// returned a step whose gauge component is round-off, where Eigen's LLT of
// the same matrix (and InvertPositiveDefinite for an eliminated block)
// fails. Over 400 random instances Solve() succeeded 191 times before the
// fix; Eigen's LLT failed 376 times.
struct LinearDifference {
  explicit LinearDifference(const double* a) : a{a[0], a[1], a[2], a[3]} {}
  template <typename T>
  bool operator()(const T* x, const T* y, T* r) const {
    const T d0 = x[0] - y[0], d1 = x[1] - y[1];
    r[0] = a[0] * d0 + a[1] * d1 - T(0.3);
    r[1] = a[2] * d0 + a[3] * d1 + T(0.7);
    return true;
  }
  double a[4];
};

TEST(NormalEquationsSolverRegression, NegativeRoundOffPivotIsReportedAsNotPositiveDefinite) {
  double x[2] = {0.79401961499116069, 0.82633087963783547};
  double y[2] = {0.79299873343864435, -0.19545234660486466};
  const double a[3][4] = {
      {0.81135491730348863, 0.049490802272204926, -0.67906119944521837, -0.72531228634184797},
      {0.65793823649128114, 0.6088357423779589, 0.61401324825405923, 0.28886280089543859},
      {0.37750145023839976, 0.28276257629901602, 0.20618927270622422, 0.51465047782392381}};
  ceres::Problem problem;
  for (const auto& ak : a) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<LinearDifference, 2, 2, 2>(new LinearDifference(ak)),
        nullptr, x, y);
  }
  ProblemData data(problem, 1);
  std::string error;
  ASSERT_TRUE(data.Linearize(&error)) << error;
  const std::vector<BlockModel> models = {{0.97003634499294, 0.0, 0.60127641701736823},
                                          {0.50559479325524115, 0.0, 0.98502948405865354},
                                          {0.78346334209706203, 0.0, 0.14157833939203757}};
  const DenseSystem sys = AssembleDense(&problem, data, models);
  ASSERT_NE(Eigen::LLT<Eigen::MatrixXd>(sys.H).info(), Eigen::Success);
  NormalEquationsSolver solver(data, false, nullptr);
  ASSERT_TRUE(solver.ok());
  const NativeStep s = SolveNative(&solver, data, models, 0.0, 0.0);
  EXPECT_FALSE(s.ok) << "|delta| = " << s.delta.norm();
  EXPECT_NE(s.message.find("not positive definite"), std::string::npos) << s.message;
}

// When kNative falls back to kCeres because the first ordering group is not
// an independent set, every ceres::Solve of the shadow problem fails in
// preprocessing (plain ceres::Solve reports FAILURE). StepSolver::Compute()
// used to turn each failure into a zero step (refused_gradient_max_norm_
// kept its initial 0 ≤ kStationaryGradient): IRLS ended with NO_CONVERGENCE
// without moving, ASKER with CONVERGENCE ("Feasible and stationary"), and
// Ceres' error never reached the user. Now the run ends with FAILURE and
// Ceres' message.
TEST(StepSolverRegression, NonIndependentFirstGroupIsReportedAsAFailure) {
  for (Method method : {Method::kAsker, Method::kIrls}) {
    SCOPED_TRACE(MethodToString(method));
    SceneSetup s;
    s.bad_ordering = true;
    s.num_points = 30;
    s.iterations = 5;
    const SceneRun run = RunScene(method, StepLinearSolver::kNative, s);
    EXPECT_EQ(run.summary.step_linear_solver_used, StepLinearSolver::kCeres);
    EXPECT_EQ(run.summary.termination_type, ceres::FAILURE) << run.summary.message;
    EXPECT_NE(run.summary.message.find("linear solver cannot solve this problem"),
              std::string::npos)
        << run.summary.message;
    EXPECT_FALSE(run.summary.IsSolutionUsable());
  }
}

}  // namespace
}  // namespace internal
}  // namespace ceres_asker
