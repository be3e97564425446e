// Marginal covariances of a solved smoother problem, in time linear in the log's length.
//
// The smoother's information matrix H = JᵀJ (J: the robustified Jacobian in the manifold's
// tangent space, as Ceres' solver sees it) is banded: a knot couples only to its neighbours
// and to a few bias segments and global parameters. Only the diagonal blocks of H⁻¹ are
// wanted (one 3×3 per knot orientation). ceres::Covariance finds them column by column of the
// inverse, each a solve with the whole factor, so its cost grows with the square of the
// length (measured on BROAD trial 07 repeated: 1.1 s for 25 000 samples, 4.4 s for 50 000,
// 18.5 s for 100 000).
//
// Selected inversion (Takahashi, Fagan, Chen 1973, "Formation of a sparse bus impedance
// matrix and its application to short circuit study"; the recursion as in Erisman & Tinney
// 1975, CACM 18(3)) computes the entries of Z = H⁻¹ on the sparsity pattern of the Cholesky
// factor only. With H' = P H Pᵀ = L D Lᵀ (L unit lower triangular), Z' = H'⁻¹ satisfies
//     Z' = D⁻¹ L⁻¹ + (I − Lᵀ) Z',
// and, column i from the last to the first, with S_i the rows of L's column i below i:
//     Z'_ji = − Σ_{k ∈ S_i} L_ki Z'_kj        for j ∈ S_i,
//     Z'_ii = 1/d_i − Σ_{k ∈ S_i} L_ki Z'_ki.
// Every Z'_kj needed has k, j ∈ S_i, and S_i is a clique of the factor's graph, so it lies on
// the pattern of L and was computed before. The cost is Σ_i |S_i|², linear in the length for
// a banded H.
#ifndef MIMU_SMOOTHER_COVARIANCE_H_
#define MIMU_SMOOTHER_COVARIANCE_H_

#include <Eigen/SparseCore>
#include <vector>

#include "core/types.h"

namespace ceres {
class Problem;
}

namespace mimu::smoother::internal {

/// The 3×3 diagonal blocks of H⁻¹ at rows/columns block_start[b] .. block_start[b] + 2, for a
/// symmetric H of which the lower triangle is read (taken by value: pass it with std::move to
/// spare a copy; it is freed once factorised). Returns false (and leaves *blocks empty) when H
/// is not numerically positive definite: a pivot of its LDLᵀ factor is not above 1e-14 of H's
/// largest diagonal entry (a gauge freedom or an unobserved parameter). That is a test of the
/// pivots, not of the condition number: factorising H = JᵀJ squares J's condition number, so
/// on a nearly singular problem the result is less accurate than a QR of J (measured: 2.6e-4
/// relative with an accelerometer bias of prior std 1e3 m/s² on a 10 s static log; ≤ 6e-9 on
/// every smoother configuration and simulated or BROAD log tried).
bool SparseInverseDiagonalBlocks(Eigen::SparseMatrix<double> H, const std::vector<int>& block_start,
                                 std::vector<Mat3>* blocks);

/// The marginal covariance, in the tangent space of its manifold, of each parameter block in
/// `blocks` (each of tangent size 3) of a problem at its solution: the diagonal blocks of
/// (JᵀJ)⁻¹ over all parameter blocks that are not constant, J evaluated by Ceres with the loss
/// functions applied (what ceres::Covariance computes, by a linear-time route). Returns false
/// when the problem is rank-deficient.
bool TangentCovariances(ceres::Problem* problem, const std::vector<double*>& blocks,
                        int num_threads, std::vector<Mat3>* covariances);

}  // namespace mimu::smoother::internal

#endif  // MIMU_SMOOTHER_COVARIANCE_H_
