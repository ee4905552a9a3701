#include "ilc/constrained_ilc.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace flexarm {
namespace {

using Eigen::Index;
using Eigen::VectorXd;

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("ConstrainedIlc: " + what);
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// (D x)(t) = x(t) - x(t-1), x(-1) = 0.
VectorXd difference(const VectorXd& x) {
  VectorXd d(x.size());
  double prev = 0.0;
  for (Index t = 0; t < x.size(); ++t) {
    d(t) = x(t) - prev;
    prev = x(t);
  }
  return d;
}

// The bounds of the constraint rows: [0, N) the applied input, [N, 2N) its steps, [2N, 3N)
// the feed-forward itself.
struct RowLimits {
  Index N;
  double u, du, ilc;
  double operator()(Index i) const { return i < N ? u : (i < 2 * N ? du : ilc); }
};

// Σ l_i |y_i| - y_i v_i: the duality gap of the box constraints v in [-l, l].
double dualityGap(const VectorXd& y, const VectorXd& v, const RowLimits& l) {
  double gap = 0.0;
  for (Index i = 0; i < y.size(); ++i) gap += l(i) * std::abs(y(i)) - y(i) * v(i);
  return gap;
}

double largestViolation(const VectorXd& v, const RowLimits& l) {
  double worst = 0.0;
  for (Index i = 0; i < v.size(); ++i) worst = std::max(worst, std::abs(v(i)) - l(i));
  return worst;
}

}  // namespace

ConstrainedIlc::ConstrainedIlc(std::shared_ptr<const RiccatiIlc> criterion,
                               AppliedInputModel applied, const ActuatorLimits& limits,
                               const ConstrainedIlcSettings& settings)
    : criterion_(std::move(criterion)),
      applied_(std::move(applied)),
      limits_(limits),
      settings_(settings) {
  if (!criterion_) bad("the criterion (RiccatiIlc) is null");
  if (criterion_->inputs() != 1 || criterion_->outputs() != 1)
    bad("the criterion has " + std::to_string(criterion_->inputs()) + " inputs and " +
        std::to_string(criterion_->outputs()) + " outputs per sample, expected 1 and 1");
  N_ = criterion_->samples();
  const Index n = applied_.A.rows();
  if (n < 1 || applied_.A.cols() != n || applied_.B.size() != n || applied_.C.size() != n)
    bad("the applied-input model needs A n x n, B n, C 1 x n (n >= 1); got A " +
        std::to_string(applied_.A.rows()) + "x" + std::to_string(applied_.A.cols()) + ", B " +
        std::to_string(applied_.B.size()) + ", C " + std::to_string(applied_.C.size()));
  if (applied_.offset.size() != N_)
    bad("the applied-input offset has " + std::to_string(applied_.offset.size()) +
        " entries, expected N = " + std::to_string(N_));
  if (!applied_.A.allFinite() || !applied_.B.allFinite() || !applied_.C.allFinite() ||
      !applied_.offset.allFinite())
    bad("the applied-input model has non-finite entries");
  if (!std::isfinite(limits_.u_max) || limits_.u_max <= 0.0)
    bad("u_max = " + num(limits_.u_max) + ": must be finite and > 0");
  if (!std::isfinite(limits_.du_max) || limits_.du_max <= 0.0)
    bad("du_max = " + num(limits_.du_max) + ": must be finite and > 0");
  if (!std::isfinite(limits_.ilc_max) || limits_.ilc_max < 0.0)
    bad("ilc_max = " + num(limits_.ilc_max) + ": must be finite and >= 0 (0: u_max)");
  if (!std::isfinite(settings_.margin) || settings_.margin < 0.0 || settings_.margin >= 0.5)
    bad("margin = " + num(settings_.margin) + ": must be in [0, 0.5)");
  if (settings_.max_iterations < 1)
    bad("max_iterations = " + std::to_string(settings_.max_iterations) + ": must be >= 1");
  if (!std::isfinite(settings_.tolerance) || settings_.tolerance <= 0.0 ||
      settings_.tolerance > 0.1)
    bad("tolerance = " + num(settings_.tolerance) + ": must be in (0, 0.1]");
  At_ = applied_.A.transpose();
  u_lim_ = (1.0 - settings_.margin) * limits_.u_max;
  du_lim_ = (1.0 - settings_.margin) * limits_.du_max;
  ilc_lim_ = (1.0 - settings_.margin) * (limits_.ilc_max > 0.0 ? limits_.ilc_max : limits_.u_max);

  // L = lambda_max(M H^-1 M') by power iteration on the symmetric operator (Rayleigh quotients
  // from below; the factor covers what 100 iterations leave).
  VectorXd y = VectorXd::Ones(3 * static_cast<Index>(N_));
  y /= y.norm();
  double rayleigh = 0.0;
  VectorXd w(y.size()), mty(N_), scratch(N_);
  for (int it = 0; it < 100; ++it) {
    applyMt(y, mty, scratch);
    applyM(criterion_->solveNormal(mty), w);
    rayleigh = y.dot(w);
    const double norm = w.norm();
    if (!std::isfinite(norm) || norm <= 0.0) break;
    y = w / norm;
  }
  if (!std::isfinite(rayleigh) || rayleigh <= 0.0)
    throw std::runtime_error("ConstrainedIlc: the power iteration for lambda_max(M H^-1 M') gave " +
                             num(rayleigh));
  L_ = 1.1 * rayleigh;
}

void ConstrainedIlc::applyTaInto(const double* x, double* out) const {
  VectorXd z = VectorXd::Zero(applied_.A.rows()), z_next(applied_.A.rows());
  for (Index t = 0; t < N_; ++t) {
    out[t] = x[t] + applied_.C.dot(z);
    z_next.noalias() = applied_.A * z;
    z_next += applied_.B * x[t];
    z.swap(z_next);
  }
}

VectorXd ConstrainedIlc::applyTa(const Eigen::Ref<const VectorXd>& x) const {
  if (x.size() != N_) return VectorXd();
  const VectorXd xc = x;  // contiguous, whatever the Ref's stride
  VectorXd out(N_);
  applyTaInto(xc.data(), out.data());
  return out;
}

VectorXd ConstrainedIlc::applyTaTranspose(const Eigen::Ref<const VectorXd>& y) const {
  if (y.size() != N_) return VectorXd();
  VectorXd out(N_);
  // (Ta'y)(j) = y(j) + B'q(j+1),  q(t) = C'y(t) + A'q(t+1),  q(N) = 0.
  VectorXd q = VectorXd::Zero(applied_.A.rows()), q_next(applied_.A.rows());
  for (Index j = N_ - 1; j >= 0; --j) {
    out(j) = y(j) + applied_.B.dot(q);
    q_next.noalias() = At_ * q;
    q_next += applied_.C.transpose() * y(j);
    q.swap(q_next);
  }
  return out;
}

void ConstrainedIlc::applyM(const VectorXd& x, VectorXd& out) const {
  const Index N = N_;
  applyTaInto(x.data(), out.data());
  double prev = 0.0;  // (D Ta x)(t) = (Ta x)(t) - (Ta x)(t-1)
  for (Index t = 0; t < N; ++t) {
    out(N + t) = out(t) - prev;
    prev = out(t);
  }
  out.tail(N) = x;
}

void ConstrainedIlc::applyMt(const VectorXd& y, VectorXd& out, VectorXd& scratch) const {
  const Index N = N_;
  // scratch = y1 + D'y2, (D'y2)(t) = y2(t) - y2(t+1)
  double next = 0.0;
  for (Index t = N - 1; t >= 0; --t) {
    scratch(t) = y(t) + y(N + t) - next;
    next = y(N + t);
  }
  // out = Ta' scratch + y3
  VectorXd q = VectorXd::Zero(applied_.A.rows()), q_next(applied_.A.rows());
  for (Index j = N - 1; j >= 0; --j) {
    out(j) = scratch(j) + applied_.B.dot(q) + y(2 * N + j);
    q_next.noalias() = At_ * q;
    q_next += applied_.C.transpose() * scratch(j);
    q.swap(q_next);
  }
}

ConstrainedIlc::Solution ConstrainedIlc::solve(const TrialData& trial) const {
  Solution out;
  if (trial.U.size() != N_ || trial.E.size() != N_) return out;
  if (trial.applied.size() != 0 && trial.applied.size() != N_) return out;
  const Index N = N_;

  // V(k): the applied input of trial k when the controller applied it as asked.
  const VectorXd TaUk = applyTa(trial.U);
  VectorXd Vk = applied_.offset + TaUk;
  if (trial.applied.size() == N && trial.applied.allFinite()) {
    const double u_top = trial.applied.cwiseAbs().maxCoeff();
    const double du_top = difference(trial.applied).cwiseAbs().maxCoeff();
    if (u_top < limits_.u_max * (1.0 - 1e-9) && du_top < limits_.du_max * (1.0 - 1e-9)) {
      Vk = trial.applied;
      out.measured_base = true;
    }
  }
  // v(U) = c + Ta U;  constraints o + M U in [-l, l].
  const VectorXd c = Vk - TaUk;
  VectorXd o(3 * N);
  o.head(N) = c;
  o.segment(N, N) = difference(c);
  o.tail(N).setZero();

  const VectorXd Ustar = criterion_->update(trial.U, trial.E);
  if (Ustar.size() != N) return out;
  VectorXd v_star(3 * N);
  applyM(Ustar, v_star);
  v_star += o;  // v at y = 0

  // Dual FISTA. P(y) = H^-1 M'y, MP(y) = M P(y); U(y) = U* - P(y), v(y) = v* - MP(y).
  VectorXd y = VectorXd::Zero(3 * N), y_prev = y;
  VectorXd P = VectorXd::Zero(N);
  VectorXd MP = VectorXd::Zero(3 * N), MP_prev = MP;
  double t_k = 1.0;
  VectorXd w(3 * N), v_w(3 * N), y_new(3 * N), MP_new(3 * N), v(3 * N), mty(N), scratch(N);
  VectorXd P_new(N);
  const RowLimits limit{N, u_lim_, du_lim_, ilc_lim_};
  const double scale = std::min({u_lim_, du_lim_, ilc_lim_});
  double violation = largestViolation(v_star, limit);
  double gap = 0.0;
  int it = 0;
  if (violation > settings_.tolerance * scale) {
    for (it = 1; it <= settings_.max_iterations; ++it) {
      const double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t_k * t_k));
      const double beta = (t_k - 1.0) / t_next;
      // The extrapolated point w = y + beta (y - y_prev), and v(w) by linearity.
      w = y + beta * (y - y_prev);
      v_w = v_star - (MP + beta * (MP - MP_prev));
      // Proximal step on sigma (the box's support function): z - Proj(L z) / L.
      y_new = w + v_w / L_;
      for (Index i = 0; i < y_new.size(); ++i) {
        const double l = limit(i);
        y_new(i) -= std::clamp(L_ * y_new(i), -l, l) / L_;
      }
      applyMt(y_new, mty, scratch);
      P_new = criterion_->solveNormal(mty);
      applyM(P_new, MP_new);
      // Adaptive restart (O'Donoghue and Candes): drop the momentum when it points uphill.
      if ((w - y_new).dot(y_new - y) > 0.0) {
        t_k = 1.0;
      } else {
        t_k = t_next;
      }
      y_prev.swap(y);
      y.swap(y_new);
      P.swap(P_new);
      MP_prev.swap(MP);
      MP.swap(MP_new);

      v = v_star - MP;
      violation = largestViolation(v, limit);
      gap = dualityGap(y, v, limit);
      const double cost = 0.5 * y.dot(MP);  // f(U(y)) - f(U*) = 1/2 P'H P
      if (violation <= settings_.tolerance * scale &&
          std::abs(gap) <= settings_.tolerance * cost + 1e-18) {
        out.converged = true;
        break;
      }
    }
    it = std::min(it, settings_.max_iterations);
  } else {
    out.converged = true;
  }
  out.U = Ustar - P;
  out.applied = v_star.head(N) - MP.head(N);
  out.iterations = it;
  out.max_violation = std::max(0.0, violation);
  out.gap = gap;
  for (Index i = 0; i < y.size(); ++i) out.active += y(i) != 0.0 ? 1 : 0;
  return out;
}

VectorXd ConstrainedIlc::next(const TrialData& trial) const { return solve(trial).U; }

std::size_t ConstrainedIlc::memoryBytes() const noexcept {
  return criterion_->memoryBytes() +
         sizeof(double) * static_cast<std::size_t>(applied_.offset.size() + applied_.A.size() +
                                                   applied_.B.size() + applied_.C.size());
}

}  // namespace flexarm
