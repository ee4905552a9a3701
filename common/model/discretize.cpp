#include "model/discretize.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace flexarm {

DiscreteModel c2dZoh(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B, double T) {
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  if (A.cols() != n || B.rows() != n || n == 0 || m == 0) {
    std::ostringstream msg;
    msg << "c2dZoh: A must be n x n and B n x m, got A " << A.rows() << "x" << A.cols() << ", B "
        << B.rows() << "x" << B.cols();
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(T) || T <= 0.0) {
    std::ostringstream msg;
    msg << "c2dZoh: sample time must be finite and > 0, got " << T;
    throw std::invalid_argument(msg.str());
  }
  if (!A.allFinite() || !B.allFinite()) throw std::invalid_argument("c2dZoh: A or B is not finite");

  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * T;
  M.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd E = M.exp();
  return DiscreteModel{E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

}  // namespace flexarm
