// The Foxglove WebSocket protocol of the bridge: the byte layout of its binary frames, its
// JSON messages, and which client messages are taken, refused with a status or garbage.
#include "bridge/foxglove_protocol.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

using flexarm::bridge::Channel;
using flexarm::bridge::ClientOp;
using flexarm::bridge::parseClientMessage;
using flexarm::bridge::ProtocolError;
using nlohmann::json;

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(BridgeProtocol, MessageDataFrameIsOpcodeSubscriptionTimestampPayloadLittleEndian) {
  const std::uint8_t payload[] = {0x00, 0x01, 0x00, 0x00, 0xaa};  // CDR_LE header + 1 byte
  const std::string f = flexarm::bridge::messageDataFrame(0x04030201u, 0x0c0b0a0908070605ull,
                                                          payload, sizeof payload);
  const std::vector<std::uint8_t> expected = {0x01, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08,
                                              0x09, 0x0a, 0x0b, 0x0c, 0x00, 0x01, 0x00, 0x00, 0xaa};
  EXPECT_EQ(bytes(f), expected);
  EXPECT_EQ(f.size(), flexarm::bridge::kMessageDataHeaderBytes + sizeof payload);
  EXPECT_EQ(flexarm::bridge::messageDataFrame(7, 0, nullptr, 0).size(), 13u);
}

TEST(BridgeProtocol, TimeFrameIsOpcodeTwoAndTheTimestamp) {
  const std::string f = flexarm::bridge::timeFrame(1'700'000'000'123'456'789ull);
  ASSERT_EQ(f.size(), 9u);
  EXPECT_EQ(static_cast<std::uint8_t>(f[0]), 0x02);
  std::uint64_t t = 0;
  for (int i = 0; i < 8; ++i) t |= std::uint64_t{static_cast<std::uint8_t>(f[1 + i])} << (8 * i);
  EXPECT_EQ(t, 1'700'000'000'123'456'789ull);
}

TEST(BridgeProtocol, ServerInfoAdvertiseAndStatusCarryTheSpecifiedFields) {
  const json with = json::parse(flexarm::bridge::serverInfoJson(
      "flexarm-bridge", {"time"}, "42", {{"iterations", "20"}, {"reference.final_angle", "1.5"}}));
  EXPECT_EQ(with["metadata"], (json{{"iterations", "20"}, {"reference.final_angle", "1.5"}}));
  const json info = json::parse(flexarm::bridge::serverInfoJson("flexarm-bridge", {"time"}, "42"));
  EXPECT_FALSE(info.contains("metadata")) << "no metadata: no key";
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "flexarm-bridge");
  EXPECT_EQ(info["capabilities"], json::array({"time"}));
  EXPECT_EQ(info["sessionId"], "42");
  EXPECT_FALSE(info.contains("supportedEncodings")) << "no client publishing";

  const std::vector<Channel> channels = {
      {1, "flexarm/sensor", "cdr", "ilc::SensorSample", "module ilc {};", "omgidl"},
      {2, "flexarm/status", "cdr", "ilc::ServiceStatus", "module ilc {};", "omgidl"}};
  const json adv = json::parse(flexarm::bridge::advertiseJson(channels));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 2u);
  EXPECT_EQ(adv["channels"][0], (json{{"id", 1},
                                      {"topic", "flexarm/sensor"},
                                      {"encoding", "cdr"},
                                      {"schemaName", "ilc::SensorSample"},
                                      {"schema", "module ilc {};"},
                                      {"schemaEncoding", "omgidl"}}));
  EXPECT_EQ(adv["channels"][1]["id"], 2);

  const json status = json::parse(flexarm::bridge::statusJson(flexarm::bridge::StatusLevel::kError,
                                                              std::string("bad \xff byte")));
  EXPECT_EQ(status["op"], "status");
  EXPECT_EQ(status["level"], 2);
  EXPECT_NE(status["message"].get<std::string>().find("bad"), std::string::npos);
}

TEST(BridgeProtocol, SubscribeAndUnsubscribeAreParsed) {
  const auto s = parseClientMessage(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":4294967295,"channelId":5}]})");
  EXPECT_EQ(s.op, ClientOp::kSubscribe);
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions[0].id, 0u);
  EXPECT_EQ(s.subscriptions[0].channel_id, 3u);
  EXPECT_EQ(s.subscriptions[1].id, 4294967295u);
  EXPECT_EQ(s.subscriptions[1].channel_id, 5u);

  const auto u = parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[0, 7],"x":1})");
  EXPECT_EQ(u.op, ClientOp::kUnsubscribe);
  EXPECT_EQ(u.subscription_ids, (std::vector<std::uint32_t>{0, 7}));
  EXPECT_TRUE(
      parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[]})").subscription_ids.empty());
}

TEST(BridgeProtocol, OpsOfTheProtocolThisServerDoesNotOfferAreUnsupportedNotGarbage) {
  for (const char* op : {"advertise", "unadvertise", "getParameters", "setParameters",
                         "subscribeParameterUpdates", "unsubscribeParameterUpdates",
                         "subscribeConnectionGraph", "unsubscribeConnectionGraph", "fetchAsset"}) {
    const auto m = parseClientMessage(json{{"op", op}, {"channels", json::array()}}.dump());
    EXPECT_EQ(m.op, ClientOp::kUnsupported) << op;
    EXPECT_EQ(m.op_name, op);
  }
}

// Each bad message and a word its error must contain.
struct Bad {
  const char* text;
  const char* says;
};

TEST(BridgeProtocol, GarbageIsAProtocolErrorThatSaysWhatIsWrong) {
  const Bad cases[] = {
      {"hello", "not JSON"},
      {"", "not JSON"},
      {"{\"op\":\"subscribe\"", "not JSON"},
      {"[1,2]", "not a JSON object"},
      {"42", "not a JSON object"},
      {"{}", "no \"op\""},
      {"{\"op\":7}", "\"op\" is not a string"},
      {"{\"op\":\"publish\"}", "unknown op \"publish\""},
      {"{\"op\":\"Subscribe\"}", "unknown op"},
      {"{\"op\":\"subscribe\"}", "no \"subscriptions\""},
      {"{\"op\":\"subscribe\",\"subscriptions\":{}}", "is not an array"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[]}", "is empty"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[3]}", "subscriptions[0] is not an object"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1}]}", "no \"channelId\""},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"channelId\":1}]}", "no \"id\""},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":\"1\",\"channelId\":1}]}",
       "\"id\" is not an integer"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1.5,\"channelId\":1}]}",
       "is not an integer"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":-1,\"channelId\":1}]}", "out of range"},
      {"{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":4294967296,\"channelId\":1}]}",
       "out of range"},
      {"{\"op\":\"unsubscribe\"}", "no \"subscriptionIds\""},
      {"{\"op\":\"unsubscribe\",\"subscriptionIds\":[null]}", "subscriptionIds[0]"},
  };
  for (const Bad& b : cases) {
    try {
      (void)parseClientMessage(b.text);
      ADD_FAILURE() << "taken: " << b.text;
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos)
          << b.text << " -> " << e.what();
    }
  }
}

TEST(BridgeProtocol, AnUnknownOpIsQuotedShort) {
  try {
    (void)parseClientMessage(json{{"op", std::string(500, 'x')}}.dump());
    FAIL();
  } catch (const ProtocolError& e) {
    EXPECT_LT(std::string(e.what()).size(), 100u) << e.what();
  }
}

TEST(BridgeProtocol, ClientBinaryFramesAreDescribedByOpcode) {
  EXPECT_EQ(flexarm::bridge::describeClientBinaryFrame(std::string("\x01\x02\x03", 3)),
            "binary frame of 3 bytes (opcode 0x01, client message data)");
  EXPECT_EQ(flexarm::bridge::describeClientBinaryFrame(std::string("\x02", 1)),
            "binary frame of 1 bytes (opcode 0x02, service call request)");
  EXPECT_EQ(flexarm::bridge::describeClientBinaryFrame(std::string("\x7f", 1)),
            "binary frame of 1 bytes (opcode 0x7f)");
  EXPECT_EQ(flexarm::bridge::describeClientBinaryFrame(""), "binary frame of 0 bytes");
}

}  // namespace
