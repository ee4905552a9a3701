// flexarm-learner: the ILC update of one plant (protocol step 7).
#include "learner/learner_node.hpp"

int main(int argc, char** argv) {
  return flexarm::node::runService(argc, argv, "learner", nullptr,
                                   [](const flexarm::node::ServiceOptions& options) {
                                     flexarm::learner::LearnerNode node(options);
                                     return node.run();
                                   });
}
