// End-to-end: flexarm-run --capture (DDS domain 169) records the run's RTPS traffic on lo, and
// tshark's RTPS dissector reads the flexarm topics back from the file: the discovery DATA(w)
// of flexarm/sensor names the plant's sensor writer (its GUID), and the user DATA
// submessages of that writer (the GUID prefix of their message and their writer entity id)
// carry every SensorSample of the run, trial by trial, index 0 .. N, decoded from their CDR
// bytes. Skipped only when tshark cannot capture on lo here.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kDomain = 169;
constexpr int kIterations = 1;      // trials 0 and 1
constexpr unsigned kSamples = 376;  // N + 1 of deploy/config/paper.yaml (6 s at 16 ms)

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

// "00:01:00:00:..." or "0001..." -> bytes.
std::vector<std::uint8_t> hexBytes(std::string hex) {
  std::string digits;
  for (char c : hex)
    if (std::isxdigit(static_cast<unsigned char>(c))) digits += c;
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < digits.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
  return out;
}

std::uint32_t u32le(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
         static_cast<std::uint32_t>(b[at + 2]) << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
}

std::string tshark(const fs::path& file, const std::string& filter,
                   const std::vector<std::string>& fields) {
  std::string cmd =
      "tshark -r '" + file.string() + "' -Y '" + filter + "' -T fields -E separator=/t";
  for (const std::string& f : fields) cmd += " -e " + f;
  // tshark's messages (its warning about running as root) apart from the fields
  const flexarm::e2e::CommandResult r = flexarm::e2e::runCommand("(" + cmd + " 2>/dev/null)");
  EXPECT_EQ(r.status, 0) << cmd << "\n" << r.out;
  return r.out;
}

TEST(CaptureE2E, TsharkDecodesTheSensorSamplesOfTheRun) {
  // Can tshark capture on lo at all (the capture permission, dumpcap)?
  const fs::path probe = fs::path(::testing::TempDir()) / "flexarm_capture_probe.pcapng";
  const flexarm::e2e::CommandResult p = flexarm::e2e::runCommand(
      "timeout 30 tshark -i lo -f 'udp port 9' -a duration:1 -w '" + probe.string() + "'");
  if (p.status != 0 || !fs::exists(probe)) GTEST_SKIP() << "tshark cannot capture on lo: " << p.out;

  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_e2e_capture";
  const fs::path file = out / "run.pcapng";
  const flexarm::e2e::RunResult r = flexarm::e2e::runFlexarm(
      "e2e_capture", kDomain,
      "--iterations " + std::to_string(kIterations) + " --skip-identify --capture " + file.string(),
      240);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(file)) << r.output;
  const nlohmann::json& c = r.summary.at("capture");
  EXPECT_EQ(c.at("complete"), true) << c.dump();
  EXPECT_EQ(c.at("filter"), "udp portrange 49650-49899");  // 7400 + 250 * 169, 250 ports
  EXPECT_GT(c.at("packets").get<long>(), 0) << c.dump();
  EXPECT_EQ(c.at("bytes").get<std::uintmax_t>(), fs::file_size(file));

  // Discovery: the writers of flexarm/sensor. A datagram may carry several DATA(w), each with
  // its topic name and its endpoint GUID (16 bytes: the participant's 12-byte prefix, then the
  // 4-byte entity id); tshark lists both fields in submessage order.
  std::set<std::string> sensor_writers;  // "prefix/entity id" in hex
  for (const std::string& l : lines(tshark(file,
                                           "rtps.sm.wrEntityId == 0x000003c2 && "
                                           "rtps.param.topicName == \"flexarm/sensor\"",
                                           {"rtps.param.topicName", "rtps.param.endpoint_guid"}))) {
    const std::vector<std::string> f = split(l, '\t');
    ASSERT_EQ(f.size(), 2u) << l;
    const std::vector<std::string> names = split(f[0], ','), guids = split(f[1], ',');
    ASSERT_EQ(names.size(), guids.size()) << "one topic name and one GUID per DATA(w): " << l;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::vector<std::uint8_t> g = hexBytes(guids[i]);
      ASSERT_EQ(g.size(), 16u) << guids[i];
      if (names[i] != "flexarm/sensor") continue;
      std::ostringstream prefix, entity;
      for (int b = 0; b < 12; ++b) prefix << std::hex << std::setw(2) << std::setfill('0') << +g[b];
      for (int b = 12; b < 16; ++b)
        entity << std::hex << std::setw(2) << std::setfill('0') << +g[b];
      sensor_writers.insert(prefix.str() + "/" + entity.str());
    }
  }
  ASSERT_EQ(sensor_writers.size(), 1u) << "one plant, one sensor writer";
  const std::string writer = *sensor_writers.begin();
  const std::string prefix = writer.substr(0, 24);
  const std::string entity = writer.substr(25);

  // User DATA (submessage 0x15) of that writer: the message's source GUID prefix and the
  // submessage's writer entity id. Decoded from the CDR payload: tshark gives the encapsulation
  // kind (0x0001, CDR little endian) apart from the serialized data, which is SensorSample
  // plant_id, trial, attempt, index (u32 at 0, 4, 8, 12), stamp_ns (u64 at 16), theta_m,
  // arm_acc, theta_a_encoder (doubles at 24, 32, 40): 48 bytes.
  const std::string data =
      tshark(file, "rtps.sm.id == 0x15 && rtps.sm.wrEntityId == 0x" + entity,
             {"rtps.guidPrefix.src", "rtps.sm.seqNumber", "rtps.param.serialize.encap_kind",
              "rtps.issueData", "rtps.param.topicName"});
  std::map<std::int32_t, std::set<std::uint32_t>> indices;  // trial -> sample indices
  std::set<long long> sequence_numbers;
  std::size_t submessages = 0, datagrams = 0, shown_as_sensor = 0;
  for (const std::string& l : lines(data)) {
    const std::vector<std::string> f = split(l, '\t');
    ASSERT_GE(f.size(), 4u) << l;
    std::string src;
    for (char ch : f[0])
      if (std::isxdigit(static_cast<unsigned char>(ch))) src += static_cast<char>(std::tolower(ch));
    if (src != prefix) continue;  // another participant's writer of the same entity id
    ++datagrams;
    // A datagram may hold several DATA submessages (one value each, comma-separated).
    const std::vector<std::string> seqs = split(f[1], ','), kinds = split(f[2], ','),
                                   payloads = split(f[3], ',');
    ASSERT_EQ(seqs.size(), payloads.size()) << l;
    ASSERT_EQ(kinds.size(), payloads.size()) << l;
    for (std::size_t i = 0; i < payloads.size(); ++i) {
      EXPECT_EQ(kinds[i], "0x0001") << "CDR_LE";
      const std::vector<std::uint8_t> b = hexBytes(payloads[i]);
      ASSERT_EQ(b.size(), 48u) << payloads[i];
      EXPECT_EQ(u32le(b, 0), 0u) << "plant_id";
      const auto trial = static_cast<std::int32_t>(u32le(b, 4));
      EXPECT_EQ(u32le(b, 8), 1u) << "attempt";
      indices[trial].insert(u32le(b, 12));
      sequence_numbers.insert(std::stoll(seqs[i]));
      ++submessages;
    }
    if (f.size() > 4 && f[4].find("flexarm/sensor") != std::string::npos) ++shown_as_sensor;
  }
  // Every sample of every trial was sent over UDP (to each of the three readers).
  ASSERT_EQ(indices.size(), static_cast<std::size_t>(kIterations + 1)) << data.substr(0, 2000);
  for (const auto& [trial, idx] : indices) {
    EXPECT_EQ(idx.size(), kSamples) << "trial " << trial;
    EXPECT_EQ(*idx.rbegin(), kSamples - 1) << "trial " << trial;
  }
  EXPECT_EQ(sequence_numbers.size(), (kIterations + 1) * kSamples);
  EXPECT_GE(submessages, 3 * sequence_numbers.size()) << "controller, estimator, recorder";
  // tshark's own link of DATA to its topic ("Topic Information (from Discovery)", preference
  // rtps.enable_topic_info, on by default) agrees on every datagram of the writer.
  EXPECT_EQ(shown_as_sensor, datagrams);

  // The other loop and trial topics are on the wire too.
  const std::string topics = tshark(file, "rtps.param.topicName", {"rtps.param.topicName"});
  for (const char* t :
       {"flexarm/command", "flexarm/arm_estimate", "flexarm/plant_trial", "flexarm/estimate_trial",
        "flexarm/ilc_input", "flexarm/trial_control", "flexarm/trial_state", "flexarm/status"})
    EXPECT_NE(topics.find(t), std::string::npos) << t;

  std::cout << "[ capture  ] " << file.string() << ": " << fs::file_size(file) << " bytes, "
            << c.at("packets") << " packets, " << submessages << " sensor DATA submessages ("
            << sequence_numbers.size() << " samples) in " << r.seconds << " s\n";
}

}  // namespace
