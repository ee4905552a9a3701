#include "ilc/trial_channel.hpp"

#include <sstream>
#include <stdexcept>

namespace flexarm {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

TrialChannel::TrialChannel(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& Bu,
                           const Eigen::Ref<const MatrixXd>& Br, const Eigen::Ref<const MatrixXd>& C,
                           int N) {
  const Index n = A.rows();
  if (n < 1 || A.cols() != n || Bu.rows() != n || Bu.cols() < 1 ||
      (Br.cols() > 0 && Br.rows() != n) || C.cols() != n || C.rows() < 1 || N < 1) {
    std::ostringstream msg;
    msg << "TrialChannel: need A n x n, Bu n x m, Br n x q, C p x n (n, m, p >= 1), N >= 1; got A "
        << A.rows() << "x" << A.cols() << ", Bu " << Bu.rows() << "x" << Bu.cols() << ", Br "
        << Br.rows() << "x" << Br.cols() << ", C " << C.rows() << "x" << C.cols() << ", N " << N;
    throw std::invalid_argument(msg.str());
  }
  if (!A.allFinite() || !Bu.allFinite() || !Br.allFinite() || !C.allFinite())
    throw std::invalid_argument("TrialChannel: A, Bu, Br or C has non-finite entries");
  A_ = A;
  Bu_ = Bu;
  Br_ = Br.cols() > 0 ? MatrixXd(Br) : MatrixXd(n, 0);
  C_ = C;
  At_ = A.transpose();
  But_ = Bu.transpose();
  Ct_ = C.transpose();
  N_ = N;
}

TrialChannel TrialChannel::fromClosedLoop(const ClosedLoop& cl,
                                          const Eigen::Ref<const Eigen::RowVectorXd>& C, int N) {
  if (C.size() != cl.A.rows()) {
    std::ostringstream msg;
    msg << "TrialChannel::fromClosedLoop: output row has " << C.size()
        << " entries, the closed loop " << cl.A.rows() << " states";
    throw std::invalid_argument(msg.str());
  }
  return TrialChannel(cl.A, cl.B_ilc, cl.B_ref, C, N);
}

VectorXd TrialChannel::simulate(const MatrixXd& B, const Eigen::Ref<const VectorXd>& x) const {
  const Index n = A_.rows(), m = B.cols(), p = C_.rows();
  VectorXd y(static_cast<Index>(N_) * p);
  VectorXd z = VectorXd::Zero(n), z_next(n);
  for (Index t = 0; t < N_; ++t) {
    // z(t+1) = A z(t) + B x(t);  y(t+1) = C z(t+1) is entry block t.
    z_next.noalias() = A_ * z;
    z_next.noalias() += B * x.segment(t * m, m);
    z = z_next;
    y.segment(t * p, p).noalias() = C_ * z;
  }
  return y;
}

VectorXd TrialChannel::applyTu(const Eigen::Ref<const VectorXd>& x) const {
  if (x.size() != static_cast<Index>(N_) * Bu_.cols()) return VectorXd();
  return simulate(Bu_, x);
}

VectorXd TrialChannel::applyTr(const Eigen::Ref<const VectorXd>& r) const {
  if (Br_.cols() == 0 || r.size() != static_cast<Index>(N_) * Br_.cols()) return VectorXd();
  return simulate(Br_, r);
}

VectorXd TrialChannel::applyTuTranspose(const Eigen::Ref<const VectorXd>& y) const {
  const Index n = A_.rows(), m = Bu_.cols(), p = C_.rows();
  if (y.size() != static_cast<Index>(N_) * p) return VectorXd();
  VectorXd x(static_cast<Index>(N_) * m);
  VectorXd q = VectorXd::Zero(n), q_next(n);
  for (Index j = N_ - 1; j >= 0; --j) {
    // q(j) = C'y(j) + A'q(j+1);  (Tu^T y)(j) = Bu'q(j).
    q_next.noalias() = At_ * q;
    q_next.noalias() += Ct_ * y.segment(j * p, p);
    q = q_next;
    x.segment(j * m, m).noalias() = But_ * q;
  }
  return x;
}

}  // namespace flexarm
