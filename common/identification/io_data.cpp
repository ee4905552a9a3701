#include "identification/io_data.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <vector>

namespace flexarm {
namespace {

/// Relative tolerance on each time step against the first one.
constexpr double kStepTolerance = 1e-3;

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string> splitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::string number(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

}  // namespace

DataError::DataError(const std::string& source, int line, const std::string& reason)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + reason),
      line_(line),
      reason_(reason) {}

IdentificationData parseIdentificationCsv(std::istream& in, const std::string& source) {
  std::string line;
  int line_no = 0;
  std::vector<std::string> header;
  int header_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    header = splitCells(line);
    header_line = line_no;
    break;
  }
  if (header.empty()) throw DataError(source, line_no, "no header line (expected t,u,theta_m)");

  const char* names[] = {"t", "u", "theta_m"};
  int column[3] = {-1, -1, -1};
  for (std::size_t c = 0; c < header.size(); ++c) {
    for (int k = 0; k < 3; ++k) {
      if (header[c] != names[k]) continue;
      if (column[k] >= 0)
        throw DataError(source, header_line, std::string("column '") + names[k] + "' appears twice");
      column[k] = static_cast<int>(c);
    }
  }
  for (int k = 0; k < 3; ++k)
    if (column[k] < 0)
      throw DataError(source, header_line,
                      std::string("missing column '") + names[k] + "' (header: t,u,theta_m)");

  std::vector<double> t, u, y;
  double step = 0.0;
  int last_line = header_line;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    last_line = line_no;
    const std::vector<std::string> cells = splitCells(line);
    if (cells.size() != header.size()) {
      throw DataError(source, line_no,
                      std::to_string(cells.size()) + " cells, the header has " +
                          std::to_string(header.size()));
    }
    double v[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < 3; ++k) {
      const std::string& cell = cells[static_cast<std::size_t>(column[k])];
      if (cell.empty())
        throw DataError(source, line_no, std::string("column '") + names[k] + "' is empty");
      errno = 0;
      char* end = nullptr;
      v[k] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0')
        throw DataError(source, line_no,
                        std::string("column '") + names[k] + "': '" + cell + "' is not a number");
      if (!std::isfinite(v[k]))
        throw DataError(source, line_no,
                        std::string("column '") + names[k] + "' is not finite ('" + cell + "')");
    }
    if (!t.empty()) {
      const double dt = v[0] - t.back();
      if (!std::isfinite(dt)) {
        throw DataError(source, line_no,
                        "t = " + number(v[0]) + ": the step from t = " + number(t.back()) +
                            " is not finite");
      }
      if (!(dt > 0.0)) {
        throw DataError(source, line_no,
                        "t = " + number(v[0]) + " does not increase (previous t = " +
                            number(t.back()) + ")");
      }
      if (t.size() == 1) {
        step = dt;
      } else if (std::abs(dt - step) > kStepTolerance * step) {
        throw DataError(source, line_no,
                        "non-uniform sampling: step " + number(dt) + " s, the first step is " +
                            number(step) + " s");
      }
    }
    t.push_back(v[0]);
    u.push_back(v[1]);
    y.push_back(v[2]);
  }
  const auto n = static_cast<Eigen::Index>(t.size());
  if (n < kMinIdentificationSamples) {
    throw DataError(source, last_line,
                    "too few samples: " + std::to_string(n) + ", at least " +
                        std::to_string(kMinIdentificationSamples) + " needed");
  }
  IdentificationData data;
  data.T = (t.back() - t.front()) / static_cast<double>(n - 1);
  if (!std::isfinite(data.T) || !(data.T > 0.0))
    throw DataError(source, last_line, "the sampling interval " + number(data.T) + " is not usable");
  data.u = Eigen::Map<const Eigen::VectorXd>(u.data(), n);
  data.y = Eigen::Map<const Eigen::VectorXd>(y.data(), n);
  return data;
}

IdentificationData readIdentificationCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "cannot open the file");
  return parseIdentificationCsv(in, path);
}

void writeIdentificationCsv(std::ostream& out, const IdentificationData& data, double t0) {
  if (data.u.size() != data.y.size()) {
    throw std::invalid_argument("writeIdentificationCsv: u has " + std::to_string(data.u.size()) +
                                " samples, theta_m " + std::to_string(data.y.size()));
  }
  const auto old_precision = out.precision(17);
  out << "t,u,theta_m\n";
  for (Eigen::Index i = 0; i < data.y.size(); ++i)
    out << t0 + static_cast<double>(i) * data.T << ',' << data.u(i) << ',' << data.y(i) << '\n';
  out.precision(old_precision);
}

}  // namespace flexarm
