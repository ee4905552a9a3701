#include "protocol/plant_ownership.hpp"

#include <utility>

#include "protocol/plant_ids.hpp"

namespace flexarm::protocol {

PlantOwnership::PlantOwnership(std::set<std::uint32_t> lab) : lab_(std::move(lab)) {}

PlantOwnership::Observation PlantOwnership::observe(std::uint32_t plant,
                                                    const std::string& participant) {
  Observation out;
  const bool outside = !lab_.empty() && lab_.count(plant) == 0;
  auto [it, first] = plants_.try_emplace(plant);
  Plant& p = it->second;
  if (p.reported) {
    out.verdict = Verdict::kKnown;
    return out;
  }
  if (outside) {
    p.reported = true;
    out.verdict = Verdict::kOutside;
    out.second = participant;
    out.message = "plant id " + std::to_string(plant) + " (participant " + participant +
                  ") is not a plant of this lab (plant ids " +
                  formatIndices(std::vector<std::uint32_t>(lab_.begin(), lab_.end()), 64) + ")";
    return out;
  }
  if (first || p.owner == participant) {
    p.owner = participant;
    out.verdict = Verdict::kOwner;
    return out;
  }
  if (p.earlier.count(participant) != 0) {
    // An earlier owner is alive: two participants announce the plant.
    p.reported = true;
    out.verdict = Verdict::kConflict;
    out.first = participant;
    out.second = p.owner;
    out.message = "plant id " + std::to_string(plant) +
                  " is announced by two participants at once: " + out.first + " and " + out.second +
                  " (two rigs with the same plant id: their data would mix)";
    return out;
  }
  out.verdict = Verdict::kTakenOver;
  out.first = p.owner;
  out.second = participant;
  p.earlier.insert(p.owner);
  p.owner = participant;
  return out;
}

std::vector<std::uint32_t> PlantOwnership::conflicts() const {
  std::vector<std::uint32_t> out;
  for (const auto& [plant, p] : plants_)
    if (p.reported && (lab_.empty() || lab_.count(plant) != 0)) out.push_back(plant);
  return out;
}

}  // namespace flexarm::protocol
