// Selected inversion of the smoother's information matrix; see covariance.h for the method.
#include "smoother/covariance.h"

#include <ceres/ceres.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <unordered_map>
#include <utility>

#include "core/error.h"

namespace mimu::smoother::internal {

using SpMat = Eigen::SparseMatrix<double>;

bool SparseInverseDiagonalBlocks(SpMat H, const std::vector<int>& block_start,
                                 std::vector<Mat3>* blocks) {
  blocks->clear();
  const int n = static_cast<int>(H.rows());
  if (H.cols() != n) throw Error("SparseInverseDiagonalBlocks: the matrix is not square");
  for (int s : block_start) {
    if (s < 0 || s + 3 > n) {
      throw Error("SparseInverseDiagonalBlocks: block at " + std::to_string(s) + " outside the " +
                  std::to_string(n) + " rows");
    }
  }
  if (block_start.empty()) return true;
  // Each wanted 3×3 block must lie on the factor's pattern, on which the inverse is computed:
  // its lower-triangle entries are put on H's pattern (an explicit zero where H has no entry;
  // in the smoother every block is a parameter block, already dense in H).
  for (int s : block_start) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b <= a; ++b) H.coeffRef(s + a, s + b) += 0.0;
  }
  H.makeCompressed();
  const double max_diag = H.diagonal().cwiseAbs().maxCoeff();

  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt(H);
  H = SpMat();  // not needed any more: free it before the inversion's storage
  if (ldlt.info() != Eigen::Success) return false;
  const VecX d = ldlt.vectorD();
  for (int i = 0; i < n; ++i) {
    if (!(d[i] > 1e-14 * max_diag)) return false;
  }
  const SpMat& L = ldlt.matrixL().nestedExpression();  // strictly lower part, unit diagonal
  const int* Lp = L.outerIndexPtr();
  const int* Li = L.innerIndexPtr();
  const double* Lx = L.valuePtr();
  const int* Lnz = L.innerNonZeroPtr();  // null when compressed
  auto col_end = [&](int c) { return Lnz ? Lp[c] + Lnz[c] : Lp[c + 1]; };
  const auto& perm = ldlt.permutationP().indices();
  // The recursion's merge walks rely on each column's rows being strictly increasing and below
  // the diagonal (how Eigen's up-looking factorisation stores them) and on a full permutation.
  if (L.rows() != n || perm.size() != n) {
    throw Error("SparseInverseDiagonalBlocks: unexpected factor layout (size)");
  }
  for (int c = 0; c < n; ++c) {
    for (int q = Lp[c], prev = c; q < col_end(c); prev = Li[q], ++q) {
      if (Li[q] <= prev) throw Error("SparseInverseDiagonalBlocks: unexpected factor layout");
    }
  }

  // Z' on the pattern of L (same positions) and its diagonal. Rows within a column are in
  // increasing order (the factorisation appends row k to each column it touches, k rising).
  std::vector<double> Zx(static_cast<size_t>(Lp[n]), 0.0);
  std::vector<double> Zd(n, 0.0);
  std::vector<double> acc;
  for (int i = n - 1; i >= 0; --i) {
    const int s0 = Lp[i], m = col_end(i) - s0;  // S_i = Li[s0 .. s0 + m)
    acc.assign(m, 0.0);
    for (int ia = 0; ia < m; ++ia) {
      const int a = Li[s0 + ia];
      const double la = Lx[s0 + ia];
      acc[ia] += la * Zd[a];
      // Entries (r, a) of column a with r ∈ S_i, r > a: Z'_ra contributes to row r's sum (as
      // k = a) and to row a's (as k = r).
      int ib = ia + 1;
      for (int q = Lp[a], qe = col_end(a); q < qe && ib < m; ++q) {
        const int r = Li[q];
        while (ib < m && Li[s0 + ib] < r) ++ib;
        if (ib < m && Li[s0 + ib] == r) {
          const double z = Zx[q];
          acc[ib] += la * z;
          acc[ia] += Lx[s0 + ib] * z;
        }
      }
    }
    double zii = 1.0 / d[i];
    for (int ia = 0; ia < m; ++ia) {
      Zx[s0 + ia] = -acc[ia];
      zii -= Lx[s0 + ia] * Zx[s0 + ia];
    }
    Zd[i] = zii;
  }

  // Read the blocks back through the permutation: original index o sits at P(o).
  auto z_at = [&](int pa, int pb) {
    if (pa == pb) return Zd[pa];
    const int lo = std::min(pa, pb), hi = std::max(pa, pb);
    const int* first = Li + Lp[lo];
    const int* last = Li + col_end(lo);
    const int* it = std::lower_bound(first, last, hi);
    if (it == last || *it != hi) {
      throw Error("SparseInverseDiagonalBlocks: block entry not on the factor's pattern");
    }
    return Zx[static_cast<size_t>(it - Li)];
  };
  blocks->resize(block_start.size());
  for (size_t b = 0; b < block_start.size(); ++b) {
    int p[3];
    for (int a = 0; a < 3; ++a) p[a] = perm[block_start[b] + a];
    Mat3& C = (*blocks)[b];
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) C(a, c) = z_at(p[a], p[c]);
  }
  return true;
}

bool TangentCovariances(ceres::Problem* problem, const std::vector<double*>& blocks,
                        int num_threads, std::vector<Mat3>* covariances) {
  covariances->clear();
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  ceres::Problem::EvaluateOptions eo;
  eo.num_threads = num_threads;
  std::unordered_map<const double*, int> column;
  int cols = 0;
  for (double* b : all) {
    if (problem->IsParameterBlockConstant(b)) continue;
    eo.parameter_blocks.push_back(b);
    column[b] = cols;
    cols += problem->ParameterBlockTangentSize(b);
  }
  std::vector<int> starts;
  starts.reserve(blocks.size());
  for (double* b : blocks) {
    const auto it = column.find(b);
    if (it == column.end() || problem->ParameterBlockTangentSize(b) != 3) {
      throw Error(
          "TangentCovariances: a requested block is constant, unknown or not of "
          "tangent size 3");
    }
    starts.push_back(it->second);
  }
  SpMat H;
  {
    ceres::CRSMatrix J;
    double cost = 0.0;
    if (!problem->Evaluate(eo, &cost, nullptr, nullptr, &J)) return false;
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> Jm(
        J.num_rows, J.num_cols, static_cast<int>(J.values.size()), J.rows.data(), J.cols.data(),
        J.values.data());
    H = SpMat(Jm.transpose() * Jm);
  }
  return SparseInverseDiagonalBlocks(std::move(H), starts, covariances);
}

}  // namespace mimu::smoother::internal
