#include "ilc/learning_law.hpp"

#include <stdexcept>
#include <utility>

namespace flexarm {

LinearLaw::LinearLaw(std::shared_ptr<const IlcUpdater> op) : op_(std::move(op)) {
  if (!op_) throw std::invalid_argument("LinearLaw: the operator is null");
}

Eigen::VectorXd LinearLaw::next(const TrialData& trial) const {
  return op_->update(trial.U, trial.E);
}

}  // namespace flexarm
