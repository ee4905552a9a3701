// The hand-off queue from the DDS side to the I/O thread: bounded in bytes, drops counted,
// the consumer woken once per empty -> non-empty.
#include "bridge/sample_queue.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <thread>

namespace {

using flexarm::bridge::OutgoingSample;
using flexarm::bridge::SampleQueue;

OutgoingSample sample(std::uint32_t channel, std::size_t bytes) {
  return OutgoingSample{channel, 1000u + channel, std::string(bytes, 'x')};
}

TEST(BridgeSampleQueue, HoldsAtMostTheBoundAndCountsWhatItDrops) {
  SampleQueue q(100);
  EXPECT_EQ(q.push(sample(1, 60)), SampleQueue::Push::kQueuedFirst);
  EXPECT_EQ(q.push(sample(2, 40)), SampleQueue::Push::kQueued);  // 100 of 100
  EXPECT_EQ(q.push(sample(3, 1)), SampleQueue::Push::kDropped);
  EXPECT_EQ(q.heldBytes(), 100u);
  EXPECT_EQ(q.pushed(), 2u);
  EXPECT_EQ(q.dropped(), 1u);

  const auto all = q.takeAll();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].channel_id, 1u) << "oldest first";
  EXPECT_EQ(all[0].receive_time_ns, 1001u);
  EXPECT_EQ(all[1].cdr.size(), 40u);
  EXPECT_EQ(q.heldBytes(), 0u);
  // Empty again: the next push wakes the consumer, and an empty queue takes any one sample.
  EXPECT_EQ(q.push(sample(4, 500)), SampleQueue::Push::kQueuedFirst);
  EXPECT_EQ(q.push(sample(5, 1)), SampleQueue::Push::kDropped);
  EXPECT_EQ(q.dropped(), 2u);
}

TEST(BridgeSampleQueue, ABoundOfZeroIsRefused) {
  EXPECT_THROW(SampleQueue(0), std::invalid_argument);
}

TEST(BridgeSampleQueue, AProducerNeverWaitsForAStalledConsumer) {
  SampleQueue q(1 << 16);
  std::thread producer([&] {
    for (int i = 0; i < 100000; ++i) q.push(sample(1, 100));
  });
  producer.join();  // nothing consumed meanwhile
  EXPECT_LE(q.heldBytes(), std::size_t{1} << 16);
  EXPECT_EQ(q.pushed() + q.dropped(), 100000u);
  EXPECT_EQ(q.pushed(), (std::size_t{1} << 16) / 100);
}

}  // namespace
