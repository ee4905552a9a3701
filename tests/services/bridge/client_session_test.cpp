// A client's subscriptions and its byte budget: what is refused, what is dropped and counted.
#include "bridge/client_session.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace {

using flexarm::bridge::ClientMessage;
using flexarm::bridge::ClientOp;
using flexarm::bridge::ClientSession;
using flexarm::bridge::SendBudget;

ClientMessage subscribe(std::vector<flexarm::bridge::Subscription> s) {
  ClientMessage m;
  m.op = ClientOp::kSubscribe;
  m.op_name = "subscribe";
  m.subscriptions = std::move(s);
  return m;
}

ClientMessage unsubscribe(std::vector<std::uint32_t> ids) {
  ClientMessage m;
  m.op = ClientOp::kUnsubscribe;
  m.op_name = "unsubscribe";
  m.subscription_ids = std::move(ids);
  return m;
}

TEST(BridgeSendBudget, DropsWhatWouldExceedTheBoundAndCountsIt) {
  SendBudget b(100);
  EXPECT_TRUE(b.admit(0, 60));   // 60 of 100
  EXPECT_TRUE(b.admit(60, 40));  // exactly 100
  EXPECT_FALSE(b.admit(100, 1));
  EXPECT_FALSE(b.admit(61, 40));
  EXPECT_TRUE(b.admit(0, 250)) << "a large frame goes to a client that has read everything";
  EXPECT_FALSE(b.admit(250, 10)) << "buffered above the bound (that large frame)";
  EXPECT_EQ(b.sentFrames(), 3u);
  EXPECT_EQ(b.sentBytes(), 350u);
  EXPECT_EQ(b.droppedFrames(), 3u);
  EXPECT_EQ(b.droppedBytes(), 51u);
  EXPECT_EQ(b.takeNewlyDropped(), 3u);
  EXPECT_EQ(b.takeNewlyDropped(), 0u);
  EXPECT_FALSE(b.admit(99, 2));
  EXPECT_EQ(b.takeNewlyDropped(), 1u);
  EXPECT_EQ(b.droppedFrames(), 4u);
}

TEST(BridgeSendBudget, ABoundOfZeroIsRefused) {
  EXPECT_THROW(SendBudget(0), std::invalid_argument);
}

TEST(BridgeSendBudget, ANeverReadingClientHoldsAtMostTheBound) {
  // A client that reads nothing: everything admitted stays buffered.
  SendBudget b(1 << 20);
  std::size_t buffered = 0;
  for (int i = 0; i < 100000; ++i) {
    if (b.admit(buffered, 77)) buffered += 77;
  }
  EXPECT_LE(buffered, std::size_t{1} << 20);
  EXPECT_EQ(b.sentFrames(), (std::size_t{1} << 20) / 77);
  EXPECT_EQ(b.sentFrames() + b.droppedFrames(), 100000u);
}

TEST(BridgeClientSession, SubscribesToAdvertisedChannelsOnceAndUnsubscribes) {
  ClientSession s({1, 2, 3}, 1000);
  EXPECT_TRUE(s.apply(subscribe({{10, 1}, {11, 2}})).empty());
  EXPECT_EQ(s.subscriptionsOf(1), std::vector<std::uint32_t>{10});
  EXPECT_EQ(s.subscriptionsOf(2), std::vector<std::uint32_t>{11});
  EXPECT_TRUE(s.subscriptionsOf(3).empty());
  EXPECT_TRUE(s.subscriptionsOf(99).empty());
  EXPECT_EQ(s.subscriptionCount(), 2u);

  // Refused parts, the rest applied.
  const std::vector<std::string> errors = s.apply(subscribe({{12, 9}, {10, 3}, {13, 1}, {14, 3}}));
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[0].find("channel 9 is not advertised"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("subscription id 10 is in use"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("channel 1 is already subscribed"), std::string::npos) << errors[2];
  EXPECT_EQ(s.subscriptionsOf(3), std::vector<std::uint32_t>{14});

  const std::vector<std::string> u = s.apply(unsubscribe({10, 77}));
  ASSERT_EQ(u.size(), 1u);
  EXPECT_NE(u[0].find("no subscription 77"), std::string::npos);
  EXPECT_TRUE(s.subscriptionsOf(1).empty());
  // The id may be used again after unsubscribing.
  EXPECT_TRUE(s.apply(subscribe({{10, 1}})).empty());
  EXPECT_EQ(s.subscriptionsOf(1), std::vector<std::uint32_t>{10});
}

TEST(BridgeClientSession, AnUnsupportedOpIsOneErrorNamingIt) {
  ClientSession s({1}, 1000);
  ClientMessage m;
  m.op = ClientOp::kUnsupported;
  m.op_name = "advertise";
  const std::vector<std::string> e = s.apply(m);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("\"advertise\" is not supported"), std::string::npos) << e[0];
  EXPECT_NE(e[0].find("read-only"), std::string::npos) << e[0];
}

}  // namespace
