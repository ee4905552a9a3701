#include "identification/identification_data.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexarm {
namespace {

IdentificationData ramp(Eigen::Index n) {
  IdentificationData d;
  d.T = 0.01;
  d.u = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1));
  d.y = 2.0 * d.u;
  return d;
}

TEST(IdentificationData, MeansAreRemovedOverTheWholeRecordAndItIsSplitInHalves) {
  const IdentificationData d = ramp(401);  // u = 0 .. 400: mean 200
  const PreparedData p = prepareIdentificationData(d);
  EXPECT_DOUBLE_EQ(p.u_mean, 200.0);
  EXPECT_DOUBLE_EQ(p.y_mean, 400.0);
  ASSERT_EQ(p.estimation.size(), 200);
  ASSERT_EQ(p.validation.size(), 201);  // the odd sample goes to validation
  EXPECT_DOUBLE_EQ(p.estimation.u(0), -200.0);
  EXPECT_DOUBLE_EQ(p.validation.u(0), 0.0);  // sample 200
  EXPECT_DOUBLE_EQ(p.validation.y(200), 400.0);
  EXPECT_EQ(p.estimation.T, 0.01);
  EXPECT_EQ(p.validation.T, 0.01);

  const PreparedData raw = prepareIdentificationData(d, false);
  EXPECT_EQ(raw.u_mean, 0.0);
  EXPECT_DOUBLE_EQ(raw.validation.u(0), 200.0);
}

TEST(IdentificationData, ValidateNamesTheProblem) {
  auto message = [](const IdentificationData& d) {
    try {
      d.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  IdentificationData d = ramp(300);
  EXPECT_EQ(message(d), "no exception");
  IdentificationData bad_t = d;
  bad_t.T = 0.0;
  EXPECT_NE(message(bad_t).find("sample time"), std::string::npos);
  IdentificationData sizes = d;
  sizes.u.conservativeResize(299);
  EXPECT_NE(message(sizes).find("299"), std::string::npos);
  EXPECT_NE(message(ramp(150)).find("at least 200"), std::string::npos);
  IdentificationData nan = d;
  nan.y(17) = std::nan("");
  EXPECT_NE(message(nan).find("sample 17"), std::string::npos);
}

}  // namespace
}  // namespace flexarm
