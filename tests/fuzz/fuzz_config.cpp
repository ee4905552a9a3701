// libFuzzer target: parseExperimentConfig on arbitrary text. It must return a config or throw
// ConfigError whose message names its key (e.key() appears in e.what()); anything else (a
// crash, a hang, another exception, a rejection that does not say where) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "config/experiment_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const flexarm::ExperimentConfig cfg = flexarm::parseExperimentConfig(text);
    (void)cfg.trialSamples();
  } catch (const flexarm::ConfigError& e) {
    const std::string what = e.what();
    if (e.key().empty() || what.find(e.key()) == std::string::npos) {
      std::fprintf(stderr, "ConfigError without its key: key '%s', message '%s'\n",
                   e.key().c_str(), what.c_str());
      std::abort();
    }
  }
  return 0;
}
