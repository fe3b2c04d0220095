// The supervisor's heartbeats and the sd_notify messages systemd would get, received on a real
// unix datagram socket named by NOTIFY_SOCKET, as systemd's own is.
#include "ace/app/supervisor.hpp"
#include "unix_socket.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <limits>

#include <gtest/gtest.h>

namespace ace::app {
namespace {

TEST(Supervisor, AThreadIsStaleWhenItsHeartbeatIsOldOrItNeverBeat) {
  Supervisor supervisor(100);
  Heartbeat& can = supervisor.Register("can");
  Heartbeat& recorder = supervisor.Register("recorder");
  EXPECT_EQ(supervisor.Stale(0), "can, recorder");
  can.Beat(1000);
  recorder.Beat(1000);
  EXPECT_EQ(supervisor.Stale(1100), "");  // exactly stale_after old: still fresh
  can.Beat(1150);
  EXPECT_EQ(supervisor.Stale(1101), "recorder");
  EXPECT_EQ(supervisor.Stale(1251), "can, recorder");
  // A thread that ended its job on purpose is never stale again.
  recorder.Retire();
  EXPECT_EQ(supervisor.Stale(1251), "can");
  EXPECT_EQ(supervisor.Stale(std::numeric_limits<std::int64_t>::max()), "can");
}

TEST(Supervisor, NotificationsReachTheSocketNamedByNotifySocket) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("ace_notify_" + std::to_string(::getpid())))
          .string();
  const int fd = test::BindUnixDatagramSocket(path);
  ASSERT_GE(fd, 0) << path;

  unsetenv("NOTIFY_SOCKET");
  EXPECT_FALSE(NotifyServiceManager("READY=1"));  // no service manager: nothing sent
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  EXPECT_TRUE(NotifyServiceManager("READY=1"));
  EXPECT_TRUE(NotifyServiceManager("WATCHDOG=1"));
  unsetenv("NOTIFY_SOCKET");
  char buffer[64] = {};
  ASSERT_EQ(recv(fd, buffer, sizeof(buffer) - 1, MSG_DONTWAIT), 7);
  EXPECT_STREQ(buffer, "READY=1");
  char second[64] = {};
  ASSERT_EQ(recv(fd, second, sizeof(second) - 1, MSG_DONTWAIT), 10);
  EXPECT_STREQ(second, "WATCHDOG=1");
  close(fd);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ace::app
