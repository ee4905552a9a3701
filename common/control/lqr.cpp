#include "control/lqr.hpp"

#include <stdexcept>

#include "control/dare.hpp"

namespace flexarm {

LqrResult dlqr(const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::MatrixXd>& B,
               const Eigen::Ref<const Eigen::MatrixXd>& Q,
               const Eigen::Ref<const Eigen::MatrixXd>& R) {
  DareResult d = solveDare(A, B, Q, R);
  return LqrResult{std::move(d.K), std::move(d.P), std::move(d.closed_loop_poles)};
}

KalmanResult kalmanGains(const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& C,
                         const Eigen::Ref<const Eigen::MatrixXd>& Qn,
                         const Eigen::Ref<const Eigen::MatrixXd>& Rn) {
  // Dual DARE: P = A P A^T - A P C^T (C P C^T + Rn)^{-1} C P A^T + Qn.
  DareResult d = solveDare(A.transpose(), C.transpose(), Qn, Rn);
  KalmanResult k;
  k.P = std::move(d.P);
  const Eigen::MatrixXd S = C * k.P * C.transpose() + 0.5 * (Rn + Rn.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("kalmanGains: C P C^T + Rn is not positive definite");
  k.M = llt.solve(C * k.P).transpose();  // P C^T S^{-1}
  k.L = A * k.M;
  k.observer_poles = d.closed_loop_poles;  // eig(A^T - C^T L^T) = eig(A - L C)
  return k;
}

}  // namespace flexarm
