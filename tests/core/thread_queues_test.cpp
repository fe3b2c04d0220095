// The queues between threads: the SPSC ring buffer and the triple-buffer mailbox, each run by
// two real threads for long enough that a lost, duplicated, reordered or torn value would show.
#include <cstdint>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "ace/core/mailbox.hpp"
#include "ace/core/spsc_queue.hpp"

namespace ace::core {
namespace {

TEST(SpscQueue, RoundsTheCapacityUpAndRefusesWhenFull) {
  EXPECT_THROW(SpscQueue<int>(0), std::invalid_argument);
  SpscQueue<int> queue(3);
  EXPECT_EQ(queue.capacity(), 4u);
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(queue.TryPush(i));
  EXPECT_FALSE(queue.TryPush(99));
  EXPECT_EQ(queue.size(), 4u);
  int out = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(queue.TryPop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(queue.TryPop(out));
}

TEST(SpscQueue, TwoThreadsPassEveryValueOnceInOrder) {
  constexpr std::uint64_t kCount = 200'000;
  SpscQueue<std::uint64_t> queue(64);
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount;) {
      if (queue.TryPush(i)) {
        ++i;
      } else {
        ++refused;
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 0;
  std::uint64_t value = 0;
  while (expected < kCount) {
    if (queue.TryPop(value)) {
      ASSERT_EQ(value, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_FALSE(queue.TryPop(value));
}

TEST(SpscQueue, MovesNonTrivialValues) {
  SpscQueue<std::string> queue(2);
  std::string long_text(100, 'x');
  EXPECT_TRUE(queue.TryPush(std::move(long_text)));
  std::string out;
  ASSERT_TRUE(queue.TryPop(out));
  EXPECT_EQ(out, std::string(100, 'x'));
}

TEST(Mailbox, TheReaderGetsTheNewestValueOnce) {
  Mailbox<int> mailbox(-1);
  EXPECT_FALSE(mailbox.Take());
  EXPECT_EQ(mailbox.Front(), -1);
  mailbox.Write(1);
  mailbox.Write(2);
  EXPECT_TRUE(mailbox.Take());
  EXPECT_EQ(mailbox.Front(), 2);
  EXPECT_FALSE(mailbox.Take());
  EXPECT_EQ(mailbox.Front(), 2);  // kept until something newer is published
}

TEST(Mailbox, PublishingTellsWhetherItReplacedAnUntakenValue) {
  Mailbox<int> mailbox(0);
  mailbox.Back() = 1;
  EXPECT_FALSE(mailbox.Publish());
  mailbox.Back() = 2;
  EXPECT_TRUE(mailbox.Publish());  // 1 was never taken
  EXPECT_TRUE(mailbox.Take());
  EXPECT_EQ(mailbox.Front(), 2);
  mailbox.Back() = 3;
  EXPECT_FALSE(mailbox.Publish());
}

// A value whose every word must agree: a torn copy (half old, half new) breaks the invariant.
struct Segment {
  std::uint64_t sequence = 0;
  std::uint64_t words[31] = {};
};

TEST(Mailbox, ValuesAreNeverTornAndNeverGoBack) {
  constexpr std::uint64_t kCount = 100'000;
  Mailbox<Segment> mailbox;
  std::thread writer([&] {
    for (std::uint64_t s = 1; s <= kCount; ++s) {
      Segment& back = mailbox.Back();
      back.sequence = s;
      for (auto& w : back.words)
        w = s * 7;
      mailbox.Publish();
    }
  });
  std::uint64_t last = 0;
  std::uint64_t taken = 0;
  while (last < kCount) {
    if (!mailbox.Take()) continue;
    const Segment& front = mailbox.Front();
    for (const auto w : front.words)
      ASSERT_EQ(w, front.sequence * 7);
    ASSERT_GT(front.sequence, last);
    last = front.sequence;
    ++taken;
  }
  writer.join();
  EXPECT_EQ(last, kCount);  // the last value published is always delivered
  EXPECT_GE(taken, 1u);
}

}  // namespace
}  // namespace ace::core
