#pragma once
/// @file
/// Identification records as CSV files.
///
/// Format: a header line naming the columns, then one line per sample, cells separated by
/// commas (spaces around a cell are ignored, blank lines are skipped):
///
///   t,u,theta_m
///   0,1,0
///   0.016,1,0.0030679615757712823
///
/// t [s] sample instants, uniformly spaced; u [V] the input applied over [t, t + T);
/// theta_m [rad] the motor angle measured at t. The columns may come in any order; other
/// columns are allowed and ignored. T is (t_last - t_first) / (n - 1).
///
/// Refused, with the line number and the reason (DataError): a missing or repeated column,
/// a line with another number of cells than the header, an empty or non-numeric cell, a value
/// that is not finite (nan, inf), times that do not increase or whose step differs from the
/// first step by more than 0.1 % (non-uniform sampling), fewer than kMinIdentificationSamples
/// samples.

#include <iosfwd>
#include <stdexcept>
#include <string>

#include "identification/identification_data.hpp"

namespace flexarm {

class DataError : public std::runtime_error {
 public:
  /// what() is "<source>:<line>: <reason>".
  DataError(const std::string& source, int line, const std::string& reason);
  int line() const noexcept { return line_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  int line_;
  std::string reason_;
};

/// Reads a record from `in`; `source` names it in messages. Throws DataError.
IdentificationData parseIdentificationCsv(std::istream& in, const std::string& source);

/// Reads a file. Throws DataError (line 0 when the file cannot be opened).
IdentificationData readIdentificationCsv(const std::string& path);

/// Writes `data` in the format above with t = t0 + i T, every number with 17 significant
/// digits (parseIdentificationCsv reads back the same values). Throws std::invalid_argument
/// when u and y differ in size.
void writeIdentificationCsv(std::ostream& out, const IdentificationData& data, double t0 = 0.0);

}  // namespace flexarm
