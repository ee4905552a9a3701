#include "control/dare.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

void checkSizes(const Eigen::Ref<const Eigen::MatrixXd>& A,
                const Eigen::Ref<const Eigen::MatrixXd>& B,
                const Eigen::Ref<const Eigen::MatrixXd>& Q,
                const Eigen::Ref<const Eigen::MatrixXd>& R) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (n == 0 || A.cols() != n || B.rows() != n || m == 0 || Q.rows() != n || Q.cols() != n ||
      R.rows() != m || R.cols() != m) {
    std::ostringstream msg;
    msg << "solveDare: expected A n x n, B n x m, Q n x n, R m x m; got A " << A.rows() << "x"
        << A.cols() << ", B " << B.rows() << "x" << B.cols() << ", Q " << Q.rows() << "x"
        << Q.cols() << ", R " << R.rows() << "x" << R.cols();
    throw std::invalid_argument(msg.str());
  }
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite())
    throw std::invalid_argument("solveDare: an entry of A, B, Q or R is not finite");
}

}  // namespace

double dareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& P) {
  const Eigen::MatrixXd S = R + B.transpose() * P * B;
  const Eigen::MatrixXd BtPA = B.transpose() * P * A;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd rhs = A.transpose() * P * A - BtPA.transpose() * ldlt.solve(BtPA) + Q;
  return (P - rhs).norm();
}

DareResult solveDare(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R) {
  checkSizes(A, B, Q, R);
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd Rs = 0.5 * (R + R.transpose());
  Eigen::LLT<Eigen::MatrixXd> rllt(Rs);
  if (rllt.info() != Eigen::Success) {
    std::ostringstream msg;
    msg << "solveDare: R must be positive definite, got R =\n" << R;
    throw std::invalid_argument(msg.str());
  }

  // SDA: A0 = A, G0 = B R^{-1} B^T, H0 = Q;
  //   W = I + G H,  A+ = A W^{-1} A,  G+ = G + A W^{-1} G A^T,  H+ = H + A^T H W^{-1} A.
  // H -> P quadratically, A -> 0 when a stabilising solution exists.
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * rllt.solve(B.transpose());
  Gk = 0.5 * (Gk + Gk.transpose());
  Eigen::MatrixXd Hk = 0.5 * (Q + Q.transpose());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  constexpr int kMaxIterations = 100;
  int it = 0;
  bool converged = false;
  for (; it < kMaxIterations; ++it) {
    Eigen::FullPivLU<Eigen::MatrixXd> lu(I + Gk * Hk);
    if (!lu.isInvertible())
      throw std::runtime_error("solveDare: I + G H became singular in the doubling iteration");
    const Eigen::MatrixXd WinvA = lu.solve(Ak);
    const Eigen::MatrixXd WinvG = lu.solve(Gk);
    const Eigen::MatrixXd Hn = Hk + Ak.transpose() * Hk * WinvA;
    Gk = Gk + Ak * WinvG * Ak.transpose();
    Ak = Ak * WinvA;
    Gk = 0.5 * (Gk + Gk.transpose());
    const Eigen::MatrixXd Hs = 0.5 * (Hn + Hn.transpose());
    const double change = (Hs - Hk).norm();
    Hk = Hs;
    if (!Hk.allFinite()) break;
    if (change <= 1e-14 * std::max(1.0, Hk.norm())) {
      converged = true;
      ++it;
      break;
    }
  }
  if (!converged) {
    std::ostringstream msg;
    msg << "solveDare: no convergence after " << it
        << " doubling steps (no stabilising solution?)";
    throw std::runtime_error(msg.str());
  }

  DareResult res;
  res.P = Hk;
  res.iterations = it;
  const Eigen::MatrixXd S = Rs + B.transpose() * Hk * B;
  Eigen::LLT<Eigen::MatrixXd> sllt(S);
  if (sllt.info() != Eigen::Success)
    throw std::runtime_error("solveDare: R + B^T P B is not positive definite");
  res.K = sllt.solve(B.transpose() * Hk * A);
  res.residual = dareResidual(A, B, Q, Rs, Hk) / std::max(1.0, Hk.norm());
  if (!(res.residual <= 1e-8)) {
    std::ostringstream msg;
    msg << "solveDare: Riccati residual " << res.residual << " exceeds 1e-8";
    throw std::runtime_error(msg.str());
  }
  Eigen::EigenSolver<Eigen::MatrixXd> es(A - B * res.K, /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success)
    throw std::runtime_error("solveDare: eigenvalues of A - B K did not converge");
  res.closed_loop_poles = es.eigenvalues();
  const double radius = res.closed_loop_poles.cwiseAbs().maxCoeff();
  if (!(radius < 1.0)) {
    std::ostringstream msg;
    msg << "solveDare: A - B K has spectral radius " << radius
        << " >= 1: no stabilising solution";
    throw std::runtime_error(msg.str());
  }
  return res;
}

}  // namespace flexarm
