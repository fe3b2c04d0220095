// The real-time set-up helpers: each either succeeds or says what failed and why, and the
// settings they make are the ones the kernel then reports. Privileges differ between machines
// (CI may run as root, laptops do not), so each test checks the outcome it got, both ways.
#include "ace/core/realtime.hpp"

#include <pthread.h>
#include <sched.h>

#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace ace::core {
namespace {

TEST(Realtime, FifoPriorityIsSetOrExplained) {
  std::thread worker([] {
    const RealtimeResult result = SetCurrentThreadPriority(10);
    int policy = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    if (result.ok) {
      EXPECT_EQ(policy, SCHED_FIFO);
      EXPECT_EQ(param.sched_priority, 10);
    } else {
      EXPECT_EQ(policy, SCHED_OTHER);
      EXPECT_NE(result.message.find("pthread_setschedparam"), std::string::npos);
      EXPECT_NE(result.message.find("LimitRTPRIO"), std::string::npos);
    }
  });
  worker.join();
}

TEST(Realtime, AnImpossiblePriorityIsRefusedWithoutASystemCall) {
  const RealtimeResult result = SetCurrentThreadPriority(120);
  EXPECT_FALSE(result.ok);
  EXPECT_NE(result.message.find("outside 0..99"), std::string::npos);
}

TEST(Realtime, PinningRestrictsTheThreadToTheGivenCpu) {
  std::thread worker([] {
    cpu_set_t allowed;
    ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(allowed), &allowed), 0);
    int first = 0;
    while (!CPU_ISSET(first, &allowed))
      ++first;
    const std::vector<int> cpus{first};
    const RealtimeResult result = PinCurrentThread(cpus);
    ASSERT_TRUE(result.ok) << result.message;
    cpu_set_t now;
    ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(now), &now), 0);
    EXPECT_EQ(CPU_COUNT(&now), 1);
    EXPECT_TRUE(CPU_ISSET(first, &now));
    EXPECT_EQ(sched_getcpu(), first);
  });
  worker.join();
  const std::vector<int> bad{-1};
  EXPECT_FALSE(PinCurrentThread(bad).ok);
}

TEST(Realtime, PrefaultingTheStackAndNamingTheThreadDoNotFail) {
  std::thread worker([] {
    PrefaultStack(256 * 1024);
    NameCurrentThread("ace-test-thread-long-name");
    char name[16] = {};
    pthread_getname_np(pthread_self(), name, sizeof(name));
    EXPECT_STREQ(name, "ace-test-thread");
  });
  worker.join();
}

}  // namespace
}  // namespace ace::core
