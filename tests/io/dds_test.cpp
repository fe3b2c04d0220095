// Fast DDS with the project's types between two real participants of one process (discovery
// and transport as between processes): telemetry arrives best effort, commands reliably and in
// order. Each test uses a domain of its own process id, so concurrent test runs stay apart.
#include "ace/io/dds.hpp"

#include <CommandPubSubTypes.h>
#include <RobotStatePubSubTypes.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace ace::io {
namespace {

// Domains 20-99: apart from the controller CLI tests' (100-229), which may run at the same time
// with the same topics.
int TestDomain() {
  return 20 + static_cast<int>(::getpid() % 80);
}

template <class Writer>
bool WaitForMatch(const Writer& writer, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (writer.matched() == 0 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return writer.matched() > 0;
}

TEST(Dds, TopicNamesFollowTheLogTopics) {
  EXPECT_EQ(DdsTopicName("/robot/state"), "ace/robot/state");
  EXPECT_EQ(DdsTopicName("command"), "ace/command");
}

TEST(Dds, TelemetryReachesASubscriberOfAnotherParticipant) {
  DdsParticipant daemon(TestDomain(), "test-daemon");
  DdsParticipant console(TestDomain(), "test-console");
  DdsWriter<msgs::RobotStatePubSubType> writer(daemon, "ace/robot/state", DdsQos::kTelemetry);
  DdsReader<msgs::RobotStatePubSubType> reader(console, "ace/robot/state", DdsQos::kTelemetry);
  ASSERT_TRUE(WaitForMatch(writer, 10.0));
  msgs::RobotState sent;
  sent.q({0.1, 0.2, 0.3});
  sent.motion(2);
  int received = 0;
  msgs::RobotState got;
  // Best effort may lose a sample: send until one arrives.
  for (int k = 0; k < 100 && received == 0; ++k) {
    sent.cycle(k);
    ASSERT_TRUE(writer.Write(sent));
    if (reader.WaitForSample(0.05) && reader.Take(got)) ++received;
  }
  ASSERT_EQ(received, 1);
  EXPECT_EQ(got.q(), (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(got.motion(), 2);
}

TEST(Dds, CommandsArriveReliablyAndInOrder) {
  DdsParticipant daemon(TestDomain(), "test-daemon");
  DdsParticipant console(TestDomain(), "test-console");
  DdsReader<msgs::CommandPubSubType> reader(daemon, "ace/command", DdsQos::kCommand);
  DdsWriter<msgs::CommandPubSubType> writer(console, "ace/command", DdsQos::kCommand);
  ASSERT_TRUE(WaitForMatch(writer, 10.0));
  for (std::uint64_t id = 1; id <= 20; ++id) {
    msgs::Command c;
    c.id(id);
    c.kind(msgs::COMMAND_STOP);
    ASSERT_TRUE(writer.Write(c));
  }
  std::uint64_t expected = 1;
  msgs::Command got;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (expected <= 20 && std::chrono::steady_clock::now() < end) {
    if (!reader.WaitForSample(0.1)) continue;
    while (reader.Take(got)) {
      EXPECT_EQ(got.id(), expected);
      ++expected;
    }
  }
  EXPECT_EQ(expected, 21u);
}

}  // namespace
}  // namespace ace::io
