#include "ilc/constrained_ilc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "model/discretize.hpp"
#include "model/flexible_joint.hpp"
#include "random_vector.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The report's set-up (ExperimentConfig defaults = deploy/config/paper.yaml: N = 375), its
// norm-optimal criterion by the Riccati recursion and the no-ILC error of the model E0.
struct PaperSetup {
  ExperimentConfig cfg;
  ExperimentDesign d;
  std::shared_ptr<const RiccatiIlc> criterion;
  VectorXd E0;
};

PaperSetup paperSetup() {
  PaperSetup s;
  s.d = designExperiment(s.cfg);
  s.criterion = std::make_shared<const RiccatiIlc>(s.d.closed_loop.A, s.d.closed_loop.B_ilc,
                                                   s.d.closed_loop.C_arm, s.d.N, s.d.weights);
  const TrialChannel arm = s.d.armChannel();
  s.E0 = s.d.ref_out - arm.applyTr(s.d.ref_in);
  return s;
}

// Ta formed densely from its definition: 1 on the diagonal, C A^(i-1-j) B below.
MatrixXd denseTa(const AppliedInputModel& m, int N) {
  MatrixXd Ta = MatrixXd::Identity(N, N);
  VectorXd x = m.B;  // A^d B
  for (int d = 1; d < N; ++d) {
    const double h = m.C.dot(x);
    for (int j = 0; j + d < N; ++j) Ta(j + d, j) = h;
    x = m.A * x;
  }
  return Ta;
}

// A dense reference: min 1/2 x'Hx - q'x subject to G x <= h by a primal-dual interior-point
// method (Mehrotra's predictor-corrector, Nocedal and Wright, Numerical Optimization, 2nd ed.,
// Algorithm 16.4), every Newton step a Cholesky factorisation of H + G'(Z/S)G. Independent of
// the law's dual first-order method; it converges to the KKT point to rounding.
VectorXd denseQp(const MatrixXd& H, const VectorXd& q, const MatrixXd& G, const VectorXd& h) {
  const Eigen::Index n = H.rows(), m = G.rows();
  VectorXd x = VectorXd::Zero(n);
  VectorXd s = (h - G * x).cwiseMax(1.0);
  VectorXd z = VectorXd::Ones(m);
  for (int it = 0; it < 200; ++it) {
    const VectorXd rd = H * x - q + G.transpose() * z;
    const VectorXd rp = G * x + s - h;
    const double mu = s.dot(z) / static_cast<double>(m);
    if (rd.lpNorm<Eigen::Infinity>() < 1e-13 * (1.0 + q.lpNorm<Eigen::Infinity>()) &&
        rp.lpNorm<Eigen::Infinity>() < 1e-13 * (1.0 + h.lpNorm<Eigen::Infinity>()) && mu < 1e-16)
      break;
    const VectorXd d = z.cwiseQuotient(s);
    const MatrixXd K = H + G.transpose() * d.asDiagonal() * G;
    const Eigen::LLT<MatrixXd> llt(K);
    // Near the solution z/s spans many decades and the factorisation may lose definiteness
    // to rounding: accept a point that already meets looser tests.
    if (llt.info() != Eigen::Success && rd.lpNorm<Eigen::Infinity>() < 1e-10 &&
        rp.lpNorm<Eigen::Infinity>() < 1e-10 && mu < 1e-12)
      break;
    if (llt.info() != Eigen::Success)
      throw std::runtime_error("denseQp: Cholesky failed at iteration " + std::to_string(it) +
                               ", mu " + std::to_string(mu) + ", |rd| " +
                               std::to_string(rd.lpNorm<Eigen::Infinity>()) + ", |rp| " +
                               std::to_string(rp.lpNorm<Eigen::Infinity>()));
    // One Newton direction for the complementarity residual rc = s.z - target.
    auto direction = [&](const VectorXd& rc, VectorXd& dx, VectorXd& ds, VectorXd& dz) {
      const VectorXd t = d.cwiseProduct(rp) - rc.cwiseQuotient(s);
      dx = llt.solve(-rd - G.transpose() * t);
      dz = d.cwiseProduct(G * dx + rp) - rc.cwiseQuotient(s);
      ds = -(rc + s.cwiseProduct(dz)).cwiseQuotient(z);
    };
    auto stepTo = [](const VectorXd& v, const VectorXd& dv) {
      double a = 1.0;
      for (Eigen::Index i = 0; i < v.size(); ++i)
        if (dv(i) < 0.0) a = std::min(a, -v(i) / dv(i));
      return a;
    };
    VectorXd dx, ds, dz;
    direction(s.cwiseProduct(z), dx, ds, dz);  // affine scaling
    const double a_aff = std::min(stepTo(s, ds), stepTo(z, dz));
    const double mu_aff = (s + a_aff * ds).dot(z + a_aff * dz) / static_cast<double>(m);
    const double sigma = std::pow(mu_aff / mu, 3);
    direction(s.cwiseProduct(z) + ds.cwiseProduct(dz) - VectorXd::Constant(m, sigma * mu), dx, ds,
              dz);
    const double a = std::min(1.0, 0.995 * std::min(stepTo(s, ds), stepTo(z, dz)));
    x += a * dx;
    s += a * ds;
    z += a * dz;
  }
  return x;
}

// The law's QP formed densely: H, q = H U*, and the constraints |v| <= u_lim, |D v| <= du_lim,
// |U| <= ilc_lim with v = c + Ta U, c = V(k) - Ta U(k).
VectorXd denseConstrainedUpdate(const PaperSetup& s, const ConstrainedIlc& law, const VectorXd& Uk,
                                const VectorXd& Ek, const VectorXd& Vk) {
  const int N = s.d.N;
  const MatrixXd Tu = liftClosedLoop(s.d.closed_loop, s.d.closed_loop.C_arm, N).Tu;
  const MatrixXd H =
      Tu.transpose() * Tu + (s.cfg.ilc.rho + s.cfg.ilc.lambda) * MatrixXd::Identity(N, N);
  const VectorXd q = Tu.transpose() * (Ek + Tu * Uk) + s.cfg.ilc.lambda * Uk;
  const MatrixXd Ta = denseTa(s.d.applied_input, N);
  MatrixXd D = MatrixXd::Identity(N, N);
  for (int t = 1; t < N; ++t) D(t, t - 1) = -1.0;
  const VectorXd c = Vk - Ta * Uk;
  MatrixXd M(3 * N, N);
  M << Ta, D * Ta, MatrixXd::Identity(N, N);
  VectorXd o(3 * N), l(3 * N);
  o << c, D * c, VectorXd::Zero(N);
  l << VectorXd::Constant(N, law.inputLimit()), VectorXd::Constant(N, law.rateLimit()),
      VectorXd::Constant(N, law.feedForwardLimit());
  MatrixXd G(6 * N, N);
  G << M, -M;
  VectorXd h(6 * N);
  h << l - o, l + o;
  return denseQp(H, q, G, h);
}

double relDiff(const VectorXd& a, const VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / b.lpNorm<Eigen::Infinity>();
}

// The applied-input model against the LQG itself on the model as the plant: u_fb + u_ilc of
// LqgController::step, sample by sample, equals offset + Ta U (to rounding, 1e-10 V).
TEST(ConstrainedIlc, AppliedInputModelIsTheControllersFeedbackPlusTheFeedForward) {
  const PaperSetup s = paperSetup();
  const int N = s.d.N;
  const VectorXd U = 0.3 * randomVector(N, 7);
  const FlexibleJointModel model = flexibleJointModel(s.cfg.model);
  const DiscreteModel plant = c2dZoh(model.A, model.B, s.cfg.sample_time);
  LqgController lqg(s.d.lqg);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  VectorXd applied(N);
  for (int t = 0; t < N; ++t) {
    const LqgController::Step st = lqg.step(model.C_motor.dot(x), s.d.ref_in(t), U(t));
    applied(t) = st.u_fb + U(t);
    x = plant.Ad * x + plant.Bd * applied(t);
  }
  const ConstrainedIlc law(s.criterion, s.d.applied_input, ActuatorLimits{}, {});
  EXPECT_LT((s.d.applied_input.offset + law.applyTa(U) - applied).lpNorm<Eigen::Infinity>(), 1e-10);
  // Ta and Ta' against the dense Ta (1e-12 relative).
  const MatrixXd Ta = denseTa(s.d.applied_input, N);
  EXPECT_LT(relDiff(law.applyTa(U), Ta * U), 1e-12);
  const VectorXd y = randomVector(N, 8);
  EXPECT_LT(relDiff(law.applyTaTranspose(y), Ta.transpose() * y), 1e-12);
  EXPECT_EQ(law.applyTa(VectorXd::Zero(N - 1)).size(), 0);
  EXPECT_EQ(law.applyTaTranspose(VectorXd::Zero(N + 1)).size(), 0);
}

// Limits that never bind: the law is the norm-optimal update (no dual iteration at all).
TEST(ConstrainedIlc, WithoutActiveLimitsItIsTheNormOptimalUpdate) {
  const PaperSetup s = paperSetup();
  const ConstrainedIlc law(s.criterion, s.d.applied_input, ActuatorLimits{10.0, 5.0}, {});
  EXPECT_EQ(law.linearOperator(), nullptr);
  const VectorXd U = 0.1 * randomVector(s.d.N, 3);
  const ConstrainedIlc::Solution sol = law.solve(TrialData{U, s.E0, VectorXd(), {}});
  EXPECT_TRUE(sol.converged);
  EXPECT_EQ(sol.iterations, 0);
  EXPECT_EQ(sol.active, 0);
  EXPECT_LT(relDiff(sol.U, s.criterion->update(U, s.E0)), 1e-14);
}

// The report's first update with u_max at 80 % of the 2.16 V norm-optimal applies (the
// feed-forward bounded by u_max, then by twice that): the law
// against the dense QP (interior point, N = 375), to 1e-6 of max|U| with the default settings
// (the law stops at a relative violation and gap of 1e-7; measured here: 3.4e-8 after about
// 1000 iterations, 6.3e-8 after 128 with the looser feed-forward bound, 1.1e-7 after about
// 1700 with every limit binding). Both limits bind in the second case (du_max 0.02 V
// per sample; the report's steps reach 0.032 V).
TEST(ConstrainedIlc, MatchesTheDenseQpOnTheReportsFirstUpdate) {
  const PaperSetup s = paperSetup();
  const int N = s.d.N;
  for (const ActuatorLimits lim :
       {ActuatorLimits{0.8 * 2.16, 5.0, 0.0}, ActuatorLimits{0.8 * 2.16, 5.0, 3.456},
        ActuatorLimits{1.9, 0.02, 0.0}}) {
    SCOPED_TRACE("u_max " + std::to_string(lim.u_max) + ", du_max " + std::to_string(lim.du_max) +
                 ", ilc_max " + std::to_string(lim.ilc_max));
    const ConstrainedIlc law(s.criterion, s.d.applied_input, lim, ConstrainedIlcSettings{});
    const VectorXd U0 = VectorXd::Zero(N);
    const ConstrainedIlc::Solution sol = law.solve(TrialData{U0, s.E0, VectorXd(), {}});
    ASSERT_EQ(sol.U.size(), N);
    EXPECT_FALSE(sol.measured_base);
    EXPECT_TRUE(sol.converged) << sol.iterations << " iterations, violation " << sol.max_violation
                               << ", gap " << sol.gap;
    EXPECT_GT(sol.active, 0);
    const VectorXd ref =
        denseConstrainedUpdate(s, law, U0, s.E0, s.d.applied_input.offset + law.applyTa(U0));
    EXPECT_LT(relDiff(sol.U, ref), 1e-6) << sol.iterations << " iterations";
    // The predicted applied input keeps the law's limits, to the tolerance.
    const VectorXd v = s.d.applied_input.offset + law.applyTa(sol.U);
    EXPECT_LT((v - sol.applied).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LE(v.cwiseAbs().maxCoeff(), law.inputLimit() * (1.0 + 1e-6));
    double step = std::abs(v(0));
    for (int t = 1; t < N; ++t) step = std::max(step, std::abs(v(t) - v(t - 1)));
    EXPECT_LE(step, law.rateLimit() * (1.0 + 1e-6));
    EXPECT_LE(sol.U.cwiseAbs().maxCoeff(), law.feedForwardLimit() * (1.0 + 1e-6));
    // And the unconstrained update would not.
    const VectorXd v_free = s.d.applied_input.offset + law.applyTa(s.criterion->update(U0, s.E0));
    EXPECT_GT(v_free.cwiseAbs().maxCoeff(), law.inputLimit());
  }
}

// V(k) is the measured applied input when the controller did not clamp it, the model's
// prediction when it did (then the measured one is not the linear loop's).
TEST(ConstrainedIlc, MeasuredAppliedInputIsTheBaseOnlyWhenUnclamped) {
  const PaperSetup s = paperSetup();
  const int N = s.d.N;
  const ConstrainedIlc law(s.criterion, s.d.applied_input, ActuatorLimits{1.728, 5.0}, {});
  const VectorXd U = VectorXd::Zero(N);
  const VectorXd model = s.d.applied_input.offset;  // trial 0 of the model
  const VectorXd measured = model + 0.01 * randomVector(N, 5).cwiseMin(1.0).cwiseMax(-1.0);
  EXPECT_GT(measured.cwiseAbs().maxCoeff(), 1.728);  // the feedback alone exceeds the limit
  const VectorXd clamped = measured.cwiseMin(1.728).cwiseMax(-1.728);
  const ConstrainedIlc::Solution from_clamped = law.solve(TrialData{U, s.E0, clamped, {}});
  EXPECT_FALSE(from_clamped.measured_base);
  const ConstrainedIlc::Solution from_model = law.solve(TrialData{U, s.E0, VectorXd(), {}});
  EXPECT_LT(relDiff(from_clamped.U, from_model.U), 1e-15);
  // Unclamped (a limit of 10 V): the measurement is the base, and its offset moves U.
  const ConstrainedIlc wide(s.criterion, s.d.applied_input, ActuatorLimits{10.0, 5.0}, {});
  EXPECT_TRUE(wide.solve(TrialData{U, s.E0, measured, {}}).measured_base);
  // A measured base shifts the constraint: v = measured + Ta (U - U(k)) keeps the limits.
  const ConstrainedIlc tight(s.criterion, s.d.applied_input, ActuatorLimits{2.3, 5.0}, {});
  const ConstrainedIlc::Solution m = tight.solve(TrialData{U, s.E0, measured, {}});
  ASSERT_TRUE(m.measured_base);
  const VectorXd v = measured + tight.applyTa(m.U - U);
  EXPECT_LE(v.cwiseAbs().maxCoeff(), tight.inputLimit() * (1.0 + 1e-6));
  // Wrong lengths: an empty input, never a throw.
  EXPECT_EQ(law.next(TrialData{VectorXd::Zero(N - 1), s.E0, VectorXd(), {}}).size(), 0);
  EXPECT_EQ(law.next(TrialData{U, s.E0, VectorXd::Zero(3), {}}).size(), 0);
}

TEST(ConstrainedIlc, BadArgumentsNameTheValue) {
  const PaperSetup s = paperSetup();
  auto message = [&](std::shared_ptr<const RiccatiIlc> c, AppliedInputModel m, ActuatorLimits l,
                     ConstrainedIlcSettings set) {
    try {
      ConstrainedIlc law(std::move(c), std::move(m), l, set);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  const ActuatorLimits ok{};
  const ConstrainedIlcSettings def{};
  EXPECT_NE(message(nullptr, s.d.applied_input, ok, def).find("null"), std::string::npos);
  AppliedInputModel short_offset = s.d.applied_input;
  short_offset.offset.resize(10);
  EXPECT_NE(message(s.criterion, short_offset, ok, def).find("offset has 10 entries"),
            std::string::npos);
  EXPECT_NE(message(s.criterion, s.d.applied_input, {0.0, 5.0}, def).find("u_max = 0"),
            std::string::npos);
  EXPECT_NE(message(s.criterion, s.d.applied_input, {10.0, -1.0}, def).find("du_max = -1"),
            std::string::npos);
  EXPECT_NE(message(s.criterion, s.d.applied_input, {10.0, 5.0, -2.0}, def).find("ilc_max = -2"),
            std::string::npos);
  ConstrainedIlcSettings bad = def;
  bad.margin = 0.5;
  EXPECT_NE(message(s.criterion, s.d.applied_input, ok, bad).find("margin = 0.5"),
            std::string::npos);
  bad = def;
  bad.max_iterations = 0;
  EXPECT_NE(message(s.criterion, s.d.applied_input, ok, bad).find("max_iterations = 0"),
            std::string::npos);
  bad = def;
  bad.tolerance = 0.0;
  EXPECT_NE(message(s.criterion, s.d.applied_input, ok, bad).find("tolerance = 0"),
            std::string::npos);
}

}  // namespace
}  // namespace flexarm
