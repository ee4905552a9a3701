// End-to-end: flexarm-bridge beside a short experiment (flexarm-run --bridge), each test on
// its own DDS domain and port:
//   156  a Foxglove client (tools/npm/bridge_client.mjs on @foxglove/ws-protocol and
//        @foxglove/omgidl-serialization) subscribes to every channel; the advertised channels
//        are the topics with their IDL, and the flexarm/sensor samples it decoded of every
//        whole trial equal run.db's rows;
//   157  a client that subscribes to everything and never reads: the run completes, the
//        bridge drops its messages (logged) and its memory stays bounded, while a reading
//        client still gets its data;
//   159  the same as 156 on a --secure run: the bridge as the monitor identity;
//   158  bad clients (wrong or no subprotocol, garbage, an unknown op, a binary frame, a huge
//        frame, a missing field, an unsupported op) are refused or disconnected with a logged
//        reason, HTTP serves the web root and refuses traversal, and a good client still gets
//        data while the run completes.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <dirent.h>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "bridge_ws_client.hpp"
#include "dds/topics.hpp"
#include "e2e_support.hpp"
#include "flexarm_idl/flexarm.h"
#include "flexarm_idl/idl_source.hpp"
#include "used_sensor_rows.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::RawWsClient;
using flexarm::e2e::RunResult;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kUrlLine = "flexarm-run: bridge on ws://127.0.0.1:";

int portFor(int domain) { return 28000 + domain; }

// What bridge_client.mjs wrote: its JSON lines by kind.
struct ClientRecord {
  json server_info;
  json channels;
  std::vector<json> samples;
  std::vector<json> statuses;
  json summary;
  int status = -1;
  std::string output;
};

// Runs the Node client against `port` until the bridge closes the connection.
ClientRecord runNodeClient(int port, const fs::path& out) {
  ClientRecord r;
  const flexarm::e2e::CommandResult c = flexarm::e2e::runCommand(
      "timeout -k 5 300 node " FLEXARM_NPM_DIR "/bridge_client.mjs --url ws://127.0.0.1:" +
      std::to_string(port) + " --out " + out.string() + " --connect-timeout 30");
  r.status = c.status;
  r.output = c.out;
  std::ifstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;
    const std::string kind = j.value("kind", "");
    if (kind == "serverInfo") r.server_info = j;
    if (kind == "advertise") r.channels = j["channels"];
    if (kind == "sample") r.samples.push_back(j);
    if (kind == "status") r.statuses.push_back(j);
    if (kind == "summary") r.summary = j;
  }
  return r;
}

using TrialKey = std::tuple<std::uint32_t, std::int32_t, std::uint32_t>;  // plant, trial, attempt

// run.db's sensor rows of the used attempts: per trial, per index.
std::map<TrialKey, std::map<std::uint32_t, ilc::SensorSample>> sensorRows(const fs::path& db_path) {
  std::map<TrialKey, std::map<std::uint32_t, ilc::SensorSample>> rows;
  for (const ilc::SensorSample& s : flexarm::e2e::usedSensorRows(db_path))
    rows[{s.plant_id(), s.trial(), s.attempt()}][s.index()] = s;
  return rows;
}

// A decoded sample of the client (64-bit integers as decimal strings).
ilc::SensorSample sensorOf(const json& v) {
  ilc::SensorSample s;
  s.plant_id(v.at("plant_id").get<std::uint32_t>());
  s.trial(v.at("trial").get<std::int32_t>());
  s.attempt(v.at("attempt").get<std::uint32_t>());
  s.index(v.at("index").get<std::uint32_t>());
  const json& stamp = v.at("stamp_ns");
  s.stamp_ns(stamp.is_string() ? std::stoull(stamp.get<std::string>())
                               : stamp.get<std::uint64_t>());
  s.theta_m(v.at("theta_m").get<double>());
  s.arm_acc(v.at("arm_acc").get<double>());
  s.theta_a_encoder(v.at("theta_a_encoder").get<double>());
  return s;
}

// The pid of the flexarm-bridge process listening on `port` (0 when there is none).
int bridgePid(int port) {
  const std::string want = "--port";
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmd.find("flexarm-bridge") == std::string::npos) continue;
    if (cmd.find(std::string("--port") + '\0' + std::to_string(port) + '\0') == std::string::npos)
      continue;
    return std::stoi(name);
  }
  return 0;
}

// A field of /proc/PID/status in kB (VmRSS, VmHWM); -1 when unreadable.
long statusKb(int pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

std::string bridgeLog(const RunResult& r) {
  return flexarm::e2e::readFile(r.out / "logs" / "bridge.log");
}

// Runs flexarm-run with --bridge on `domain`, calling `during` in a thread of its own once the
// bridge's URL is printed; waits for that thread after the run.
RunResult runWithBridge(const std::string& name, int domain, const std::string& extra,
                        const std::function<void(int port)>& during) {
  std::thread worker;
  const int port = portFor(domain);
  const RunResult r = flexarm::e2e::runFlexarm(
      name, domain, "--skip-identify --bridge --bridge-port " + std::to_string(port) + " " + extra,
      300, [&](const std::string& line) {
        if (line.rfind(kUrlLine, 0) == 0 && !worker.joinable())
          worker = std::thread([&during, port] { during(port); });
      });
  if (worker.joinable()) worker.join();
  return r;
}

// What a Foxglove client of the bridge got of the run `r` of `trials` trials: the channels
// of run.mcap, every topic, and whole flexarm/sensor trials equal to run.db's rows.
void expectClientGotTheRun(const ClientRecord& client, const RunResult& r, std::size_t trials) {
  // serverInfo and one advertise: the recorder's channels of run.mcap.
  EXPECT_EQ(client.server_info["name"], "flexarm-bridge");
  EXPECT_EQ(client.server_info["capabilities"], json::array({"time"}));
  // What no topic carries: K (flexarm-run's --iterations), T and the reference of paper.yaml.
  const json md = client.server_info.value("metadata", json::object());
  EXPECT_EQ(md.value("iterations", ""), std::to_string(trials - 1)) << md.dump();
  EXPECT_EQ(md.value("last_trial", ""), std::to_string(trials - 1)) << md.dump();
  EXPECT_EQ(md.value("sample_time", ""), "0.016") << md.dump();
  EXPECT_EQ(md.value("reference.final_angle", ""), "1.5") << md.dump();
  EXPECT_EQ(md.value("reference.duration", ""), "6") << md.dump();
  ASSERT_EQ(client.channels.size(), flexarm::dds::kTopicCount);
  std::set<std::uint32_t> ids;
  for (std::size_t i = 0; i < flexarm::dds::kTopicCount; ++i) {
    const json& ch = client.channels[i];
    const flexarm::dds::TopicSpec& t = flexarm::dds::all_topics()[i];
    EXPECT_EQ(ch["topic"], std::string(t.name));
    EXPECT_EQ(ch["schemaName"], std::string(t.type_name));
    EXPECT_EQ(ch["encoding"], "cdr");
    EXPECT_EQ(ch["schemaEncoding"], "omgidl");
    EXPECT_EQ(ch["schema"], std::string(ilc::idlSource())) << t.name;
    ids.insert(ch["id"].get<std::uint32_t>());
  }
  EXPECT_EQ(ids.size(), flexarm::dds::kTopicCount) << "channel ids are unique";

  // Every message decoded; the loop topics, the records and the control all came; time too.
  const json& messages = client.summary["messages"];
  EXPECT_EQ(client.summary["decode_errors"], 0) << client.output;
  for (const char* topic :
       {"flexarm/sensor", "flexarm/command", "flexarm/arm_estimate", "flexarm/plant_trial",
        "flexarm/estimate_trial", "flexarm/command_trial", "flexarm/ilc_input",
        "flexarm/trial_control", "flexarm/trial_state", "flexarm/status"}) {
    EXPECT_GT(messages.value(topic, 0), 0) << topic << ": " << messages.dump();
  }
  EXPECT_GT(client.summary["time_frames"].get<int>(), 0);

  // Each whole trial the client got (every index 0 .. N of a used attempt) equals run.db.
  const auto rows = sensorRows(r.out / "run.db");
  ASSERT_EQ(rows.size(), trials) << "trials 0 .. K";
  std::map<TrialKey, std::map<std::uint32_t, ilc::SensorSample>> got;
  for (const json& s : client.samples) {
    const ilc::SensorSample v = sensorOf(s["value"]);
    got[{v.plant_id(), v.trial(), v.attempt()}][v.index()] = v;
  }
  int whole = 0;
  for (const auto& [key, by_index] : rows) {
    const auto it = got.find(key);
    if (it == got.end() || it->second.size() != by_index.size()) continue;
    ++whole;
    for (const auto& [index, row] : by_index) {
      ASSERT_EQ(it->second.count(index), 1u);
      EXPECT_EQ(it->second.at(index), row)
          << "trial " << row.trial() << " attempt " << row.attempt() << " index " << index;
    }
  }
  EXPECT_GE(whole, 1) << "no whole trial of flexarm/sensor reached the client";
  std::cout << "[ bridge   ] " << client.samples.size() << " sensor samples decoded, " << whole
            << " of " << rows.size() << " trials whole and equal to run.db; messages "
            << messages.dump() << "\n";
  for (const json& p : r.summary["processes"])
    if (p["name"] == "bridge")
      std::cout << "[ bridge   ] bridge max RSS " << p["max_rss_mb"] << " MB, CPU " << p["cpu_s"]
                << " s\n";
}

TEST(BridgeE2E, FoxgloveClientGetsEveryChannelAndWholeSensorTrialsEqualToRunDb) {
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_bridge_client_156.jsonl";
  ClientRecord client;
  const RunResult r = runWithBridge("e2e_bridge_client", 156, "--iterations 4 --start-delay 3",
                                    [&](int port) { client = runNodeClient(port, out); });
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(client.status, 0) << client.output << "\n" << bridgeLog(r);
  expectClientGotTheRun(client, r, 5);
}

// With --secure the bridge joins as the subscribe-only monitor identity (domain 159) and its
// client gets what it gets of an open run (above).
TEST(BridgeE2E, OnASecuredRunTheMonitorIdentityGetsWhatAnOpenRunGives) {
  const fs::path dir = fs::path(::testing::TempDir()) / "flexarm_bridge_secure_security";
  fs::remove_all(dir);
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_bridge_client_159.jsonl";
  ClientRecord client;
  const RunResult r =
      runWithBridge("e2e_bridge_secure", 159,
                    "--iterations 2 --start-delay 3 --secure --security-dir " + dir.string(),
                    [&](int port) { client = runNodeClient(port, out); });
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(client.status, 0) << client.output << "\n" << bridgeLog(r);
  const std::string log = bridgeLog(r);
  EXPECT_NE(log.find("secured as monitor"), std::string::npos) << "the bridge names its identity\n"
                                                               << log;
  expectClientGotTheRun(client, r, 3);
}

TEST(BridgeE2E, ANeverReadingClientLosesMessagesNotTheRunAndTheBridgeStaysSmall) {
  constexpr long kMaxRssKb = 64 * 1024;  // the bound on the bridge's resident set
  std::atomic<long> peak_kb{0};
  long hwm_kb = -1;
  int subscribed = 0;
  ClientRecord reader;
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_bridge_client_157.jsonl";
  const RunResult r = runWithBridge(
      "e2e_bridge_slow", 157,
      "--iterations 20 --start-delay 3 --service-args 'bridge=--max-client-buffer 131072'",
      [&](int port) {
        RawWsClient stalled;
        if (!stalled.connect(port, 30s, 4096)) return;
        const std::string head = stalled.request("/", "foxglove.websocket.v1");
        if (head.find(" 101 ") == std::string::npos) return;
        std::string subs;
        for (std::size_t i = 1; i <= flexarm::dds::kTopicCount; ++i)
          subs += std::string(subs.empty() ? "" : ",") + "{\"id\":" + std::to_string(100 + i) +
                  ",\"channelId\":" + std::to_string(i) + "}";
        if (stalled.sendFrame(1, "{\"op\":\"subscribe\",\"subscriptions\":[" + subs + "]}"))
          subscribed = 1;
        // Never reads again. A reading client beside it; the bridge's memory sampled meanwhile.
        std::atomic<bool> done{false};
        std::thread sampler([&] {
          const int pid = bridgePid(port);
          while (!done.load() && pid > 0) {
            const long kb = statusKb(pid, "VmRSS");
            if (kb > peak_kb.load()) peak_kb.store(kb);
            const long hwm = statusKb(pid, "VmHWM");
            if (hwm > 0) hwm_kb = hwm;
            std::this_thread::sleep_for(50ms);
          }
        });
        reader = runNodeClient(port, out);
        done.store(true);
        sampler.join();
      });
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(subscribed, 1) << bridgeLog(r);
  const std::string log = bridgeLog(r);
  // The stalled client is the first one; its disconnect line counts what it lost.
  const std::regex closed_line(
      "client 1 \\([^)]*\\) .* sent (\\d+) messages \\((\\d+) bytes\\), "
      "dropped (\\d+) \\((\\d+) bytes\\)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, closed_line)) << log;
  const long sent = std::stol(m[1]), dropped = std::stol(m[3]);
  EXPECT_GT(dropped, 0) << log;
  EXPECT_NE(log.find("client 1 (127.0.0.1"), std::string::npos);
  EXPECT_NE(log.find("messages dropped in the last"), std::string::npos)
      << "the periodic drop report\n"
      << log;
  EXPECT_GT(peak_kb.load(), 0) << "the bridge's memory was not sampled";
  EXPECT_LT(peak_kb.load(), kMaxRssKb);
  EXPECT_LT(hwm_kb, kMaxRssKb);
  // The reading client beside it got its data.
  EXPECT_EQ(reader.status, 0) << reader.output;
  EXPECT_GT(reader.summary["messages"].value("flexarm/sensor", 0), 0) << reader.summary.dump();
  EXPECT_EQ(reader.summary["decode_errors"], 0);
  std::cout << "[ bridge   ] never-reading client: sent " << sent << ", dropped " << dropped
            << "; bridge VmRSS peak " << peak_kb.load() / 1024.0 << " MB, VmHWM " << hwm_kb / 1024.0
            << " MB; the reading client got " << reader.summary["messages"].dump() << "\n";
}

TEST(BridgeE2E, BadClientsAreDisconnectedWithAReasonAndAGoodClientStillGetsData) {
  std::map<std::string, int> close_code;  // case -> close code (or HTTP status for handshakes)
  std::map<std::string, std::string> said;
  std::string index_head, index_body, vendor_head, traversal_head, unsupported_text;
  bool unsupported_still_open = false;
  ClientRecord good;
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_bridge_client_158.jsonl";
  const RunResult r =
      runWithBridge("e2e_bridge_bad", 158, "--iterations 6 --start-delay 4", [&](int port) {
        const auto handshake = [&](RawWsClient& c, const std::optional<std::string>& proto) {
          return c.connect(port, 30s) ? c.request("/", proto) : std::string();
        };
        for (const auto& [name, proto] : std::vector<std::pair<std::string, std::string>>{
                 {"wrong subprotocol", "other.v1"}, {"no subprotocol", ""}}) {
          RawWsClient c;
          const std::string head = handshake(c, proto);
          close_code[name] = head.size() > 12 ? std::stoi(head.substr(9, 3)) : -1;
        }
        const std::vector<std::pair<std::string, std::pair<int, std::string>>> frames = {
            {"garbage", {1, "hello, bridge"}},
            {"unknown op", {1, "{\"op\":\"publish\",\"topic\":\"flexarm/command\"}"}},
            {"binary frame", {2, std::string("\x01\x01\x00\x00\x00\xff", 6)}},
            {"huge frame",
             {1, "{\"op\":\"subscribe\",\"pad\":\"" + std::string(100000, 'x') + "\"}"}},
            {"missing field", {1, "{\"op\":\"subscribe\"}"}},
        };
        for (const auto& [name, frame] : frames) {
          RawWsClient c;
          if (handshake(c, std::string("foxglove.websocket.v1")).find(" 101 ") == std::string::npos)
            continue;
          (void)c.sendFrame(static_cast<std::uint8_t>(frame.first), frame.second);
          close_code[name] = c.waitForClose(5s, &said[name]);
        }
        {
          RawWsClient c;
          if (handshake(c, std::string("foxglove.websocket.v1")).find(" 101 ") !=
              std::string::npos) {
            (void)c.sendFrame(1, "{\"op\":\"advertise\",\"channels\":[]}");
            unsupported_still_open = c.waitForClose(1500ms, &unsupported_text) == -1;
          }
        }
        {
          RawWsClient c;
          if (c.connect(port, 5s)) {
            index_head = c.request("/", std::nullopt, false);
            index_body = c.body(index_head);
          }
          RawWsClient v;
          if (v.connect(port, 5s))
            vendor_head = v.request("/vendor/uPlot.iife.min.js", std::nullopt, false);
          RawWsClient t;
          if (t.connect(port, 5s))
            traversal_head = t.request("/../../etc/passwd", std::nullopt, false);
        }
        good = runNodeClient(port, out);
      });
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string log = bridgeLog(r);

  // Handshakes without foxglove.websocket.v1: refused (HTTP 400), and logged.
  EXPECT_EQ(close_code["wrong subprotocol"], 400);
  EXPECT_EQ(close_code["no subprotocol"], 400);
  EXPECT_NE(log.find("subprotocol 'other.v1' offered, foxglove.websocket.v1 required"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("subprotocol none offered"), std::string::npos) << log;
  // Garbage: a close frame (or the connection cut), and the reason in the log and the status.
  for (const char* c : {"garbage", "unknown op", "binary frame", "huge frame", "missing field"}) {
    EXPECT_GE(close_code[c], 0) << c << ": not disconnected";
  }
  EXPECT_EQ(close_code["garbage"], 1008);
  EXPECT_EQ(close_code["binary frame"], 1003);
  EXPECT_NE(said["garbage"].find("not JSON"), std::string::npos) << said["garbage"];
  EXPECT_NE(log.find("disconnected: bad message: not JSON"), std::string::npos) << log;
  EXPECT_NE(log.find("disconnected: bad message: unknown op \"publish\""), std::string::npos)
      << log;
  EXPECT_NE(log.find("disconnected: binary frame of 6 bytes (opcode 0x01, client message data)"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("sent a frame above the 65536-byte limit"), std::string::npos) << log;
  EXPECT_NE(log.find("disconnected: bad message: subscribe: no \"subscriptions\""),
            std::string::npos)
      << log;
  // An op of the protocol the bridge does not offer: an error status, still connected.
  EXPECT_TRUE(unsupported_still_open);
  EXPECT_NE(unsupported_text.find("is not supported: this server is read-only"), std::string::npos)
      << unsupported_text.substr(unsupported_text.size() -
                                 std::min<std::size_t>(unsupported_text.size(), 300));
  // HTTP on the same port: the web root, uPlot, and no traversal.
  EXPECT_NE(index_head.find("HTTP/1.1 200"), std::string::npos) << index_head;
  EXPECT_NE(index_head.find("Content-Type: text/html; charset=utf-8"), std::string::npos);
  EXPECT_EQ(index_body,
            flexarm::e2e::readFile(FLEXARM_SOURCE_DIR "/services/bridge/web/index.html"));
  EXPECT_NE(vendor_head.find("HTTP/1.1 200"), std::string::npos) << vendor_head;
  EXPECT_NE(vendor_head.find("Content-Type: text/javascript"), std::string::npos) << vendor_head;
  EXPECT_NE(traversal_head.find("HTTP/1.1 404"), std::string::npos) << traversal_head;
  // The good client after all that.
  EXPECT_EQ(good.status, 0) << good.output;
  EXPECT_GT(good.summary["messages"].value("flexarm/sensor", 0), 0) << good.summary.dump();
  EXPECT_EQ(good.summary["decode_errors"], 0);
}

}  // namespace
