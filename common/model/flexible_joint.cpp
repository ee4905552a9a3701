#include "model/flexible_joint.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {

void FlexibleJointParams::validate() const {
  const std::pair<const char*, double> fields[] = {{"Ja", Ja}, {"k", k},   {"b", b},  {"f", f},
                                                   {"ktau", ktau}, {"Jm", Jm}, {"r", r}};
  for (const auto& [name, value] : fields) {
    if (!std::isfinite(value) || value <= 0.0) {
      std::ostringstream msg;
      msg << "FlexibleJointParams: " << name << " must be finite and > 0, got " << value;
      throw std::invalid_argument(msg.str());
    }
  }
}

FlexibleJointModel flexibleJointModel(const FlexibleJointParams& p) {
  p.validate();
  FlexibleJointModel m;
  const double r = p.r;
  // Ja th_a'' = k (th_m/r - th_a) + b (th_m'/r - th_a')
  // Jm th_m'' = ktau u - f th_m' - (1/r) [k (th_m/r - th_a) + b (th_m'/r - th_a')]
  m.A << 0.0, 1.0, 0.0, 0.0,                                                     //
      -p.k / p.Ja, -p.b / p.Ja, p.k / (p.Ja * r), p.b / (p.Ja * r),                //
      0.0, 0.0, 0.0, 1.0,                                                        //
      p.k / (p.Jm * r), p.b / (p.Jm * r), -p.k / (p.Jm * r * r), -(p.f / p.Jm + p.b / (p.Jm * r * r));
  m.B << 0.0, 0.0, 0.0, p.ktau / p.Jm;
  m.C_motor << 0.0, 0.0, 1.0, 0.0;
  m.C_arm << 1.0, 0.0, 0.0, 0.0;
  m.C_arm_acc = m.A.row(1);
  return m;
}

Eigen::Vector4d armTorqueInput(const FlexibleJointParams& p) {
  p.validate();
  return Eigen::Vector4d(0.0, 1.0 / p.Ja, 0.0, 0.0);
}

}  // namespace flexarm
