#pragma once
// Rejection: why a message was dropped, in the terms StatusReporter::reject logs:
// "topic: field = value: why". The one type every service core and the record checks
// (record_checks.hpp) use; `topic` may be left empty by a core that serves one topic per
// call and filled in by its node.
#include <sstream>
#include <string>

namespace flexarm::protocol {

struct Rejection {
  std::string topic;  // e.g. "flexarm/plant_trial"; empty: the caller knows it
  std::string field;  // e.g. "theta_m", "u[12]", "theta_m.size", "attempt"
  std::string value;  // the offending value as text, e.g. "nan"
  std::string why;    // e.g. "not finite", "expected N + 1 = 376"

  // "field = value: why" (without the topic).
  std::string text() const { return field + " = " + value + ": " + why; }
};

// A double as a Rejection's value (or in any message that quotes a number): 17 significant
// digits, so the text reads back as the very double that was received.
inline std::string printed(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

}  // namespace flexarm::protocol
