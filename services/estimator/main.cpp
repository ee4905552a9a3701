// flexarm-estimator: the arm-angle estimate of one plant (or of several: --plant-ids), live and
// per trial (protocol step 6).
#include "estimator/estimator_node.hpp"
#include "node/service_options.hpp"

int main(int argc, char** argv) {
  return flexarm::node::runRigService(argc, argv, "estimator", nullptr,
                                   [](const flexarm::node::ServiceOptions& opts) {
                                     flexarm::estimator::EstimatorNode node(opts);
                                     return node.run();
                                   });
}
