#include "ilc/riccati_ilc.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

using Eigen::Index;
using Eigen::Map;
using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd weightVector(const VectorXd& w, Index size, double fill, const char* name) {
  if (w.size() == 0) return VectorXd::Constant(size, fill);
  if (w.size() != size) {
    std::ostringstream msg;
    msg << "RiccatiIlc: " << name << " has " << w.size() << " entries, expected " << size;
    throw std::invalid_argument(msg.str());
  }
  for (Index i = 0; i < size; ++i) {
    if (!std::isfinite(w(i)) || w(i) < 0.0) {
      std::ostringstream msg;
      msg << "RiccatiIlc: " << name << "[" << i << "] must be finite and >= 0, got " << w(i);
      throw std::invalid_argument(msg.str());
    }
  }
  return w;
}

// The arm's case, n = 8 states, one input and one output: the sweeps of solveIncrement with
// fixed-size Eigen types (no temporaries, the 8 x 8 products unrolled) over the same stored
// K_t (a row of n per sample) and sqrt(S_t). The increment's c_t is wu_t x_t (the update:
// x = U(k), out = U(k) + v) or -x_t (solveNormal: out = v). w_t is kept in `out` between
// the sweeps, so that no other array of N is needed.
constexpr int kArmStates = 8;

struct SisoSweep {
  using Vec = Eigen::Matrix<double, kArmStates, 1>;
  using Mat = Eigen::Matrix<double, kArmStates, kArmStates>;

  // M x as a balanced sum of the columns times x(k): three additions deep instead of a chain
  // of eight (the sweeps are recursions, so their time per sample is this latency).
  static Vec times(const Mat& M, const Vec& x) {
    return ((M.col(0) * x(0) + M.col(1) * x(1)) + (M.col(2) * x(2) + M.col(3) * x(3))) +
           ((M.col(4) * x(4) + M.col(5) * x(5)) + (M.col(6) * x(6) + M.col(7) * x(7)));
  }

  Mat A, At;
  Vec B, Ctt;  // B and Ct^T
  double Dt = 0.0;
  const double* K = nullptr;      // N rows of n
  const double* lchol = nullptr;  // N entries sqrt(S_t)
  const double* we = nullptr;
  const double* wu = nullptr;
  Index N = 0;

  template <bool kUpdate>
  void run(const double* x, const double* e, double* out) const {
    // Backward: g_t = -Dt we_t e_t + c_t + B's_{t+1}, w_t = g_t / S_t,
    //           s_t = -Ct' we_t e_t + A's_{t+1} - K_t' g_t.
    Vec s = Vec::Zero(), s_next;
    for (Index t = N - 1; t >= 0; --t) {
      const Map<const Vec> Kt(K + t * kArmStates);
      const double wee = e != nullptr ? we[t] * e[t] : 0.0;
      const double c = kUpdate ? wu[t] * x[t] : -x[t];
      const double g = B.dot(s) + c - Dt * wee;
      s_next = times(At, s);
      s_next -= Ctt * wee + Kt * g;
      s = s_next;
      out[t] = g / (lchol[t] * lchol[t]);
    }
    // Forward: v_t = -K_t z_t - w_t, z_{t+1} = A z_t + B v_t.
    Vec z = Vec::Zero(), z_next;
    for (Index t = 0; t < N; ++t) {
      const Map<const Vec> Kt(K + t * kArmStates);
      const double v = -Kt.dot(z) - out[t];
      z_next = times(A, z);
      z_next += B * v;
      z = z_next;
      out[t] = kUpdate ? x[t] + v : v;
    }
  }
};

}  // namespace

RiccatiIlc::RiccatiIlc(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                       const Eigen::Ref<const MatrixXd>& C, int N, const IlcWeights& weights) {
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  if (n < 1 || A.cols() != n || B.rows() != n || m < 1 || C.cols() != n || p < 1 || N < 1) {
    std::ostringstream msg;
    msg << "RiccatiIlc: need A n x n, B n x m, C p x n (n, m, p >= 1) and N >= 1; got A "
        << A.rows() << "x" << A.cols() << ", B " << B.rows() << "x" << B.cols() << ", C "
        << C.rows() << "x" << C.cols() << ", N " << N;
    throw std::invalid_argument(msg.str());
  }
  if (!A.allFinite() || !B.allFinite() || !C.allFinite())
    throw std::invalid_argument("RiccatiIlc: A, B or C has non-finite entries");
  if (!std::isfinite(weights.lambda) || weights.lambda < 0.0) {
    std::ostringstream msg;
    msg << "RiccatiIlc: lambda must be finite and >= 0, got " << weights.lambda;
    throw std::invalid_argument(msg.str());
  }
  if (weights.wu.size() == 0 && (!std::isfinite(weights.rho) || weights.rho < 0.0)) {
    std::ostringstream msg;
    msg << "RiccatiIlc: rho must be finite and >= 0, got " << weights.rho;
    throw std::invalid_argument(msg.str());
  }
  n_ = static_cast<int>(n);
  m_ = static_cast<int>(m);
  p_ = static_cast<int>(p);
  N_ = N;
  lambda_ = weights.lambda;
  we_ = weightVector(weights.we, N * p, 1.0, "we");
  wu_ = weightVector(weights.wu, N * m, weights.rho, "wu");
  if (lambda_ == 0.0 && wu_.minCoeff() <= 0.0) {
    Index i = 0;
    wu_.minCoeff(&i);
    std::ostringstream msg;
    msg << "RiccatiIlc: lambda = 0 needs every wu > 0 (Tu^T We Tu alone is singular), got wu["
        << i << "] = " << wu_(i);
    throw std::invalid_argument(msg.str());
  }
  A_ = A;
  B_ = B;
  At_ = A.transpose();
  Bt_ = B.transpose();
  Ct_ = C * A;
  Dt_ = C * B;

  K_.assign(static_cast<std::size_t>(N) * m * n, 0.0);
  Lchol_.assign(static_cast<std::size_t>(N) * m * m, 0.0);
  MatrixXd P = MatrixXd::Zero(n, n), BtP(m, n), S(m, m), M(m, n), PA(n, n);
  MatrixXd WeCt(p, n), WeDt(p, m);
  Eigen::LLT<MatrixXd> llt(m);
  for (int t = N - 1; t >= 0; --t) {
    const auto we = we_.segment(static_cast<Index>(t) * p, p).asDiagonal();
    WeCt.noalias() = we * Ct_;
    WeDt.noalias() = we * Dt_;
    BtP.noalias() = Bt_ * P;
    PA.noalias() = P * A_;
    // S_t = Dt'We Dt + Wu + lambda I + B'P B,  M_t = Dt'We Ct + B'P A
    S.noalias() = Dt_.transpose() * WeDt;
    S.noalias() += BtP * B_;
    S.diagonal() += wu_.segment(static_cast<Index>(t) * m, m);
    S.diagonal().array() += lambda_;
    M.noalias() = Dt_.transpose() * WeCt;
    M.noalias() += BtP * A_;
    llt.compute(S);
    if (llt.info() != Eigen::Success || !M.allFinite()) {
      std::ostringstream msg;
      msg << "RiccatiIlc: S_" << t << " = Dt'We Dt + Wu + lambda I + B'P B is not positive "
          << "definite (S(0,0) = " << S(0, 0) << ")";
      throw std::runtime_error(msg.str());
    }
    Map<MatrixXd> K(K_.data() + static_cast<std::size_t>(t) * m * n, m, n);
    K = llt.solve(M);
    Map<MatrixXd>(Lchol_.data() + static_cast<std::size_t>(t) * m * m, m, m) = llt.matrixL();
    // P_t = Ct'We Ct + A'P A - M'K, kept symmetric.
    MatrixXd Pn = Ct_.transpose() * WeCt;
    Pn.noalias() += At_ * PA;
    Pn.noalias() -= M.transpose() * K;
    P = 0.5 * (Pn + Pn.transpose());
  }
}

void RiccatiIlc::solveIncrement(const double* e, const double* c, double* v) const {
  const Index n = n_, m = m_, p = p_;
  std::vector<double> w(static_cast<std::size_t>(N_) * m);
  VectorXd s = VectorXd::Zero(n), s_next(n), g(m), wee(p);
  // Backward: g_t = -Dt'We e_t + c_t + B's_{t+1}, w_t = S_t^{-1} g_t,
  //           s_t = -Ct'We e_t + A's_{t+1} - K_t'g_t.
  for (int t = N_ - 1; t >= 0; --t) {
    const std::size_t ti = static_cast<std::size_t>(t);
    const Map<const MatrixXd> K(K_.data() + ti * m * n, m, n);
    const Map<const MatrixXd> L(Lchol_.data() + ti * m * m, m, m);
    g.noalias() = Bt_ * s;
    g += Map<const VectorXd>(c + ti * m, m);
    s_next.noalias() = At_ * s;
    if (e != nullptr) {
      wee = we_.segment(static_cast<Index>(ti * p), p).cwiseProduct(
          Map<const VectorXd>(e + ti * p, p));
      g.noalias() -= Dt_.transpose() * wee;
      s_next.noalias() -= Ct_.transpose() * wee;
    }
    s_next.noalias() -= K.transpose() * g;
    Map<VectorXd> wt(w.data() + ti * m, m);
    wt = L.triangularView<Eigen::Lower>().solve(g);
    L.transpose().triangularView<Eigen::Upper>().solveInPlace(wt);
    s = s_next;
  }
  // Forward: v_t = -K_t z_t - w_t, z_{t+1} = A z_t + B v_t.
  VectorXd z = VectorXd::Zero(n), z_next(n);
  for (int t = 0; t < N_; ++t) {
    const std::size_t ti = static_cast<std::size_t>(t);
    const Map<const MatrixXd> K(K_.data() + ti * m * n, m, n);
    Map<VectorXd> vt(v + ti * m, m);
    vt.noalias() = -(K * z);
    vt -= Map<const VectorXd>(w.data() + ti * m, m);
    z_next.noalias() = A_ * z;
    z_next.noalias() += B_ * vt;
    z = z_next;
  }
}

template <bool kUpdate>
void RiccatiIlc::sweepArm(const double* x, const double* e, double* out) const {
  SisoSweep sweep;
  sweep.A = A_;
  sweep.At = At_;
  sweep.B = B_;
  sweep.Ctt = Ct_.transpose();
  sweep.Dt = Dt_(0, 0);
  sweep.K = K_.data();
  sweep.lchol = Lchol_.data();
  sweep.we = we_.data();
  sweep.wu = wu_.data();
  sweep.N = N_;
  sweep.run<kUpdate>(x, e, out);
}

VectorXd RiccatiIlc::update(const Eigen::Ref<const VectorXd>& U,
                            const Eigen::Ref<const VectorXd>& E) const {
  const Index nu = static_cast<Index>(N_) * m_, ne = static_cast<Index>(N_) * p_;
  if (U.size() != nu || E.size() != ne) return VectorXd();
  VectorXd out(nu);  // Ref<const VectorXd> is contiguous (inner stride 1)
  if (armCase()) {
    sweepArm<true>(U.data(), E.data(), out.data());
    return out;
  }
  const VectorXd c = wu_.cwiseProduct(U);
  solveIncrement(E.data(), c.data(), out.data());
  out += U;
  return out;
}

VectorXd RiccatiIlc::solveNormal(const Eigen::Ref<const VectorXd>& b) const {
  const Index nu = static_cast<Index>(N_) * m_;
  if (b.size() != nu) return VectorXd();
  VectorXd x(nu);
  if (armCase()) {
    sweepArm<false>(b.data(), nullptr, x.data());
    return x;
  }
  const VectorXd c = -b;
  solveIncrement(nullptr, c.data(), x.data());
  return x;
}

VectorXd RiccatiIlc::applyTu(const Eigen::Ref<const VectorXd>& x) const {
  const Index nu = static_cast<Index>(N_) * m_;
  if (x.size() != nu) return VectorXd();
  VectorXd y(static_cast<Index>(N_) * p_);
  if (armCase()) {  // y(t) = Ct z + Dt x(t), z <- A z + B x(t), fixed-size
    using Vec = SisoSweep::Vec;
    const SisoSweep::Mat A = A_;
    const Vec B = B_, Ctt = Ct_.transpose();
    const double Dt = Dt_(0, 0);
    Vec z = Vec::Zero(), z_next;
    for (Index t = 0; t < N_; ++t) {
      y(t) = Ctt.dot(z) + Dt * x(t);
      z_next = SisoSweep::times(A, z);
      z_next += B * x(t);
      z = z_next;
    }
    return y;
  }
  VectorXd z = VectorXd::Zero(n_), z_next(n_);
  for (int t = 0; t < N_; ++t) {
    const auto xt = x.segment(static_cast<Index>(t) * m_, m_);
    auto yt = y.segment(static_cast<Index>(t) * p_, p_);
    yt.noalias() = Ct_ * z;
    yt.noalias() += Dt_ * xt;
    z_next.noalias() = A_ * z;
    z_next.noalias() += B_ * xt;
    z = z_next;
  }
  return y;
}

void RiccatiIlc::updateAdjoint(const Eigen::Ref<const VectorXd>& y, VectorXd& qt_y,
                               VectorXd& rt_y) const {
  const VectorXd x = solveNormal(y);
  if (x.size() == 0) {
    qt_y.resize(0);
    rt_y.resize(0);
    return;
  }
  qt_y = y - wu_.cwiseProduct(x);         // A1 A2^{-1} y = (A2 - Wu) x
  rt_y = we_.cwiseProduct(applyTu(x));    // We Tu A2^{-1} y
}

MatrixXd RiccatiIlc::gain(int t) const {
  if (t < 0 || t >= N_) return MatrixXd();
  return Map<const MatrixXd>(K_.data() + static_cast<std::size_t>(t) * m_ * n_, m_, n_);
}

MatrixXd RiccatiIlc::curvature(int t) const {
  if (t < 0 || t >= N_) return MatrixXd();
  const Map<const MatrixXd> L(Lchol_.data() + static_cast<std::size_t>(t) * m_ * m_, m_, m_);
  return L * L.transpose();
}

std::size_t RiccatiIlc::memoryBytes() const noexcept {
  return sizeof(double) * (K_.size() + Lchol_.size() + static_cast<std::size_t>(we_.size()) +
                           static_cast<std::size_t>(wu_.size()));
}

}  // namespace flexarm
