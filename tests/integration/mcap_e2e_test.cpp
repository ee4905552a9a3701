// End-to-end: the recorder's run.mcap of a short experiment (flexarm-run --iterations 3
// --skip-identify, DDS domain 152), read with the test reader (mcap_test_reader.hpp) and
// checked against run.db: complete (summary and footer), one omgidl schema per type and one
// cdr channel per topic, every sensor row of the used attempts an MCAP message of the same
// values, and per topic at least as many messages as run.db has rows.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "cdr_sample.hpp"
#include "dds/idl_types.hpp"
#include "e2e_support.hpp"
#include "flexarm_idl/idl_source.hpp"
#include "mcap_test_reader.hpp"
#include "used_sensor_rows.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::Db;
using flexarm::e2e::RunResult;
namespace mcap = flexarm::recorder::mcap_test;

using SampleKey = std::tuple<std::uint32_t, std::int32_t, std::uint32_t, std::uint32_t>;

// The sensor rows of run.db's used attempts, by (plant, trial, attempt, idx).
std::map<SampleKey, ilc::SensorSample> sensorRows(const fs::path& db_path) {
  std::map<SampleKey, ilc::SensorSample> rows;
  for (const ilc::SensorSample& s : flexarm::e2e::usedSensorRows(db_path))
    rows[{s.plant_id(), s.trial(), s.attempt(), s.index()}] = s;
  return rows;
}

TEST(McapE2E, RunMcapHoldsEveryTopicAndEveryStoredSensorSample) {
  const RunResult r =
      flexarm::e2e::runFlexarm("e2e_mcap", 152, "--iterations 3 --skip-identify", 240);
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path path = r.out / "run.mcap";
  ASSERT_TRUE(fs::exists(path)) << r.output;
  EXPECT_FALSE(fs::exists(r.out / "run.1.mcap")) << "one recorder, one file";

  // Complete: Data End, summary, footer, every index consistent.
  mcap::ReadFile f;
  try {
    f = mcap::readMcap(mcap::readBytes(path.string()), mcap::Mode::kComplete);
  } catch (const std::exception& e) {
    FAIL() << path << ": " << e.what();
  }
  EXPECT_EQ(f.library, "flexarm-recorder");
  std::map<std::string, std::uint16_t> channel;  // topic -> id
  for (const auto& [id, ch] : f.channels) {
    channel[ch.topic] = id;
    EXPECT_EQ(ch.encoding, "cdr") << ch.topic;
    EXPECT_EQ(f.schemas.at(ch.schema_id).encoding, "omgidl") << ch.topic;
    EXPECT_EQ(f.schemas.at(ch.schema_id).data, ilc::idlSource()) << ch.topic;
  }
  ASSERT_EQ(channel.count("flexarm/sensor"), 1u);
  EXPECT_EQ(f.schemas.at(f.channels.at(channel.at("flexarm/sensor")).schema_id).name,
            "ilc::SensorSample");
  // At least a chunk per trial (written at each trial's end), all zstd.
  EXPECT_GE(f.chunks.size(), 4u);
  for (const mcap::ReadChunk& c : f.chunks) EXPECT_EQ(c.compression, "zstd");

  // Times: the writer's source timestamp, then this host's reception, within the run.
  const auto& st = *f.statistics;
  EXPECT_GT(st.start_time, 1'600'000'000ULL * 1'000'000'000ULL) << "ns since the Unix epoch";
  EXPECT_LT(st.end_time - st.start_time, static_cast<std::uint64_t>(r.seconds * 1e9) + 1);
  std::map<std::uint16_t, std::uint64_t> count;
  std::map<SampleKey, std::vector<ilc::SensorSample>> sensors;
  for (const mcap::ReadMessage& m : f.messages) {
    ++count[m.channel];
    EXPECT_LE(m.publish_time, m.log_time) << "channel " << m.channel << " #" << m.sequence;
    EXPECT_EQ(m.sequence, count[m.channel]) << "channel " << m.channel;
    if (m.channel == channel.at("flexarm/sensor")) {
      const ilc::SensorSample s = mcap::deserialize<ilc::SensorSample>(m.data);
      sensors[{s.plant_id(), s.trial(), s.attempt(), s.index()}].push_back(s);
    }
  }

  // Every sensor row of the used attempts is a message of the same values; a row filled from
  // the PlantTrial record (its live sample never reached the recorder: meta filled_rows)
  // is the only exception.
  Db db(r.out / "run.db");
  const std::map<SampleKey, ilc::SensorSample> rows = sensorRows(r.out / "run.db");
  ASSERT_EQ(rows.size(), 4u * 376u);
  std::size_t missing = 0;
  for (const auto& [key, row] : rows) {
    const auto it = sensors.find(key);
    if (it == sensors.end()) {
      ++missing;
      continue;
    }
    for (const ilc::SensorSample& s : it->second) {
      EXPECT_EQ(s, row) << "trial " << row.trial() << " attempt " << row.attempt() << " index "
                        << row.index();
    }
  }
  const std::string filled = db.text("SELECT value FROM meta WHERE key = 'filled_rows'");
  int filled_sensor = 0, filled_command = 0, filled_estimate = 0;
  ASSERT_EQ(std::sscanf(filled.c_str(), "sensor=%d,command=%d,estimate=%d", &filled_sensor,
                        &filled_command, &filled_estimate),
            3)
      << filled;
  EXPECT_LE(missing, static_cast<std::size_t>(filled_sensor)) << filled;
  std::cout << "[ mcap     ] " << fs::file_size(path) << " bytes, " << f.messages.size()
            << " messages in " << f.chunks.size() << " chunks; " << sensors.size()
            << " sensor samples, " << rows.size() << " sensor rows of used attempts, " << missing
            << " not in run.mcap (" << filled << ")\n";

  // Per topic, at least as many messages as rows (each message is stored once at most; the
  // loop tables' filled rows did not come live).
  auto messages = [&](const char* topic) -> double {
    return static_cast<double>(count[channel.at(topic)]);
  };
  EXPECT_GE(messages("flexarm/sensor") + filled_sensor, db.scalar("SELECT COUNT(*) FROM sensor"));
  EXPECT_GE(messages("flexarm/command") + filled_command,
            db.scalar("SELECT COUNT(*) FROM command"));
  EXPECT_GE(messages("flexarm/arm_estimate") + filled_estimate,
            db.scalar("SELECT COUNT(*) FROM estimate"));
  EXPECT_GE(messages("flexarm/plant_trial"), db.scalar("SELECT COUNT(*) FROM plant_trial"));
  EXPECT_GE(messages("flexarm/estimate_trial"), db.scalar("SELECT COUNT(*) FROM estimate_trial"));
  EXPECT_GE(messages("flexarm/command_trial"), db.scalar("SELECT COUNT(*) FROM command_trial"));
  EXPECT_GE(messages("flexarm/ilc_input"),
            db.scalar("SELECT COUNT(DISTINCT plant_id || ':' || iteration) FROM ilc_input"));
  EXPECT_GE(messages("flexarm/trial_control"), db.scalar("SELECT COUNT(*) FROM control"));
  EXPECT_GE(messages("flexarm/trial_state"), db.scalar("SELECT COUNT(*) FROM trial_state"));
  EXPECT_GE(messages("flexarm/status"), db.scalar("SELECT COUNT(*) FROM status"));
  EXPECT_GT(messages("flexarm/plant_trial"), 0.0);
  EXPECT_GT(messages("flexarm/trial_control"), 0.0);

  // The recorder's log names the file and closes it.
  const std::string log = flexarm::e2e::readFile(r.out / "logs" / "recorder.log");
  EXPECT_NE(log.find(path.string()), std::string::npos) << log;
  EXPECT_NE(log.find("chunks, closed"), std::string::npos) << log;
}

}  // namespace
