// exportRunDbToMcap on small run databases written with RunDatabase: every row a message of
// the right channel, type and values, the records rebuilt from their rows, the times those of
// run.db in order, a schema 2 file read as learning trials; and the errors, which name the file,
// the column and the value. Files are read back with the test reader of the recorder's MCAP
// tests (mcap_test_reader.hpp, independent of the writer).
#include "export_mcap/run_db_export.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "cdr_sample.hpp"
#include "mcap_test_reader.hpp"
#include "recorder_db/run_database.hpp"

namespace fs = std::filesystem;
namespace db = flexarm::recorder_db;
namespace mcap = flexarm::recorder::mcap_test;
using flexarm::tools::exportRunDbToMcap;

namespace {

std::string paperConfig() {
  std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class RunDbExport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("flexarm_export_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  fs::path dbPath() const { return dir_ / "run.db"; }
  fs::path mcapPath() const { return dir_ / "run.mcap"; }

  // Trial 0, attempt 1, of 3 samples (t = 0, 1, 2) and its records, plus a control, a state
  // and a status; sample 1 filled from the record (stamp 0).
  void writeRun() {
    db::RunDatabase d(dbPath().string());
    d.set_meta("config", paperConfig());
    for (std::uint32_t t = 0; t < 3; ++t) {
      const std::uint64_t stamp = kStart + kT * t;
      d.insert(db::SensorRow{0, 0, 1, t, t == 1 ? 0 : stamp, 0.1 * t, 0.2 * t, 0.3 * t});
      d.insert(db::CommandRow{0, 0, 1, t, stamp, 1.0 + t, 2.0 + t, 3.0 + t});
      d.insert(db::EstimateRow{0, 0, 1, t, 0.01 * t});
      d.insert(db::AppliedInputRow{0, 0, 1, t, 3.0 + t});
      d.insert(db::TrialEstimateRow{0, 0, 1, t, 0.02 * t});
      d.insert(db::IlcInputRow{0, 1, t, -0.5 * t});
    }
    d.insert(db::PlantTrialRow{0, 0, 1, "completed", kStart, kEnd, 0, "", 3});
    d.insert(db::EstimateTrialRow{0, 0, 1, "kalman", 3, 2, "0,2"});
    d.insert(db::CommandTrialRow{0, 0, 1, 3, 3});
    d.insert(db::ControlRow{kStart - 100, 0, 0, 1, "start", 2, "learning", 0});
    d.insert(db::ControlRow{kEnd + 100, 0, 1, 1, "reset", 2, "learning", 1});
    d.insert(db::TrialStateRow{kStart - 50, 0, 0, 1, "running", 0});
    d.insert(db::StatusRow{kStart + 20'000'000, "controller", 0, 1, 10, 0, 9, ""});
    d.flush();
  }

  void sql(const std::string& statement) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(dbPath().c_str(), &h), SQLITE_OK);
    char* err = nullptr;
    EXPECT_EQ(sqlite3_exec(h, statement.c_str(), nullptr, nullptr, &err), SQLITE_OK)
        << (err != nullptr ? err : "") << "\n"
        << statement;
    sqlite3_free(err);
    sqlite3_close(h);
  }

  // The exported file, read back completely.
  mcap::ReadFile read() {
    return mcap::readMcap(mcap::readBytes(mcapPath().string()), mcap::Mode::kComplete);
  }

  // The messages of `topic`, deserialized.
  template <class T>
  std::vector<T> messages(const mcap::ReadFile& f, const std::string& topic,
                          std::vector<std::uint64_t>* times = nullptr) {
    std::uint16_t id = 0;
    for (const auto& [cid, ch] : f.channels)
      if (ch.topic == topic) id = cid;
    std::vector<T> out;
    for (const mcap::ReadMessage& m : f.messages) {
      if (m.channel != id) continue;
      out.push_back(mcap::deserialize<T>(m.data));
      if (times != nullptr) times->push_back(m.log_time);
      EXPECT_EQ(m.log_time, m.publish_time) << topic;
    }
    return out;
  }

  static constexpr std::uint64_t kStart = 5'000'000'000;  // CLOCK_MONOTONIC [ns]
  static constexpr std::uint64_t kT = 16'000'000;         // paper.yaml's T
  static constexpr std::uint64_t kEnd = kStart + 3 * kT;
  fs::path dir_;
};

TEST_F(RunDbExport, EveryRowIsAMessageOfItsTopicWithItsValues) {
  writeRun();
  const flexarm::tools::McapExportResult r =
      exportRunDbToMcap(dbPath().string(), mcapPath().string());
  EXPECT_EQ(r.schema_version, 3);
  // 3 sensor + 3 command + 3 estimate + 1 input + 3 records + 2 controls + 1 state + 1 status.
  EXPECT_EQ(r.messages, 17u);
  EXPECT_EQ(r.topic.at("flexarm/sensor"), 3u);
  EXPECT_EQ(r.topic.count("flexarm/plant_diagnostics"), 0u);

  const mcap::ReadFile f = read();
  EXPECT_EQ(f.library, "flexarm-export-mcap");
  EXPECT_EQ(f.channels.size(), 11u) << "one channel per topic, as the recorder's";
  EXPECT_EQ(f.messages.size(), 17u);
  for (std::size_t i = 1; i < f.messages.size(); ++i)
    EXPECT_LE(f.messages[i - 1].log_time, f.messages[i].log_time) << "in time order";

  std::vector<std::uint64_t> times;
  const auto sensor = messages<ilc::SensorSample>(f, "flexarm/sensor", &times);
  ASSERT_EQ(sensor.size(), 3u);
  EXPECT_EQ(sensor[2].stamp_ns(), kStart + 2 * kT);
  EXPECT_DOUBLE_EQ(sensor[2].theta_a_encoder(), 0.3 * 2);
  // The filled sample keeps its stamp 0; its time is start_ns + idx T (T = 0.016 s).
  EXPECT_EQ(sensor[1].index(), 1u);
  EXPECT_EQ(sensor[1].stamp_ns(), 0u);
  EXPECT_EQ(times[1], kStart + kT);

  const auto record = messages<ilc::PlantTrial>(f, "flexarm/plant_trial", &times);
  ASSERT_EQ(record.size(), 1u);
  EXPECT_EQ(times.back(), kEnd) << "a record at its end_ns";
  EXPECT_EQ(record[0].outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(record[0].theta_m(), (std::vector<double>{0.0, 0.1, 0.2}));
  EXPECT_EQ(record[0].u(), (std::vector<double>{3.0, 4.0, 5.0}));

  const auto estimate = messages<ilc::EstimateTrial>(f, "flexarm/estimate_trial");
  ASSERT_EQ(estimate.size(), 1u);
  EXPECT_EQ(estimate[0].estimator().to_string(), "kalman");
  EXPECT_EQ(estimate[0].missing(), (std::vector<std::uint32_t>{0, 2}));
  EXPECT_EQ(estimate[0].theta_a_hat(), (std::vector<double>{0.0, 0.02, 0.04}));

  const auto commands = messages<ilc::CommandTrial>(f, "flexarm/command_trial");
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].u_ilc(), (std::vector<double>{2.0, 3.0, 4.0}));
  EXPECT_EQ(commands[0].sensor_stamp_ns(),
            (std::vector<std::uint64_t>{kStart, kStart + kT, kStart + 2 * kT}));

  const auto input = messages<ilc::IlcInput>(f, "flexarm/ilc_input", &times);
  ASSERT_EQ(input.size(), 1u);
  EXPECT_EQ(input[0].iteration(), 1);
  EXPECT_DOUBLE_EQ(input[0].sample_time(), 0.016) << "from the run's configuration";
  EXPECT_EQ(input[0].u(), (std::vector<double>{0.0, -0.5, -1.0}));
  EXPECT_EQ(input[0].purpose(), ilc::TRIAL_LEARNING);
  EXPECT_EQ(input[0].learning_iteration(), 1);
  EXPECT_EQ(times.back(), kEnd + 100) << "at the first control of its trial";

  const auto control = messages<ilc::TrialControl>(f, "flexarm/trial_control");
  ASSERT_EQ(control.size(), 2u);
  EXPECT_EQ(control[0].command(), ilc::TRIAL_START);
  EXPECT_EQ(control[1].command(), ilc::TRIAL_RESET);
  EXPECT_EQ(control[1].iteration(), 1);
  const auto state = messages<ilc::TrialState>(f, "flexarm/trial_state");
  ASSERT_EQ(state.size(), 1u);
  EXPECT_EQ(state[0].phase(), ilc::PHASE_RUNNING);
  const auto status = messages<ilc::ServiceStatus>(f, "flexarm/status");
  ASSERT_EQ(status.size(), 1u);
  EXPECT_EQ(status[0].role(), ilc::ROLE_CONTROLLER);
  EXPECT_EQ(status[0].messages_out(), 9u);
}

TEST_F(RunDbExport, ASchema2FileGivesLearningTrialsOfTheirOwnNumber) {
  writeRun();
  sql("ALTER TABLE control DROP COLUMN purpose; ALTER TABLE control DROP COLUMN iteration; "
      "UPDATE meta SET value = '2' WHERE key = 'schema_version';");
  flexarm::recorder::McapOptions lz4;
  lz4.compression = flexarm::recorder::McapCompression::kLz4;
  const auto r = exportRunDbToMcap(dbPath().string(), mcapPath().string(), lz4);
  EXPECT_EQ(r.schema_version, 2);
  const mcap::ReadFile f = read();
  for (const mcap::ReadChunk& c : f.chunks) EXPECT_EQ(c.compression, "lz4");
  const auto control = messages<ilc::TrialControl>(f, "flexarm/trial_control");
  ASSERT_EQ(control.size(), 2u);
  for (const ilc::TrialControl& c : control) {
    EXPECT_EQ(c.purpose(), ilc::TRIAL_LEARNING);
    EXPECT_EQ(c.iteration(), c.trial());
  }
}

// What the export refuses: the message names the file, the field and the value; no
// half-written file is the caller's (flexarm-export-mcap removes it).
TEST_F(RunDbExport, RefusesWhatItCannotExportNamingTheFieldAndTheValue) {
  auto message = [&](const std::string& out) -> std::string {
    try {
      exportRunDbToMcap(dbPath().string(), out);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(mcapPath().string()).find("cannot open the run database read-only"),
            std::string::npos);

  writeRun();
  sql("UPDATE meta SET value = '7' WHERE key = 'schema_version';");
  std::string m = message((dir_ / "a.mcap").string());
  EXPECT_NE(m.find("meta.schema_version is '7', expected 2 or 3"), std::string::npos) << m;
  EXPECT_NE(m.find(dbPath().string()), std::string::npos) << m;

  sql("UPDATE meta SET value = '3' WHERE key = 'schema_version';"
      "UPDATE control SET command = 'launch' WHERE command = 'start';");
  m = message((dir_ / "b.mcap").string());
  EXPECT_NE(m.find("control.command is 'launch', expected one of start"), std::string::npos) << m;

  sql("UPDATE control SET command = 'start' WHERE command = 'launch';"
      "UPDATE estimate_trial SET missing_indices = '0,x';");
  m = message((dir_ / "c.mcap").string());
  EXPECT_NE(m.find("estimate_trial.missing_indices is '0,x'"), std::string::npos) << m;

  sql("UPDATE estimate_trial SET missing_indices = '0,2';");
  std::ofstream(dir_ / "exists.mcap") << "x";
  m = message((dir_ / "exists.mcap").string());
  EXPECT_NE(m.find("exists.mcap"), std::string::npos) << "an existing file is never overwritten";
  EXPECT_EQ(fs::file_size(dir_ / "exists.mcap"), 1u);

  sql("UPDATE meta SET value = 'sample_time: -1' WHERE key = 'config';");
  m = message((dir_ / "d.mcap").string());
  EXPECT_NE(m.find("meta config"), std::string::npos) << m;
}

}  // namespace
