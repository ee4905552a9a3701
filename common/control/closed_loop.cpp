#include "control/closed_loop.hpp"

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include "model/discretize.hpp"

namespace flexarm {

ClosedLoop composeClosedLoop(const FlexibleJointParams& plant, double T, const LqgDesign& lqg) {
  const FlexibleJointModel cont = flexibleJointModel(plant);
  const DiscreteModel d = c2dZoh(cont.A, cont.B, T);
  const double s = lqg.observer_sees_ilc ? 1.0 : 0.0;
  ClosedLoop cl;
  cl.A = Eigen::MatrixXd::Zero(8, 8);
  cl.A.topLeftCorner(4, 4) = d.Ad;
  cl.A.topRightCorner(4, 4) = -d.Bd * lqg.K;
  cl.A.bottomLeftCorner(4, 4) = lqg.L * cont.C_motor;
  cl.A.bottomRightCorner(4, 4) = lqg.Ad - lqg.Bd * lqg.K - lqg.L * lqg.C;
  const double nr = lqg.Nbar * lqg.r;
  cl.B_ref.resize(8);
  cl.B_ref << d.Bd * nr, lqg.Bd * nr;
  cl.B_ilc.resize(8);
  cl.B_ilc << d.Bd, lqg.Bd * s;
  cl.C_arm = Eigen::RowVectorXd::Zero(8);
  cl.C_arm.head(4) = cont.C_arm;
  cl.C_motor = Eigen::RowVectorXd::Zero(8);
  cl.C_motor.head(4) = cont.C_motor;
  cl.C_arm_acc = Eigen::RowVectorXd::Zero(8);
  cl.C_arm_acc.head(4) = cont.C_arm_acc;
  cl.gear_ratio = plant.r;
  return cl;
}

Eigen::RowVectorXd accelerometerEstimateRow(const ClosedLoop& cl, double r_hat,
                                            double ja_over_k_hat) {
  if (!std::isfinite(r_hat) || r_hat <= 0.0 || !std::isfinite(ja_over_k_hat) ||
      ja_over_k_hat < 0.0) {
    std::ostringstream msg;
    msg << "accelerometerEstimateRow: need r_hat > 0 and Ja/k >= 0, got r_hat = " << r_hat
        << ", Ja/k = " << ja_over_k_hat;
    throw std::invalid_argument(msg.str());
  }
  return cl.C_motor / r_hat - ja_over_k_hat * cl.C_arm_acc;
}

Eigen::VectorXd impulseResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::VectorXd>& B,
                                const Eigen::Ref<const Eigen::RowVectorXd>& C, int N) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.size() != n || C.size() != n || N < 1) {
    std::ostringstream msg;
    msg << "impulseResponse: need A n x n, B n, C 1 x n, N >= 1; got A " << A.rows() << "x"
        << A.cols() << ", B " << B.size() << ", C " << C.size() << ", N " << N;
    throw std::invalid_argument(msg.str());
  }
  Eigen::VectorXd h(N);
  Eigen::VectorXd x = B;  // A^{j-1} B
  for (int j = 0; j < N; ++j) {
    h(j) = C.dot(x);
    x = A * x;
  }
  return h;
}

Eigen::MatrixXd lowerToeplitz(const Eigen::Ref<const Eigen::VectorXd>& h) {
  const Eigen::Index N = h.size();
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(N, N);
  for (Eigen::Index j = 0; j < N; ++j) T.col(j).tail(N - j) = h.head(N - j);
  return T;
}

LiftedChannel liftClosedLoop(const ClosedLoop& cl, const Eigen::Ref<const Eigen::RowVectorXd>& C,
                             int N) {
  if (C.size() != cl.A.rows()) {
    std::ostringstream msg;
    msg << "liftClosedLoop: output row has " << C.size() << " entries, the closed loop "
        << cl.A.rows() << " states";
    throw std::invalid_argument(msg.str());
  }
  return LiftedChannel{lowerToeplitz(impulseResponse(cl.A, cl.B_ilc, C, N)),
                       lowerToeplitz(impulseResponse(cl.A, cl.B_ref, C, N))};
}

Eigen::VectorXd simulateClosedLoop(const ClosedLoop& cl,
                                   const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                   const Eigen::Ref<const Eigen::VectorXd>& ref,
                                   const Eigen::Ref<const Eigen::VectorXd>& u_ilc) {
  const Eigen::Index N = ref.size();
  if (N < 1 || u_ilc.size() != N || C.size() != cl.A.rows()) {
    std::ostringstream msg;
    msg << "simulateClosedLoop: need ref and u_ilc of one length N >= 1 and C of size "
        << cl.A.rows() << "; got " << ref.size() << ", " << u_ilc.size() << ", " << C.size();
    throw std::invalid_argument(msg.str());
  }
  Eigen::VectorXd z = Eigen::VectorXd::Zero(cl.A.rows());
  Eigen::VectorXd y(N);
  for (Eigen::Index t = 0; t < N; ++t) {
    z = cl.A * z + cl.B_ref * ref(t) + cl.B_ilc * u_ilc(t);
    y(t) = C.dot(z);
  }
  return y;
}

Eigen::VectorXcd transferFunctionResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::VectorXd>& B,
                                          const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                          const Eigen::Ref<const Eigen::VectorXd>& w) {
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n || B.size() != n || C.size() != n) {
    std::ostringstream msg;
    msg << "transferFunctionResponse: need A n x n, B n, C 1 x n; got A " << A.rows() << "x"
        << A.cols() << ", B " << B.size() << ", C " << C.size();
    throw std::invalid_argument(msg.str());
  }
  if (!w.allFinite()) throw std::invalid_argument("transferFunctionResponse: w is not finite");
  const Eigen::MatrixXcd Ac = A.cast<std::complex<double>>();
  const Eigen::VectorXcd Bc = B.cast<std::complex<double>>();
  const Eigen::RowVectorXcd Cc = C.cast<std::complex<double>>();
  Eigen::VectorXcd G(w.size());
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const Eigen::MatrixXcd zI = std::polar(1.0, w(i)) * Eigen::MatrixXcd::Identity(n, n);
    const Eigen::FullPivLU<Eigen::MatrixXcd> lu(zI - Ac);
    if (!lu.isInvertible()) {
      std::ostringstream msg;
      msg << "transferFunctionResponse: zI - A is singular at w = " << w(i)
          << " rad (a pole on the unit circle)";
      throw std::runtime_error(msg.str());
    }
    G(i) = (Cc * lu.solve(Bc))(0);
  }
  return G;
}

PlantResponse plantFrequencyResponse(const FlexibleJointParams& plant, double T,
                                     const Eigen::Ref<const Eigen::VectorXd>& w) {
  const FlexibleJointModel cont = flexibleJointModel(plant);
  const DiscreteModel d = c2dZoh(cont.A, cont.B, T);
  return PlantResponse{transferFunctionResponse(d.Ad, d.Bd, cont.C_motor, w),
                       transferFunctionResponse(d.Ad, d.Bd, cont.C_arm, w)};
}

Eigen::VectorXcd ilcChannelResponse(const LqgDesign& lqg,
                                    const Eigen::Ref<const Eigen::VectorXcd>& P_motor,
                                    const Eigen::Ref<const Eigen::VectorXcd>& P_arm,
                                    const Eigen::Ref<const Eigen::VectorXd>& w) {
  if (P_motor.size() != w.size() || P_arm.size() != w.size()) {
    std::ostringstream msg;
    msg << "ilcChannelResponse: P_motor, P_arm and w need one length, got " << P_motor.size()
        << ", " << P_arm.size() << ", " << w.size();
    throw std::invalid_argument(msg.str());
  }
  const Eigen::Matrix4d F = lqg.Ad - lqg.Bd * lqg.K - lqg.L * lqg.C;
  const Eigen::VectorXcd Cy = transferFunctionResponse(F, lqg.L, lqg.K, w);
  const Eigen::VectorXcd Cb = transferFunctionResponse(F, lqg.Bd, lqg.K, w);
  const double s = lqg.observer_sees_ilc ? 1.0 : 0.0;
  Eigen::VectorXcd G(w.size());
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    const std::complex<double> den = 1.0 + Cy(i) * P_motor(i);
    if (std::abs(den) == 0.0) {
      std::ostringstream msg;
      msg << "ilcChannelResponse: 1 + C_y P_motor is 0 at w = " << w(i);
      throw std::runtime_error(msg.str());
    }
    G(i) = std::polar(1.0, w(i)) * P_arm(i) * (1.0 - s * Cb(i)) / den;
  }
  return G;
}

}  // namespace flexarm
