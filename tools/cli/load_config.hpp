// The experiment configuration for a command-line tool: one place that loads it and reports a bad
// file the same way in every tool.
#pragma once

#include <cstdio>
#include <string>

#include "config/experiment_config.hpp"

namespace flexarm::cli {

/// Loads `path` into `out`. On a ConfigError (the message names the file, the key and the value)
/// prints `prefix` and the message to stderr and returns false; the tool then exits with 2, the
/// exit code of a usage error. Other exceptions propagate.
inline bool loadConfigOrReport(const std::string& path, ExperimentConfig& out,
                               const char* prefix = "") {
  try {
    out = loadExperimentConfig(path);
    return true;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s%s\n", prefix, e.what());
    return false;
  }
}

}  // namespace flexarm::cli
