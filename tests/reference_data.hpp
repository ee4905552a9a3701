#pragma once
// Access to tests/data/paper_setup.json: values computed independently with GNU Octave 7.3 and
// its control package 3.4 (dlqr, dare, c2d, lsim) for the report's set-up, printed at %.17g.
// See tests/data/paper_setup.README.md for what was computed and how.
#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace flexarm::test {

inline const nlohmann::json& referenceData() {
  static const nlohmann::json data = [] {
    std::ifstream in(FLEXARM_REFERENCE_JSON);
    if (!in) throw std::runtime_error("cannot open " + std::string(FLEXARM_REFERENCE_JSON));
    return nlohmann::json::parse(in);
  }();
  return data;
}

inline Eigen::VectorXd vectorOf(const nlohmann::json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

inline Eigen::MatrixXd matrixOf(const nlohmann::json& j) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j[0].size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    for (std::size_t k = 0; k < j[i].size(); ++k)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = j[i][k].get<double>();
  return m;
}

/// max_i |a_i - b_i| / |b_i|, element by element (an entry of b that is exactly 0 is scaled by
/// 1e-12 max|b| instead, so it must be matched to about that absolute size).
inline double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  const double floor = 1e-12 * b.cwiseAbs().maxCoeff();
  double worst = 0.0;
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    const double scale = std::max(std::abs(b(i)), floor);
    worst = std::max(worst, std::abs(a(i) - b(i)) / scale);
  }
  return worst;
}

}  // namespace flexarm::test
