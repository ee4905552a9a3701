#include "config/experiment_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "identification/identification_data.hpp"

namespace flexarm {
namespace {

std::string printable(const std::string& text);

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return "'" + printable(n.Scalar()) + "'";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// A name as it can be printed: control characters (a NUL in a key, say) as \xNN, so that
// the message shows the whole key and what() is not cut short.
std::string printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw ConfigError(key, "config: " + key + ": " + what);
}

/// Every key the loader accepts, by section path: "" is the top level, "ilc.we[]" each
/// window of the list ilc.we. A Section takes its keys from here: finish() rejects any other
/// key and checks that the parse function read exactly these (a programmer error otherwise),
/// and experimentConfigKeys() lists them, so that the checks, the list and
/// docs/configuration.md (tests/common/config/configuration_reference_test.cpp) cannot drift.
struct SectionKeys {
  const char* section;
  std::vector<std::string> keys;
};

const std::vector<SectionKeys>& keyTable() {
  static const std::vector<std::string> model_keys = {"Ja", "k", "b", "f", "ktau", "Jm", "r"};
  static const std::vector<std::string> window_keys = {"from", "to", "value"};
  static const std::vector<SectionKeys> table = {
      {"",
       {"model", "sample_time", "reference", "lqg", "ilc", "estimator", "simulator", "controller",
        "identification"}},
      {"model", model_keys},
      {"reference", {"final_angle", "rest_before", "accel_time", "duration"}},
      {"lqg", {"Q", "R", "process_noise", "measurement_noise", "observer_sees_ilc"}},
      {"lqg.process_noise", {"motor_input", "arm_torque"}},
      {"ilc",
       {"lambda", "rho", "iterations", "solver", "law", "heuristic", "gradient", "constrained",
        "model_free", "we", "wu"}},
      {"ilc.heuristic", {"gain", "lead", "order", "cutoff_hz"}},
      {"ilc.gradient", {"step", "rho"}},
      {"ilc.constrained", {"margin", "max_iterations", "tolerance"}},
      {"ilc.model_free", {"step", "probe", "rho"}},
      {"ilc.we[]", window_keys},
      {"ilc.wu[]", window_keys},
      {"estimator", {"kind", "R1", "R2", "fa", "Ja", "k"}},
      {"simulator",
       {"model", "imperfections", "motor_counts_per_rev", "arm_counts_per_rev", "accel_noise_std",
        "accel_bias", "u_max", "coulomb_friction", "seed", "spread"}},
      {"simulator.model", model_keys},
      {"controller", {"u_max", "stale_timeout", "du_max", "ilc_max"}},
      {"identification",
       {"duration", "amplitude", "change_probability", "seed", "mode", "kp", "focus",
        "initial_guess_scale"}},
  };
  return table;
}

/// A section path with its list indices emptied: "ilc.we[2]" -> "ilc.we[]".
std::string schemaPath(const std::string& path) {
  std::string out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    out += path[i];
    if (path[i] == '[') {
      while (i + 1 < path.size() && path[i + 1] >= '0' && path[i + 1] <= '9') ++i;
    }
  }
  return out;
}

/// The keys of section `path` (indices allowed, "ilc.we[0]"); nullptr when it has no entry.
const std::vector<std::string>* findSectionKeys(const std::string& path) {
  const std::string schema = schemaPath(path);
  for (const SectionKeys& s : keyTable())
    if (schema == s.section) return &s.keys;
  return nullptr;
}

const std::vector<std::string>& sectionKeys(const std::string& path) {
  const std::vector<std::string>* keys = findSectionKeys(path);
  if (keys == nullptr)
    throw std::logic_error("config: section '" + path + "' has no entry in the key table");
  return *keys;
}

/// The leaf keys under `section` as full paths, in table order (see experimentConfigKeys).
void appendLeafKeys(const std::string& section, std::vector<std::string>& out) {
  for (const std::string& name : sectionKeys(section)) {
    const std::string path = section.empty() ? name : section + "." + name;
    if (findSectionKeys(path) != nullptr)
      appendLeafKeys(path, out);
    else if (findSectionKeys(path + "[]") != nullptr)
      appendLeafKeys(path + "[]", out);
    else
      out.push_back(path);
  }
}

/// A mapping whose keys are all accounted for: each get marks its key as known, finish()
/// rejects the rest. Its keys are the key table's for its path.
class Section {
 public:
  Section(const YAML::Node& node, std::string path)
      : node_(node), path_(std::move(path)), keys_(&sectionKeys(path_)) {
    if (!node_.IsMap())
      fail(path_.empty() ? "document" : path_, "expected a mapping, got " + describe(node_));
  }

  std::string key(const std::string& name) const {
    return path_.empty() ? name : path_ + "." + name;
  }

  bool has(const std::string& name) {
    if (std::find(keys_->begin(), keys_->end(), name) == keys_->end())
      throw std::logic_error("config: the loader reads '" + key(name) +
                             "', which is not in the key table");
    known_.insert(name);
    return node_[name].IsDefined() && !node_[name].IsNull();
  }

  YAML::Node required(const std::string& name) {
    if (!has(name)) fail(key(name), "required key is missing");
    return node_[name];
  }

  double number(const std::string& name, const YAML::Node& n) const {
    if (!n.IsScalar()) fail(key(name), "expected a number, got " + describe(n));
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key(name), "expected a number, got " + describe(n));
    }
    if (!std::isfinite(v)) fail(key(name), "must be finite, got " + describe(n));
    return v;
  }

  /// A number; `ok` states the admissible range in words for the message.
  double getNumber(const std::string& name, bool required_key, double fallback,
                   const std::function<bool(double)>& valid, const char* ok) {
    if (!has(name)) {
      if (required_key) fail(key(name), "required key is missing");
      return fallback;
    }
    const YAML::Node n = node_[name];
    const double v = number(name, n);
    if (!valid(v)) fail(key(name), std::string("must be ") + ok + ", got " + describe(n));
    return v;
  }

  long long getInteger(const std::string& name, bool required_key, long long fallback, long long lo,
                       long long hi) {
    if (!has(name)) {
      if (required_key) fail(key(name), "required key is missing");
      return fallback;
    }
    const YAML::Node n = node_[name];
    const double v = number(name, n);
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
      std::ostringstream ok;
      ok << "an integer in [" << lo << ", " << hi << "], got " << describe(n);
      fail(key(name), "must be " + ok.str());
    }
    return static_cast<long long>(v);
  }

  bool getBool(const std::string& name, bool fallback) {
    if (!has(name)) return fallback;
    const YAML::Node n = node_[name];
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail(key(name), "expected true or false, got " + describe(n));
    return v;
  }

  std::string getString(const std::string& name, const std::string& fallback) {
    if (!has(name)) return fallback;
    const YAML::Node n = node_[name];
    if (!n.IsScalar()) fail(key(name), "expected a string, got " + describe(n));
    return n.Scalar();
  }

  void finish() const {
    for (const std::string& name : *keys_)
      if (!known_.count(name))
        throw std::logic_error("config: the key table lists '" + key(name) +
                               "', which the loader does not read");
    for (const auto& kv : node_) {
      // A key that is itself a list or a map ({[a]: 1}) is no key of ours.
      if (!kv.first.IsScalar())
        fail(path_.empty() ? "(top level)" : path_,
             "a key must be a name, got " + describe(kv.first));
      const std::string k = kv.first.Scalar();
      if (!known_.count(k)) fail(key(printable(k)), "unknown key");
    }
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::vector<std::string>* keys_;  ///< the key table's entry for path_
  std::set<std::string> known_;
};

const auto positive = [](double v) { return v > 0.0; };
const auto non_negative = [](double v) { return v >= 0.0; };
const auto any = [](double) { return true; };

FlexibleJointParams parseModel(const YAML::Node& node, const std::string& path, bool required_keys,
                               const FlexibleJointParams& fallback) {
  Section s(node, path);
  FlexibleJointParams p;
  p.Ja = s.getNumber("Ja", required_keys, fallback.Ja, positive, "> 0");
  p.k = s.getNumber("k", required_keys, fallback.k, positive, "> 0");
  p.b = s.getNumber("b", required_keys, fallback.b, positive, "> 0");
  p.f = s.getNumber("f", required_keys, fallback.f, positive, "> 0");
  p.ktau = s.getNumber("ktau", required_keys, fallback.ktau, positive, "> 0");
  p.Jm = s.getNumber("Jm", required_keys, fallback.Jm, positive, "> 0");
  p.r = s.getNumber("r", required_keys, fallback.r, positive, "> 0");
  s.finish();
  return p;
}

SCurveSpec parseReference(const YAML::Node& node) {
  Section s(node, "reference");
  SCurveSpec r;
  r.final_angle = s.getNumber(
      "final_angle", true, 0.0, [](double v) { return v != 0.0; }, "non-zero");
  r.rest_before = s.getNumber("rest_before", true, 0.0, non_negative, ">= 0");
  r.accel_time = s.getNumber("accel_time", true, 0.0, positive, "> 0");
  r.duration = s.getNumber("duration", true, 0.0, positive, "> 0");
  s.finish();
  if (r.rest_before + 2.0 * r.accel_time > r.duration) {
    std::ostringstream msg;
    msg << "must be at least rest_before + 2 accel_time = " << r.rest_before + 2.0 * r.accel_time
        << ", got " << r.duration;
    fail("reference.duration", msg.str());
  }
  return r;
}

LqgWeights parseLqg(const YAML::Node& node) {
  Section s(node, "lqg");
  LqgWeights w;
  const YAML::Node q = s.required("Q");
  if (!q.IsSequence() || q.size() != 4)
    fail("lqg.Q", "expected a list of 4 numbers (diagonal state weight), got " + describe(q));
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string name = "Q[" + std::to_string(i) + "]";
    const double v = s.number(name, q[i]);
    if (v < 0.0) fail(s.key(name), "must be >= 0, got " + describe(q[i]));
    w.Q(static_cast<Eigen::Index>(i)) = v;
  }
  w.R = s.getNumber("R", true, 0.0, positive, "> 0");
  Section pn(s.required("process_noise"), "lqg.process_noise");
  w.sigma_motor_input = pn.getNumber("motor_input", true, 0.0, non_negative, ">= 0 (a std)");
  w.sigma_arm_torque = pn.getNumber("arm_torque", true, 0.0, non_negative, ">= 0 (a std)");
  pn.finish();
  w.sigma_measurement = s.getNumber("measurement_noise", true, 0.0, positive, "> 0 (a std)");
  w.observer_sees_ilc = s.getBool("observer_sees_ilc", false);
  s.finish();
  return w;
}

// A list of {from, to, value} windows over [0, duration], in increasing order, not overlapping.
std::vector<WeightWindow> parseWindows(const YAML::Node& node, const std::string& path,
                                       double duration) {
  if (!node.IsSequence() || node.size() == 0)
    fail(path, "expected a non-empty list of {from, to, value} windows, got " + describe(node));
  std::vector<WeightWindow> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string key = path + "[" + std::to_string(i) + "]";
    Section w(node[i], key);
    WeightWindow win;
    win.from = w.getNumber("from", true, 0.0, non_negative, ">= 0 [s]");
    win.to = w.getNumber(
        "to", true, 0.0, [duration](double v) { return v <= duration; },
        "<= reference.duration [s]");
    win.value = w.getNumber("value", true, 0.0, non_negative, ">= 0");
    w.finish();
    if (win.to <= win.from) {
      std::ostringstream msg;
      msg << "must be > from = " << win.from << ", got " << win.to;
      fail(key + ".to", msg.str());
    }
    if (!out.empty() && win.from < out.back().to) {
      std::ostringstream msg;
      msg << "must be >= the previous window's to = " << out.back().to
          << " (windows are listed in order and do not overlap), got " << win.from;
      fail(key + ".from", msg.str());
    }
    out.push_back(win);
  }
  return out;
}

// A law's own section is refused under another law: it would be ignored.
void requireLaw(IlcLaw law, IlcLaw owner, const std::string& key) {
  if (law == owner) return;
  fail(key, std::string("given, but ilc.law is ") + ilcLawName(law) + " (the section is the " +
                ilcLawName(owner) + " law's: set ilc.law: " + ilcLawName(owner) +
                ", or remove it)");
}

HeuristicIlcSettings parseHeuristic(const YAML::Node& node, int samples, double sample_time) {
  Section s(node, "ilc.heuristic");
  HeuristicIlcSettings h;
  h.gain = s.getNumber("gain", false, h.gain, positive, "> 0");
  h.lead = static_cast<int>(s.getInteger("lead", false, h.lead, 0, samples - 1));
  h.filter_order = static_cast<int>(s.getInteger("order", false, h.filter_order, 1, 8));
  const double nyquist = 0.5 / sample_time;
  std::ostringstream ok;
  ok << "in (0, " << nyquist << ") Hz (below the Nyquist frequency 1 / (2 sample_time))";
  const std::string range = ok.str();
  h.cutoff_hz = s.getNumber(
      "cutoff_hz", false, h.cutoff_hz, [nyquist](double v) { return v > 0.0 && v < nyquist; },
      range.c_str());
  s.finish();
  return h;
}

IlcSettings parseIlc(const YAML::Node& node, double duration, int samples, double sample_time) {
  Section s(node, "ilc");
  IlcSettings i;
  i.lambda = s.getNumber("lambda", true, 0.0, positive, "> 0");
  i.rho = s.getNumber("rho", true, 0.0, non_negative, ">= 0");
  i.iterations = static_cast<int>(s.getInteger("iterations", true, 0, 0, 100000));
  const std::string solver = s.getString("solver", ilcSolverName(i.solver));
  if (solver == ilcSolverName(IlcSolver::kRiccati)) {
    i.solver = IlcSolver::kRiccati;
  } else if (solver == ilcSolverName(IlcSolver::kLifted)) {
    i.solver = IlcSolver::kLifted;
  } else {
    fail("ilc.solver", "must be riccati or lifted, got '" + solver + "'");
  }
  const std::string law = s.getString("law", ilcLawName(i.law));
  if (law == ilcLawName(IlcLaw::kNormOptimal)) {
    i.law = IlcLaw::kNormOptimal;
  } else if (law == ilcLawName(IlcLaw::kHeuristic)) {
    i.law = IlcLaw::kHeuristic;
  } else if (law == ilcLawName(IlcLaw::kGradient)) {
    i.law = IlcLaw::kGradient;
  } else if (law == ilcLawName(IlcLaw::kConstrained)) {
    i.law = IlcLaw::kConstrained;
  } else if (law == ilcLawName(IlcLaw::kModelFree)) {
    i.law = IlcLaw::kModelFree;
  } else {
    fail("ilc.law", "must be norm_optimal, heuristic, gradient, constrained or model_free, got '" +
                        law + "'");
  }
  if (s.has("heuristic")) {
    requireLaw(i.law, IlcLaw::kHeuristic, "ilc.heuristic");
    i.heuristic = parseHeuristic(node["heuristic"], samples, sample_time);
  }
  if (s.has("gradient")) {
    requireLaw(i.law, IlcLaw::kGradient, "ilc.gradient");
    Section g(node["gradient"], "ilc.gradient");
    i.gradient.step = g.getNumber("step", false, i.gradient.step, non_negative,
                                  ">= 0 (0: 1 / lambda_max of the criterion's Hessian)");
    if (g.has("rho"))
      i.gradient.rho = g.getNumber("rho", true, 0.0, non_negative, ">= 0 (0: no input term)");
    g.finish();
  }
  if (s.has("constrained")) {
    requireLaw(i.law, IlcLaw::kConstrained, "ilc.constrained");
    Section c(node["constrained"], "ilc.constrained");
    i.constrained.margin = c.getNumber(
        "margin", false, i.constrained.margin, [](double v) { return v >= 0.0 && v < 0.5; },
        "in [0, 0.5) (the law keeps |u| <= (1 - margin) controller.u_max)");
    i.constrained.max_iterations = static_cast<int>(
        c.getInteger("max_iterations", false, i.constrained.max_iterations, 1, 1000000));
    i.constrained.tolerance = c.getNumber(
        "tolerance", false, i.constrained.tolerance, [](double v) { return v > 0.0 && v <= 0.1; },
        "in (0, 0.1]");
    c.finish();
  }
  if (s.has("model_free")) {
    requireLaw(i.law, IlcLaw::kModelFree, "ilc.model_free");
    Section m(node["model_free"], "ilc.model_free");
    i.model_free.step = m.getNumber("step", true, 0.0, positive,
                                    "> 0 (the model-free law has no model to pick it from)");
    i.model_free.probe = m.getNumber("probe", false, i.model_free.probe, positive,
                                     "> 0 (the adjoint trial's largest change of the input) [V]");
    i.model_free.rho = m.getNumber("rho", false, i.model_free.rho, non_negative, ">= 0");
    m.finish();
  } else if (i.law == IlcLaw::kModelFree) {
    fail("ilc.model_free.step", "missing: required with ilc.law: model_free (the law has no "
                                "model to pick its step from)");
  }
  if (s.has("we")) i.we = parseWindows(node["we"], "ilc.we", duration);
  if (s.has("wu")) i.wu = parseWindows(node["wu"], "ilc.wu", duration);
  s.finish();
  return i;
}

EstimatorSettings parseEstimator(const YAML::Node& node) {
  Section s(node, "estimator");
  EstimatorSettings e;
  e.kind = s.getString("kind", e.kind);
  if (e.kind != "accelerometer" && e.kind != "kalman" && e.kind != "model" && e.kind != "encoder")
    fail("estimator.kind", "must be accelerometer, kalman, model or encoder, got '" + e.kind + "'");
  e.R1 = s.getNumber("R1", false, e.R1, positive, "> 0");
  e.R2 = s.getNumber("R2", false, e.R2, positive, "> 0");
  e.fa = s.getNumber("fa", false, e.fa, non_negative, ">= 0");
  e.Ja = s.getNumber("Ja", false, e.Ja, positive, "> 0");
  e.k = s.getNumber("k", false, e.k, positive, "> 0");
  s.finish();
  return e;
}

SimulatorSettings parseSimulator(const YAML::Node& node, const FlexibleJointParams& model) {
  Section s(node, "simulator");
  SimulatorSettings sim;
  sim.plant = s.has("model") ? parseModel(node["model"], "simulator.model", false, model) : model;
  sim.imperfections = s.getBool("imperfections", sim.imperfections);
  sim.motor_counts_per_rev = static_cast<int>(
      s.getInteger("motor_counts_per_rev", false, sim.motor_counts_per_rev, 1, 1LL << 30));
  sim.arm_counts_per_rev = static_cast<int>(
      s.getInteger("arm_counts_per_rev", false, sim.arm_counts_per_rev, 1, 1LL << 30));
  sim.accel_noise_std =
      s.getNumber("accel_noise_std", false, sim.accel_noise_std, non_negative, ">= 0");
  sim.accel_bias = s.getNumber("accel_bias", false, sim.accel_bias, any, "finite");
  sim.u_max = s.getNumber("u_max", false, sim.u_max, positive, "> 0");
  sim.coulomb_friction =
      s.getNumber("coulomb_friction", false, sim.coulomb_friction, non_negative, ">= 0");
  sim.seed = static_cast<std::uint64_t>(
      s.getInteger("seed", false, static_cast<long long>(sim.seed), 0, 1LL << 53));
  sim.spread = s.getNumber(
      "spread", false, sim.spread, [](double v) { return v >= 0.0 && v < 1.0; }, "in [0, 1)");
  s.finish();
  return sim;
}

ControllerSettings parseController(const YAML::Node& node) {
  Section s(node, "controller");
  ControllerSettings c;
  c.u_max = s.getNumber("u_max", false, c.u_max, positive, "> 0");
  c.stale_timeout = s.getNumber("stale_timeout", false, c.stale_timeout, positive, "> 0");
  c.du_max = s.getNumber("du_max", false, c.du_max, positive, "> 0");
  if (s.has("ilc_max")) c.ilc_max = s.getNumber("ilc_max", true, 0.0, positive, "> 0");
  s.finish();
  return c;
}

IdentificationSettings parseIdentification(const YAML::Node& node, double T) {
  Section s(node, "identification");
  IdentificationSettings id;
  id.duration = s.getNumber("duration", false, id.duration, positive, "> 0 [s]");
  id.amplitude = s.getNumber("amplitude", false, id.amplitude, positive, "> 0 [V]");
  id.change_probability = s.getNumber(
      "change_probability", false, id.change_probability,
      [](double v) { return v > 0.0 && v <= 1.0; }, "in (0, 1]");
  id.seed = static_cast<std::uint64_t>(
      s.getInteger("seed", false, static_cast<long long>(id.seed), 0, 1LL << 53));
  id.mode = s.getString("mode", id.mode);
  if (id.mode != "open_loop" && id.mode != "closed_loop")
    fail("identification.mode", "must be open_loop or closed_loop, got '" + id.mode + "'");
  id.kp = s.getNumber("kp", false, id.kp, non_negative, ">= 0 [V/rad]");
  id.focus = s.getString("focus", id.focus);
  if (id.focus != "prediction" && id.focus != "simulation")
    fail("identification.focus", "must be prediction or simulation, got '" + id.focus + "'");
  id.initial_guess_scale =
      s.getNumber("initial_guess_scale", false, id.initial_guess_scale, positive, "> 0");
  s.finish();
  if (id.mode == "closed_loop" && !(id.kp > 0.0)) {
    std::ostringstream msg;
    msg << "must be > 0 in closed_loop mode (u = u_prbs - kp theta_m), got " << id.kp;
    fail("identification.kp", msg.str());
  }
  ExperimentConfig probe;
  probe.sample_time = T;
  probe.identification = id;
  try {
    (void)probe.identificationSamples();
  } catch (const std::invalid_argument& e) {
    fail("identification.duration", e.what());
  }
  return id;
}

}  // namespace

const char* ilcLawName(IlcLaw law) noexcept {
  switch (law) {
    case IlcLaw::kNormOptimal:
      return "norm_optimal";
    case IlcLaw::kHeuristic:
      return "heuristic";
    case IlcLaw::kGradient:
      return "gradient";
    case IlcLaw::kConstrained:
      return "constrained";
    case IlcLaw::kModelFree:
      return "model_free";
  }
  return "norm_optimal";  // not reached: every enumerator is handled above
}

const char* ilcSolverName(IlcSolver solver) noexcept {
  switch (solver) {
    case IlcSolver::kRiccati:
      return "riccati";
    case IlcSolver::kLifted:
      return "lifted";
  }
  return "riccati";  // not reached: every enumerator is handled above
}

int ExperimentConfig::trialSamples() const {
  return flexarm::trialSamples(reference.duration, sample_time);
}

int ExperimentConfig::identificationSamples() const {
  const double n = identification.duration / sample_time;
  const double rounded = std::round(n);
  std::ostringstream msg;
  msg.precision(17);
  if (!std::isfinite(n) || rounded < 1.0 || std::abs(n - rounded) > 1e-9 * std::max(1.0, rounded)) {
    msg << "identification.duration " << identification.duration
        << " is not a multiple of sample_time " << sample_time << " (ratio " << n << ")";
    throw std::invalid_argument(msg.str());
  }
  if (rounded < static_cast<double>(kMinIdentificationSamples) ||
      rounded + 1.0 > static_cast<double>(kMaxTrialSamples)) {
    msg << "identification.duration / sample_time = " << rounded << " samples; the "
        << "identification needs " << kMinIdentificationSamples << " to " << kMaxTrialSamples - 1
        << " (the IDL's bound kMaxTrialSamples = " << kMaxTrialSamples << " values per record)";
    throw std::invalid_argument(msg.str());
  }
  return static_cast<int>(rounded);
}

ExperimentConfig parseExperimentConfig(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << "not valid YAML at line " << e.mark.line + 1 << ", column " << e.mark.column + 1 << ": "
        << e.msg;
    fail("document", msg.str());
  }
  Section top(root, "");
  ExperimentConfig cfg;
  cfg.model = parseModel(top.required("model"), "model", true, FlexibleJointParams{});
  // From 1e-4 s (10 kHz) up: the realtime plant and the design tools are checked down to it.
  cfg.sample_time = top.getNumber(
      "sample_time", true, 0.0, [](double v) { return v >= kMinSampleTime; }, ">= 1e-4 s");
  cfg.reference = parseReference(top.required("reference"));
  int samples = 0;
  try {
    samples = cfg.trialSamples();
  } catch (const std::invalid_argument& e) {
    fail("sample_time", e.what());
  }
  if (samples + 1 > kMaxTrialSamples) {
    std::ostringstream msg;
    msg << "reference.duration / sample_time = " << samples << " samples; a trial holds at most "
        << kMaxTrialSamples - 1 << " (the IDL's bound kMaxTrialSamples = " << kMaxTrialSamples
        << " values per record)";
    fail("sample_time", msg.str());
  }
  cfg.lqg = parseLqg(top.required("lqg"));
  cfg.ilc = parseIlc(top.required("ilc"), cfg.reference.duration, samples, cfg.sample_time);
  if (top.has("estimator")) cfg.estimator = parseEstimator(root["estimator"]);
  cfg.simulator.plant = cfg.model;
  if (top.has("simulator")) cfg.simulator = parseSimulator(root["simulator"], cfg.model);
  if (top.has("controller")) cfg.controller = parseController(root["controller"]);
  if (top.has("identification"))
    cfg.identification = parseIdentification(root["identification"], cfg.sample_time);
  top.finish();
  return cfg;
}

ExperimentConfig loadExperimentConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("file", "cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parseExperimentConfig(ss.str());
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), path + ": " + e.what());
  }
}

std::vector<std::string> experimentConfigKeys() {
  std::vector<std::string> keys;
  appendLeafKeys("", keys);
  return keys;
}

ArmEstimatorParams estimatorParams(const ExperimentConfig& cfg) {
  ArmEstimatorParams p;
  p.Ja = cfg.estimator.Ja > 0.0 ? cfg.estimator.Ja : cfg.model.Ja;
  p.k = cfg.estimator.k > 0.0 ? cfg.estimator.k : cfg.model.k;
  p.r = cfg.model.r;
  p.fa = cfg.estimator.fa >= 0.0 ? cfg.estimator.fa : cfg.model.b;
  p.T = cfg.sample_time;
  p.R1 = cfg.estimator.R1;
  p.R2 = cfg.estimator.R2;
  return p;
}

}  // namespace flexarm
