// CommandInbox: arrival order, the bounded ring, and hand-over between two threads.
#include "plant/command_inbox.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

namespace flexarm::plant {
namespace {

ilc::ActuatorCommand command(std::uint32_t index) {
  ilc::ActuatorCommand c;
  c.plant_id(1);
  c.trial(2);
  c.index(index);
  c.u(0.5 * index);
  return c;
}

TEST(CommandInbox, HandsOverInArrivalOrderWithTheirStamps) {
  CommandInbox inbox;
  CommandInbox::Batch out;
  EXPECT_EQ(inbox.takeAll(out), 0u);
  inbox.push(command(7), 100);
  inbox.push(command(8), 250);
  EXPECT_EQ(inbox.size(), 2u);
  ASSERT_EQ(inbox.takeAll(out), 2u);
  EXPECT_EQ(out[0].command.index(), 7u);
  EXPECT_EQ(out[0].arrival_ns, 100u);
  EXPECT_EQ(out[1].command.index(), 8u);
  EXPECT_EQ(out[1].command.u(), 4.0);
  EXPECT_EQ(out[1].arrival_ns, 250u);
  EXPECT_EQ(inbox.size(), 0u);
  EXPECT_EQ(inbox.takeAll(out), 0u);
}

TEST(CommandInbox, AFullRingDropsTheOldest) {
  CommandInbox inbox;
  const std::size_t n = CommandInbox::kCapacity + 3;
  for (std::uint32_t i = 0; i < n; ++i) inbox.push(command(i), i);
  EXPECT_EQ(inbox.dropped(), 3u);
  CommandInbox::Batch out;
  ASSERT_EQ(inbox.takeAll(out), CommandInbox::kCapacity);
  for (std::size_t i = 0; i < CommandInbox::kCapacity; ++i)
    EXPECT_EQ(out[i].command.index(), i + 3) << i;  // 0, 1, 2 were dropped
  // The ring works on after wrapping.
  inbox.push(command(99), 1);
  ASSERT_EQ(inbox.takeAll(out), 1u);
  EXPECT_EQ(out[0].command.index(), 99u);
}

TEST(CommandInbox, TwoThreadsLoseNothingButWhatIsCounted) {
  CommandInbox inbox;
  constexpr std::uint32_t kCount = 20000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kCount; ++i) inbox.push(command(i), i);
    done = true;
  });
  CommandInbox::Batch out;
  std::uint64_t taken = 0;
  std::int64_t last = -1;
  bool ordered = true;
  for (;;) {
    const bool finished = done.load();
    const std::size_t n = inbox.takeAll(out);
    for (std::size_t i = 0; i < n; ++i) {
      const auto idx = static_cast<std::int64_t>(out[i].command.index());
      ordered = ordered && idx > last && out[i].arrival_ns == out[i].command.index();
      last = idx;
    }
    taken += n;
    if (finished && n == 0) break;
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(taken + inbox.dropped(), kCount);
  EXPECT_EQ(last, kCount - 1);  // the newest entry is never the one dropped
}

}  // namespace
}  // namespace flexarm::plant
