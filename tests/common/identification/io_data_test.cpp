#include "identification/io_data.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace flexarm {
namespace {

// A valid record of n samples at T = 0.016 s as text, one line per sample after the header.
std::string csv(int n, const std::string& header = "t,u,theta_m") {
  std::ostringstream out;
  out << header << "\n";
  for (int i = 0; i < n; ++i) out << i * 0.016 << "," << (i % 7 < 3 ? 1 : -1) << "," << 0.001 * i << "\n";
  return out.str();
}

// Replaces line `line` (1-based, the header is line 1) of `text`.
std::string replaceLine(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string l;
  for (int i = 1; std::getline(in, l); ++i) out << (i == line ? with : l) << "\n";
  return out.str();
}

void expectDataError(const std::string& text, int line, const std::string& fragment) {
  std::istringstream in(text);
  try {
    (void)parseIdentificationCsv(in, "rec.csv");
    FAIL() << "expected DataError at line " << line;
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("rec.csv:" + std::to_string(line) + ": "),
              std::string::npos)
        << e.what();
    EXPECT_NE(e.reason().find(fragment), std::string::npos) << e.what();
  }
}

TEST(IdentificationCsv, WriteThenReadGivesTheSameNumbers) {
  IdentificationData d;
  d.T = 0.016;
  d.u = Eigen::VectorXd::LinSpaced(250, -1.0, 1.0 / 3.0);
  d.y = d.u.array().sin() * 3.14159;
  std::stringstream s;
  writeIdentificationCsv(s, d);
  const IdentificationData back = parseIdentificationCsv(s, "mem");
  EXPECT_EQ(back.u, d.u);
  EXPECT_EQ(back.y, d.y);
  EXPECT_NEAR(back.T, 0.016, 1e-15);
}

TEST(IdentificationCsv, ColumnsInAnyOrderExtraColumnsAndBlankLines) {
  std::ostringstream text;
  text << "\n theta_m , note, t ,u\n";
  for (int i = 0; i < 210; ++i) {
    text << 0.5 * i << ",x," << i * 0.01 << "," << -i << "\n";
    if (i == 100) text << "  \n";
  }
  std::istringstream in(text.str());
  const IdentificationData d = parseIdentificationCsv(in, "mem");
  ASSERT_EQ(d.size(), 210);
  EXPECT_EQ(d.y(4), 2.0);
  EXPECT_EQ(d.u(4), -4.0);
  EXPECT_NEAR(d.T, 0.01, 1e-15);
}

TEST(IdentificationCsv, MalformedRecordsAreRefusedWithLineAndReason) {
  const std::string ok = csv(300);
  expectDataError(replaceLine(ok, 1, "t,u,theta"), 1, "missing column 'theta_m'");
  expectDataError(replaceLine(ok, 1, "t,u,u,theta_m"), 1, "column 'u' appears twice");
  expectDataError(replaceLine(ok, 12, "0.176,abc,0.011"), 12, "column 'u': 'abc' is not a number");
  expectDataError(replaceLine(ok, 12, "0.176,1x,0.011"), 12, "'1x' is not a number");
  expectDataError(replaceLine(ok, 30, "0.448,1,nan"), 30, "column 'theta_m' is not finite ('nan')");
  expectDataError(replaceLine(ok, 30, "0.448,inf,0.1"), 30, "column 'u' is not finite");
  expectDataError(replaceLine(ok, 7, "0.08,,0.005"), 7, "column 'u' is empty");
  expectDataError(replaceLine(ok, 7, "0.08,1"), 7, "2 cells, the header has 3");
  expectDataError(replaceLine(ok, 50, "0.79,1,0.048"), 50, "non-uniform sampling");
  expectDataError(replaceLine(ok, 50, "0.5,1,0.048"), 50, "does not increase");
  expectDataError(csv(150), 151, "too few samples: 150, at least 200");
  expectDataError("", 0, "no header");
}

TEST(IdentificationCsv, MissingFileIsNamed) {
  try {
    (void)readIdentificationCsv("/nonexistent/rec.csv");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rec.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace flexarm
