#pragma once
// LearnerNode: LearnerCore on DDS for one plant or many.
//
//   reads   flexarm/plant_trial, flexarm/estimate_trial   (trial_reader, Queue)
//           flexarm/trial_control                          (control_reader, Queue)
//           flexarm/status                                 (status_reader, Queue; --all-plants:
//                                                           a plant's status makes it served)
//   writes  flexarm/ilc_input                              (trial_writer, one instance per plant)
//           flexarm/status                                 (ROLE_LEARNER, one per served plant;
//                                                           ready_trial = the highest iteration
//                                                           published for it)
// Plants served: --plant-id P (the default, one plant), --plant-ids 0,1,2 (or ranges 0-31), or
// --all-plants (every plant id that appears on status, trial_control or a trial record). Each
// has its own iteration, input and status; the ILC design is that of --config, or a plant's
// own (--plant-config P=FILE: a rig designed on its own identified model). When
// a plant starts being served the node publishes IlcInput{P, 0, T, zeros} for it, or, with a
// state directory that holds the plant's state, IlcInput{P, k, T, U_k} (a restart resumes);
// every U_{k+1} is saved there before it is published.
// The DDS listeners only queue samples; run() does the ILC updates in its own (the calling)
// thread, never in a DDS callback, and logs per update the time from receipt of the second
// record to publication and from the trial's end (PlantTrial.end_ns, same-host clock) to
// publication. It returns 0 when every served plant is done, or when a stop is requested. A
// plant is done when TrialControl{P, EXPERIMENT_DONE, K} has come and trial K has been dealt
// with (U(K+1) published, or trial K refused), or kDoneLimit after the DONE: the supervisor
// sends DONE once the plant's record of trial K is in, and the estimator's record of K, on
// another topic, can still be on its way.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "learner/learner_core.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"

namespace flexarm::learner {

// Which plants one learner process serves.
struct PlantSelection {
  std::vector<std::uint32_t> ids;  // served from start-up
  bool all = false;                // also every plant id seen on the topics read
  // Where (k, U_k) of each plant is kept (learner_state_store.hpp); empty: not kept. A plant
  // with a state there is resumed at k, publishing U_k again, instead of starting at U_0 = 0.
  std::string state_dir;
  // Plants with an ILC design of their own: plant id -> config file (--plant-config P=FILE).
  // Such a plant is served from start-up. The others learn with the design of --config.
  std::map<std::uint32_t, std::string> configs;
};

class LearnerNode {
 public:
  static constexpr std::chrono::milliseconds kDoneLimit{5000};

  // Designs the ILC and creates the DDS entities. Throws what LearnerCore and the DDS layer
  // throw (std::invalid_argument, std::runtime_error), and std::invalid_argument when
  // `plants` names no plant and `all` is false, or a plant's config cannot be loaded or does
  // not fit (LearnerCore::addDesign).
  LearnerNode(const node::ServiceOptions& options, const PlantSelection& plants);

  LearnerNode(const LearnerNode&) = delete;
  LearnerNode& operator=(const LearnerNode&) = delete;

  // The loop; returns the process exit code.
  int run();

 private:
  using Clock = std::chrono::steady_clock;

  struct Served {
    std::unique_ptr<node::StatusReporter> reporter;
    // An input the writer refused (full history); retried every loop turn.
    std::optional<ilc::IlcInput> pending;
    std::optional<Clock::time_point> pending_received;  // second record of the pair
    std::uint64_t pending_trial_end_ns = 0;
    std::optional<std::int32_t> done_trial;  // K of EXPERIMENT_DONE, once received
    std::optional<Clock::time_point> done_at;
    std::int32_t handled_trial = -1;  // the highest trial updated from or refused
    bool gave_up = false;             // kDoneLimit passed without trial K dealt with
    std::uint64_t updates = 0;
    double latency_sum_ms = 0.0, latency_max_ms = 0.0;  // second record -> publication
  };

  // Starts serving `plant` (publishes U_0 = 0); returns its state.
  Served& serve(std::uint32_t plant);
  // The state of a served plant; with --all-plants an unseen plant becomes served. Null when
  // the plant is not served.
  Served* servedFor(std::uint32_t plant, bool may_add);
  void handle(std::uint32_t plant, const Outcome& out, const char* topic, std::int32_t trial,
              Clock::time_point received);
  void publishPending(std::uint32_t plant, Served& s);
  // Saves (k, U_k) of `plant` to the state directory, if any; a failure is logged.
  void save(std::uint32_t plant);
  // Every served plant done (see run()); logs a plant given up on at kDoneLimit.
  bool allDone();

  bool all_plants_;
  std::string state_dir_;
  LearnerCore core_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::DdsParticipant participant_;
  dds::Writer<ilc::IlcInput> input_writer_;
  dds::Reader<ilc::PlantTrial> plant_reader_;
  dds::Reader<ilc::EstimateTrial> estimate_reader_;
  dds::Reader<ilc::TrialControl> control_reader_;
  std::optional<dds::Reader<ilc::ServiceStatus>> status_reader_;  // --all-plants only
  std::map<std::uint32_t, Served> served_;

  std::uint64_t updates_ = 0, refusals_ = 0, rejected_ = 0, ignored_ = 0, stale_ = 0,
                other_plant_ = 0;
};

}  // namespace flexarm::learner
