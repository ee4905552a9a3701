#include "protocol/plant_ids.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace flexarm::protocol {

std::vector<std::uint32_t> parsePlantIds(const std::string& text) {
  auto bad = [&text](const std::string& item, const std::string& why) {
    return std::invalid_argument("--plant-ids '" + text + "': item '" + item + "' " + why);
  };
  auto number = [&bad](const std::string& item, const std::string& digits) {
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
      throw bad(item, "is not a plant id or a range such as 0-31");
    if (digits.size() > 10 || std::stoull(digits) > 0xffffffffull)
      throw bad(item, "is beyond the largest plant id 4294967295");
    return static_cast<std::uint32_t>(std::stoull(digits));
  };
  std::set<std::uint32_t> ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      ids.insert(number(item, item));
    } else {
      const std::uint32_t lo = number(item, item.substr(0, dash));
      const std::uint32_t hi = number(item, item.substr(dash + 1));
      if (hi < lo) throw bad(item, "ends below its start");
      if (hi - lo >= 65536) throw bad(item, "spans more than 65536 plants");
      for (std::uint64_t p = lo; p <= hi; ++p) ids.insert(static_cast<std::uint32_t>(p));
    }
    start = comma + 1;
  }
  return std::vector<std::uint32_t>(ids.begin(), ids.end());
}

std::string formatIndices(const std::vector<std::uint32_t>& indices, std::size_t max_listed) {
  std::string out;
  for (std::size_t i = 0; i < indices.size() && i < max_listed; ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(indices[i]);
  }
  if (indices.size() > max_listed) {
    out += ", ... (" + std::to_string(indices.size() - max_listed) + " more)";
  }
  return out;
}

std::pair<std::uint32_t, std::string> parsePlantConfig(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq + 1 == text.size())
    throw std::invalid_argument("--plant-config '" + text + "': expected P=FILE");
  const std::string id = text.substr(0, eq);
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument("--plant-config '" + text + "': expected one plant id before '='");
  std::vector<std::uint32_t> ids;
  try {
    ids = parsePlantIds(id);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("--plant-config '" + text + "': " + e.what());
  }
  return {ids.front(), text.substr(eq + 1)};
}

}  // namespace flexarm::protocol
