#pragma once
// Plant id lists on a command line (--plant-ids of the learner and the recorder) and in logs.
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace flexarm::protocol {

// "0,1,2" or ranges "0-31" (mixed: "0-3,7"): the plant ids, sorted, without duplicates.
// Throws std::invalid_argument naming the offending item for anything else (empty items,
// non-digits, a range whose end is below its start or that spans more than 65536 plants, ids
// beyond 2^32 - 1).
std::vector<std::uint32_t> parsePlantIds(const std::string& text);

// "P=FILE" of --plant-config: the plant id and the file. Throws std::invalid_argument naming
// the text when there is no '=', the id is not a plant id or the file is empty.
std::pair<std::uint32_t, std::string> parsePlantConfig(const std::string& text);

// "3, 17, 18" for a log line; after `max_listed` indices: ", ... (n more)".
std::string formatIndices(const std::vector<std::uint32_t>& indices, std::size_t max_listed = 20);

}  // namespace flexarm::protocol
