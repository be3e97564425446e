// Selected inversion (smoother/covariance.h) against the dense inverse, and the Ceres wrapper
// against ceres::Covariance, on small problems where both can be computed.
#include "smoother/covariance.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "core/error.h"

namespace mimu::smoother::internal {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

/// H = AᵀA + I/10 for a random A whose rows each touch a band of `band` neighbouring columns
/// and, with probability 1/3, the `globals` last columns: the shape of the smoother's
/// information matrix (knots coupled to neighbours and to a few global parameters).
SpMat BandedWithGlobals(int n, int band, int globals, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> coin(0, 2);
  std::vector<Eigen::Triplet<double>> t;
  const int local = n - globals;
  int row = 0;
  for (int i = 0; i < local; ++i, ++row) {
    for (int j = i; j < std::min(local, i + band); ++j) t.emplace_back(row, j, g(rng));
    if (coin(rng) == 0)
      for (int j = local; j < n; ++j) t.emplace_back(row, j, g(rng));
  }
  for (int j = 0; j < n; ++j) t.emplace_back(row++, j, 0.1 * g(rng));  // couples everything
  SpMat A(row, n);
  A.setFromTriplets(t.begin(), t.end());
  SpMat H = SpMat(A.transpose() * A);
  for (int i = 0; i < n; ++i) H.coeffRef(i, i) += 0.1;
  return H;
}

TEST(SparseInverseTest, DiagonalBlocksEqualTheDenseInverse) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const int n = 90;
    const SpMat H = BandedWithGlobals(n, 7, 5, seed);
    const Eigen::MatrixXd Z = Eigen::MatrixXd(H).inverse();
    // Blocks at knot-like starts, one overlapping its neighbour, one across the local/global
    // boundary and the last three rows (globals only).
    const std::vector<int> starts = {0, 3, 4, 30, 57, 84, 87};
    std::vector<Mat3> blocks;
    ASSERT_TRUE(SparseInverseDiagonalBlocks(H, starts, &blocks));
    ASSERT_EQ(blocks.size(), starts.size());
    for (size_t b = 0; b < starts.size(); ++b) {
      const Mat3 expect = Z.block<3, 3>(starts[b], starts[b]);
      EXPECT_LT((blocks[b] - expect).norm(), 1e-10 * expect.norm()) << "block at " << starts[b];
    }
  }
}

TEST(SparseInverseTest, OnlyTheLowerTriangleIsRead) {
  const SpMat H = BandedWithGlobals(40, 5, 2, 4);
  const SpMat lower = H.triangularView<Eigen::Lower>();
  std::vector<Mat3> full, low;
  ASSERT_TRUE(SparseInverseDiagonalBlocks(H, {0, 10, 37}, &full));
  ASSERT_TRUE(SparseInverseDiagonalBlocks(lower, {0, 10, 37}, &low));
  for (int b = 0; b < 3; ++b) EXPECT_LT((full[b] - low[b]).norm(), 1e-12 * full[b].norm());
}

TEST(SparseInverseTest, HandCaseOfTwoCoupledScalarsAndADecoupledOne) {
  // H = [[2, 1, 0], [1, 2, 0], [0, 0, 4]]: the inverse's top-left 2×2 is [[2, -1], [-1, 2]] / 3.
  SpMat H(3, 3);
  H.insert(0, 0) = 2.0;
  H.insert(1, 0) = 1.0;
  H.insert(0, 1) = 1.0;
  H.insert(1, 1) = 2.0;
  H.insert(2, 2) = 4.0;
  std::vector<Mat3> blocks;
  ASSERT_TRUE(SparseInverseDiagonalBlocks(H, {0}, &blocks));
  Mat3 expect;
  expect << 2.0 / 3, -1.0 / 3, 0, -1.0 / 3, 2.0 / 3, 0, 0, 0, 0.25;
  EXPECT_LT((blocks[0] - expect).norm(), 1e-15);
}

TEST(SparseInverseTest, RankDeficientMatricesAreRefused) {
  // A gauge freedom: one variable no factor sees.
  SpMat H = BandedWithGlobals(30, 4, 1, 5);
  for (int k = 0; k < H.outerSize(); ++k)
    for (SpMat::InnerIterator it(H, k); it; ++it)
      if (it.row() == 12 || it.col() == 12) it.valueRef() = 0.0;
  std::vector<Mat3> blocks = {Mat3::Identity()};
  EXPECT_FALSE(SparseInverseDiagonalBlocks(H, {0}, &blocks));
  EXPECT_TRUE(blocks.empty());
  // Rank one.
  Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(6, 1.0, 2.0);
  const SpMat R = Eigen::MatrixXd(v * v.transpose()).sparseView();
  EXPECT_FALSE(SparseInverseDiagonalBlocks(R, {0}, &blocks));
}

TEST(SparseInverseTest, RoundingPivotsOfAnUnobservedModeAreRefused) {
  // Only differences w (x_{i+1} − x_i) are observed: the constant mode is free, but the LDLᵀ
  // pivot that shows it is rounding noise, not an exact zero that the factorisation itself
  // would report. With these weights it comes out positive (measured 1.3e-14, 1.1e-15 of the
  // largest diagonal entry), so only the relative pivot threshold refuses it (with another
  // rounding its sign may differ; either way it must be refused). A well-posed chain (one
  // prior added) passes.
  const int n = 60;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i + 1 < n; ++i) {
    const double w = 0.3 + 0.22 * ((7 * i) % 13);
    t.emplace_back(i, i, w * w);
    t.emplace_back(i + 1, i + 1, w * w);
    t.emplace_back(i + 1, i, -w * w);
    t.emplace_back(i, i + 1, -w * w);
  }
  SpMat H(n, n);
  H.setFromTriplets(t.begin(), t.end());
  std::vector<Mat3> blocks;
  EXPECT_FALSE(SparseInverseDiagonalBlocks(H, {0, 30}, &blocks));
  H.coeffRef(0, 0) += 1e-3;
  ASSERT_TRUE(SparseInverseDiagonalBlocks(H, {0, 30}, &blocks));
  const Mat3 expect = Eigen::MatrixXd(H).inverse().block<3, 3>(30, 30);
  EXPECT_LT((blocks[1] - expect).norm(), 1e-8 * expect.norm());
}

TEST(SparseInverseTest, NoBlocksWantedIsNothingToDo) {
  std::vector<Mat3> blocks = {Mat3::Identity()};
  EXPECT_TRUE(SparseInverseDiagonalBlocks(BandedWithGlobals(10, 3, 1, 8), {}, &blocks));
  EXPECT_TRUE(blocks.empty());
}

TEST(SparseInverseTest, BlocksOutsideTheMatrixAreErrors) {
  const SpMat H = BandedWithGlobals(10, 3, 1, 6);
  std::vector<Mat3> blocks;
  EXPECT_THROW(SparseInverseDiagonalBlocks(H, {8}, &blocks), Error);
  EXPECT_THROW(SparseInverseDiagonalBlocks(H, {-1}, &blocks), Error);
  EXPECT_THROW(SparseInverseDiagonalBlocks(SpMat(3, 4), {0}, &blocks), Error);
}

// --- The Ceres wrapper against ceres::Covariance ---

/// Relative rotation between two knots (Eigen quaternions, x y z w) against a measured one,
/// plus a shared bias vector: r = w (2 vec(q_meas⁻¹ ⊗ q_a⁻¹ ⊗ q_b) + b).
struct RelativeRotation {
  Eigen::Quaterniond meas;
  double w;
  template <typename T>
  bool operator()(const T* qa, const T* qb, const T* b, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> a(qa), c(qb);
    const Eigen::Quaternion<T> e = meas.conjugate().cast<T>() * a.conjugate() * c;
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (T(2.0) * e.vec()[i] + b[i]);
    return true;
  }
};

/// Gravity direction in the sensor frame against a measured one, plus a constant offset
/// block: r = w (R(q)ᵀ e_z + c − g_meas).
struct Gravity {
  Eigen::Vector3d meas;
  double w;
  template <typename T>
  bool operator()(const T* q, const T* c, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> a(q);
    const Eigen::Matrix<T, 3, 1> g = a.conjugate() * Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1));
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (g[i] + c[i] - T(meas[i]));
    return true;
  }
};

/// A prior on one knot's orientation: r = w 2 vec(q ⊗ q_meas⁻¹).
struct OrientationPrior {
  Eigen::Quaterniond meas;
  double w;
  template <typename T>
  bool operator()(const T* q, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> a(q);
    const Eigen::Quaternion<T> e = a * meas.conjugate().cast<T>();
    for (int i = 0; i < 3; ++i) r[i] = T(w) * T(2.0) * e.vec()[i];
    return true;
  }
};

TEST(TangentCovariancesTest, EqualCeresCovarianceWithLossesAndAConstantBlock) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  const int nk = 40;
  std::vector<Eigen::Quaterniond> q(nk);
  for (int i = 0; i < nk; ++i) {
    q[i] = Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(1, 2, 3).normalized()));
  }
  std::vector<double> x(4 * nk);
  for (int i = 0; i < nk; ++i) {
    const Eigen::Quaterniond n =
        (q[i] * Eigen::Quaterniond(1.0, 0.01 * g(rng), 0.01 * g(rng), 0.01 * g(rng))).normalized();
    std::copy(n.coeffs().data(), n.coeffs().data() + 4, &x[4 * i]);
  }
  double bias[3] = {0.001, -0.002, 0.0005};
  double offset[3] = {0.01, 0.0, -0.01};
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold manifold;
  for (int i = 0; i < nk; ++i) problem.AddParameterBlock(&x[4 * i], 4, &manifold);
  problem.AddParameterBlock(bias, 3);
  problem.AddParameterBlock(offset, 3);
  problem.SetParameterBlockConstant(offset);
  for (int i = 0; i + 1 < nk; ++i) {
    const Eigen::Quaterniond meas = q[i].conjugate() * q[i + 1];
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativeRotation, 3, 4, 4, 3>(
                                 new RelativeRotation{meas, 100.0}),
                             nullptr, &x[4 * i], &x[4 * (i + 1)], bias);
  }
  for (int i = 0; i < nk; ++i) {
    const Eigen::Vector3d meas = q[i].conjugate() * Eigen::Vector3d::UnitZ() +
                                 0.02 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    // Every third with a Cauchy loss whose scale the residual exceeds, so that the robust
    // correction of the Jacobian matters.
    ceres::LossFunction* loss = i % 3 == 0 ? new ceres::CauchyLoss(0.5) : nullptr;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Gravity, 3, 4, 3>(new Gravity{meas, 30.0}), loss, &x[4 * i],
        offset);
  }
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<OrientationPrior, 3, 4>(new OrientationPrior{q[0], 10.0}),
      nullptr, &x[0]);

  std::vector<double*> blocks;
  for (int i = 0; i < nk; ++i) blocks.push_back(&x[4 * i]);
  std::vector<Mat3> ours;
  ASSERT_TRUE(TangentCovariances(&problem, blocks, 2, &ours));
  ASSERT_EQ(ours.size(), static_cast<size_t>(nk));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;  // exact reference on this small problem
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (double* b : blocks) pairs.emplace_back(b, b);
  ASSERT_TRUE(cov.Compute(pairs, &problem));
  for (int i = 0; i < nk; ++i) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
    ASSERT_TRUE(cov.GetCovarianceBlockInTangentSpace(blocks[i], blocks[i], c.data()));
    EXPECT_LT((ours[i] - Mat3(c)).norm(), 1e-8 * c.norm()) << "knot " << i;
  }
  // The heading is observed only through the prior on the first knot, so its variance grows
  // along the chain (the gravity factors fix only the tilt).
  EXPECT_GT(ours[nk - 1].trace(), ours[0].trace());

  // A constant block cannot be asked for.
  EXPECT_THROW(TangentCovariances(&problem, {offset}, 1, &ours), Error);
}

TEST(TangentCovariancesTest, AnUnobservedDirectionIsRankDeficient) {
  // Gravity factors only: the heading of every knot is free.
  double x[4] = {0, 0, 0, 1};
  double offset[3] = {0, 0, 0};
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold manifold;
  problem.AddParameterBlock(x, 4, &manifold);
  problem.AddParameterBlock(offset, 3);
  problem.SetParameterBlockConstant(offset);
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Gravity, 3, 4, 3>(new Gravity{Eigen::Vector3d::UnitZ(), 1.0}),
      nullptr, x, offset);
  std::vector<Mat3> c;
  EXPECT_FALSE(TangentCovariances(&problem, {x}, 1, &c));
  EXPECT_TRUE(c.empty());
}

}  // namespace
}  // namespace mimu::smoother::internal
