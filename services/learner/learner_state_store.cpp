#include "learner/learner_state_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace flexarm::learner {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader = "flexarm-learner-state 1";
constexpr const char* kHeader2 = "flexarm-learner-state 2";

std::string hex(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
}

// A whole-line number (decimal or hexadecimal float); false when the line is not one.
bool parseNumber(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size();
}

// "key value" with the expected key; returns the value text.
std::string field(const std::string& path, int line, const std::string& text,
                  const std::string& key) {
  const std::string prefix = key + " ";
  if (text.compare(0, prefix.size(), prefix) != 0)
    fail(path, line, "expected '" + key + " <value>', got '" + text + "'");
  return text.substr(prefix.size());
}

}  // namespace

std::string learnerStatePath(const std::string& dir, std::uint32_t plant_id) {
  return (fs::path(dir) / ("plant_" + std::to_string(plant_id) + ".state")).string();
}

void saveLearnerState(const std::string& dir, const LearnerState& state) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create: " + ec.message());
  const std::string path = learnerStatePath(dir, state.plant_id);
  const std::string tmp = path + ".tmp";
  const bool v2 = state.adjoint ||
                  (state.learning_iteration >= 0 && state.learning_iteration != state.iteration);
  std::ostringstream text;
  text << (v2 ? kHeader2 : kHeader) << "\n"
       << "plant_id " << state.plant_id << "\n"
       << "iteration " << state.iteration << "\n"
       << "sample_time " << hex(state.sample_time) << "\n"
       << "samples " << state.U.size() << "\n";
  if (v2) {
    text << "purpose " << (state.adjoint ? "adjoint" : "learning") << "\n"
         << "learning_iteration " << state.learning_iteration << "\n";
  }
  for (Eigen::Index t = 0; t < state.U.size(); ++t) text << hex(state.U(t)) << "\n";
  if (v2 && state.adjoint)
    for (Eigen::Index t = 0; t < state.E.size(); ++t) text << hex(state.E(t)) << "\n";
  const std::string bytes = text.str();

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(tmp + ": cannot open: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error(tmp + ": write failed: " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw std::runtime_error(tmp + ": cannot flush: " + std::strerror(errno));
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path + ": cannot replace: " + std::strerror(errno));
}

std::optional<LearnerState> loadLearnerState(const std::string& dir, std::uint32_t plant_id,
                                             int samples, double sample_time) {
  const std::string path = learnerStatePath(dir, plant_id);
  std::ifstream in(path);
  if (!in) {
    if (!fs::exists(path)) return std::nullopt;
    throw std::runtime_error(path + ": cannot be read");
  }
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  auto line = [&](int i) -> const std::string& {
    if (i >= static_cast<int>(lines.size())) fail(path, i + 1, "the file ends early");
    return lines[static_cast<std::size_t>(i)];
  };
  const bool v2 = line(0) == kHeader2;
  if (line(0) != kHeader && !v2)
    fail(path, 1,
         "not a learner state file (expected '" + std::string(kHeader) + "' or '" + kHeader2 +
             "', got '" + line(0) + "')");
  LearnerState s;
  double v = 0.0;
  const std::string id = field(path, 2, line(1), "plant_id");
  if (!parseNumber(id, v) || v != std::floor(v) || v < 0 || v > 4294967295.0)
    fail(path, 2, "plant_id = " + id + ": not a plant id");
  if (static_cast<std::uint32_t>(v) != plant_id)
    fail(path, 2,
         "plant_id = " + id + ": the file is for another plant than " + std::to_string(plant_id));
  s.plant_id = plant_id;
  const std::string it = field(path, 3, line(2), "iteration");
  if (!parseNumber(it, v) || v != std::floor(v) || v < 0 || v > 2147483647.0)
    fail(path, 3, "iteration = " + it + ": must be an integer >= 0");
  s.iteration = static_cast<std::int32_t>(v);
  const std::string ts = field(path, 4, line(3), "sample_time");
  if (!parseNumber(ts, s.sample_time) || s.sample_time != sample_time)
    fail(path, 4, "sample_time = " + ts + ": the configuration's is " + hex(sample_time));
  const std::string ns = field(path, 5, line(4), "samples");
  if (!parseNumber(ns, v) || v != samples)
    fail(path, 5, "samples = " + ns + ": the configuration's N is " + std::to_string(samples));
  int first = 5;  // the line index of u[0]
  if (v2) {
    const std::string purpose = field(path, 6, line(5), "purpose");
    if (purpose != "learning" && purpose != "adjoint")
      fail(path, 6, "purpose = " + purpose + ": must be learning or adjoint");
    s.adjoint = purpose == "adjoint";
    const std::string li = field(path, 7, line(6), "learning_iteration");
    if (!parseNumber(li, v) || v != std::floor(v) || v < 0 || v > s.iteration ||
        (s.adjoint && v >= s.iteration))
      fail(path, 7,
           "learning_iteration = " + li + ": must be an integer in 0 .. " +
               std::to_string(s.adjoint ? s.iteration - 1 : s.iteration));
    s.learning_iteration = static_cast<std::int32_t>(v);
    first = 7;
  } else {
    s.learning_iteration = s.iteration;
  }
  const int vectors = s.adjoint ? 2 : 1;
  if (static_cast<int>(lines.size()) != first + vectors * samples)
    fail(path, static_cast<int>(lines.size()),
         std::to_string(static_cast<int>(lines.size()) - first) + " values, expected " +
             (s.adjoint ? "2 N = " + std::to_string(2 * samples) + " (U and E)"
                        : "N = " + std::to_string(samples)));
  const auto read = [&](Eigen::VectorXd& out, int from, const char* name) {
    out.resize(samples);
    for (int t = 0; t < samples; ++t) {
      const std::string& text = line(from + t);
      if (!parseNumber(text, v) || !std::isfinite(v))
        fail(path, from + t + 1,
             std::string(name) + "[" + std::to_string(t) + "] = " + text + ": not a finite number");
      out(t) = v;
    }
  };
  read(s.U, first, "u");
  if (s.adjoint) read(s.E, first + samples, "e");
  return s;
}

}  // namespace flexarm::learner
