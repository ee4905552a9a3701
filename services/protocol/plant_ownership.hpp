#pragma once
// PlantOwnership: one plant id, one rig. Every plant announces itself on flexarm/status
// (ROLE_PLANT, its plant id) about once a second; two rigs configured with the same plant id
// would mix their samples in every reader. This tells them apart by the participant that
// writes the status.
//
// observe(plant, participant) for each plant status received:
//   - the first participant to announce a plant owns it;
//   - another participant announcing it takes it over (a restarted plant is a new
//     participant, and the old one is gone);
//   - a participant that owned the plant before announcing it again, after another took it
//     over, means that both are alive and announce the same id: a conflict, reported once per
//     plant, naming the plant and both participants.
// With a set of plant ids (the plants of the lab), a plant outside it is refused the first
// time it is seen (kOutside). Never throws except std::bad_alloc; not thread-safe.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace flexarm::protocol {

class PlantOwnership {
 public:
  enum class Verdict { kOwner, kTakenOver, kConflict, kOutside, kKnown };

  struct Observation {
    Verdict verdict = Verdict::kOwner;
    // kConflict: the participant that owned the plant (the earlier one) and the one that
    // announced it too; kTakenOver: the previous owner and the new one.
    std::string first, second;
    // kConflict / kOutside: one line for the log, e.g. "plant id 1 is announced by two
    // participants at once: 01.0f.… and 01.0f.…".
    std::string message;
  };

  // `lab`: the plant ids a plant may have; empty: any.
  explicit PlantOwnership(std::set<std::uint32_t> lab = {});

  // A plant status of `plant` written by `participant` (its GUID prefix as text).
  // kOwner: its owner again (or the first); kTakenOver: a new owner; kConflict: see above,
  // once; kOutside: not a plant of the lab, once; kKnown: a conflict or an outside plant
  // reported already.
  Observation observe(std::uint32_t plant, const std::string& participant);

  // Plants in conflict so far.
  std::vector<std::uint32_t> conflicts() const;

 private:
  struct Plant {
    std::string owner;
    std::set<std::string> earlier;  // owners it had before the current one
    bool reported = false;
  };
  std::set<std::uint32_t> lab_;
  std::map<std::uint32_t, Plant> plants_;
};

}  // namespace flexarm::protocol
