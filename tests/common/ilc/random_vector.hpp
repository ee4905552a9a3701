#pragma once
// Test vectors for the ILC laws' tests: n independent standard normal values, reproducible
// from the seed.
#include <Eigen/Dense>
#include <random>

namespace flexarm {

inline Eigen::VectorXd randomVector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = g(rng);
  return v;
}

}  // namespace flexarm
