#include "ace/app/supervisor.hpp"

#include <systemd/sd-daemon.h>

namespace ace::app {

std::string Supervisor::Stale(std::int64_t now_ns) const {
  std::string stale;
  for (const Heartbeat& h : heartbeats_) {
    const std::int64_t last = h.last_ns();
    if (last == std::numeric_limits<std::int64_t>::min() || now_ns - last > stale_after_ns_) {
      stale += (stale.empty() ? "" : ", ") + h.name();
    }
  }
  return stale;
}

bool NotifyServiceManager(std::string_view state) {
  const std::string text(state);
  return sd_notify(0, text.c_str()) > 0;
}

}  // namespace ace::app
