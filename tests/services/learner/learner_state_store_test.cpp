#include "learner/learner_state_store.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace flexarm::learner {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("learner_state_" + name);
  fs::remove_all(d);
  return d;
}

LearnerState example() {
  LearnerState s;
  s.plant_id = 3;
  s.iteration = 7;
  s.sample_time = 0.016;
  s.U = Eigen::VectorXd(4);
  s.U << 0.1, -1.0 / 3.0, 5e-300, std::nextafter(2.0, 3.0);  // values printf("%g") would round
  return s;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One edit of a good state file: the first `from` replaced by `to`.
struct Edit {
  std::string from, to;
  std::string expect;  // in the loader's message
};

// Writes `good` with each edit to `path` in turn: the loader refuses every one, its message
// holding the edit's `expect`.
void expectEachEditRefused(const fs::path& dir, const std::string& path, const std::string& good,
                           const std::vector<Edit>& edits) {
  for (const Edit& c : edits) {
    std::string text = good;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from << " in\n" << good;
    text.replace(at, c.from.size(), c.to);
    std::ofstream(path) << text;
    try {
      loadLearnerState(dir.string(), 3, 4, 0.016);
      ADD_FAILURE() << "accepted: " << c.to;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
}

TEST(LearnerStateStore, RoundTripIsExact) {
  const fs::path dir = freshDir("roundtrip");
  EXPECT_FALSE(loadLearnerState(dir.string(), 3, 4, 0.016).has_value()) << "no file: no state";
  saveLearnerState(dir.string(), example());
  const auto got = loadLearnerState(dir.string(), 3, 4, 0.016);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->plant_id, 3u);
  EXPECT_EQ(got->iteration, 7);
  EXPECT_EQ(got->sample_time, 0.016);
  ASSERT_EQ(got->U.size(), 4);
  for (int t = 0; t < 4; ++t) EXPECT_EQ(got->U(t), example().U(t)) << t;  // bit for bit
  EXPECT_FALSE(fs::exists(learnerStatePath(dir.string(), 3) + ".tmp"));

  // A second save replaces the first.
  LearnerState next = example();
  next.iteration = 8;
  next.U *= 2.0;
  saveLearnerState(dir.string(), next);
  EXPECT_EQ(loadLearnerState(dir.string(), 3, 4, 0.016)->iteration, 8);
}

// Each malformed file is refused with the file, the line and what is wrong.
TEST(LearnerStateStore, MalformedFilesNameLineFieldAndValue) {
  const fs::path dir = freshDir("malformed");
  saveLearnerState(dir.string(), example());
  const std::string path = learnerStatePath(dir.string(), 3);
  const std::string good = read(path);
  expectEachEditRefused(
      dir, path, good,
      {{"flexarm-learner-state 1", "something else", path + ":1: not a learner state file"},
       {"plant_id 3", "plant_id 4", path + ":2: plant_id = 4"},
       {"iteration 7", "iteration -2", path + ":3: iteration = -2"},
       {"iteration 7", "iteration seven", path + ":3: iteration = seven"},
       {"samples 4", "samples 5", path + ":5: samples = 5"},
       {"0x1.999999999999ap-4", "nan", path + ":6: u[0] = nan"},
       {"0x1.999999999999ap-4", "0.1abc", path + ":6: u[0] = 0.1abc"}});
  // Another configuration's sample time, and a file that ends early.
  std::ofstream(path) << good;
  EXPECT_THROW(loadLearnerState(dir.string(), 3, 4, 0.001), std::runtime_error);
  std::ofstream(path) << good.substr(0, good.rfind('\n', good.size() - 2) + 1);
  try {
    loadLearnerState(dir.string(), 3, 4, 0.016);
    ADD_FAILURE() << "a file with 3 of 4 values accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("3 values, expected N = 4"), std::string::npos)
        << e.what();
  }
}

// A learner waiting for an adjoint trial (model_free) writes version 2: the purpose, the
// learning iteration and E of the learning trial before it, bit for bit; a learning trial
// whose number is not its iteration too. Version 2's own fields are checked.
TEST(LearnerStateStore, AdjointStateRoundTripsAndIsChecked) {
  const fs::path dir = freshDir("adjoint");
  LearnerState s = example();
  s.adjoint = true;
  s.learning_iteration = 3;
  s.E = Eigen::VectorXd(4);
  s.E << -0.25, 1.0 / 7.0, 1e-310, 2.5;
  saveLearnerState(dir.string(), s);
  const std::string path = learnerStatePath(dir.string(), 3);
  const std::string good = read(path);
  EXPECT_EQ(good.rfind("flexarm-learner-state 2\n", 0), 0u) << good;
  auto got = loadLearnerState(dir.string(), 3, 4, 0.016);
  ASSERT_TRUE(got.has_value());
  EXPECT_TRUE(got->adjoint);
  EXPECT_EQ(got->learning_iteration, 3);
  EXPECT_EQ(got->U, s.U);
  EXPECT_EQ(got->E, s.E);
  s.adjoint = false;
  s.iteration = 8;
  s.learning_iteration = 4;
  saveLearnerState(dir.string(), s);
  got = loadLearnerState(dir.string(), 3, 4, 0.016);
  EXPECT_FALSE(got->adjoint);
  EXPECT_EQ(got->learning_iteration, 4);
  EXPECT_EQ(got->E.size(), 0);
  // Version 1 files read as learning trials of iteration = trial.
  saveLearnerState(dir.string(), example());
  EXPECT_EQ(loadLearnerState(dir.string(), 3, 4, 0.016)->learning_iteration, 7);
  expectEachEditRefused(
      dir, path, good,
      {{"purpose adjoint", "purpose maybe", ":6: purpose = maybe"},
       {"learning_iteration 3", "learning_iteration 7", ":7: learning_iteration = 7"},
       {"0x1.4p+1\n", "inf\n", "e[3] = inf"}});
  std::ofstream(path) << good.substr(0, good.rfind('\n', good.size() - 2) + 1);
  try {
    loadLearnerState(dir.string(), 3, 4, 0.016);
    ADD_FAILURE() << "an adjoint state with 7 of 8 values accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("7 values, expected 2 N = 8"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace flexarm::learner
