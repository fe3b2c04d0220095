#include "ace/io/socket_can_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "ace/core/clock.hpp"

namespace ace::io {
namespace {

std::int64_t ToNs(const timespec& ts) {
  return static_cast<std::int64_t>(ts.tv_sec) * core::kNsPerS + ts.tv_nsec;
}

std::int64_t ClockNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return ToNs(ts);
}

[[noreturn]] void Fail(const std::string& interface, const std::string& call, int error,
                       const std::string& hint) {
  std::string message = "SocketCAN bus " + interface + ": " + call + ": " + std::strerror(error);
  if (!hint.empty()) message += " (" + hint + ")";
  throw std::runtime_error(message);
}

std::uint32_t ToKernelId(const CanFrame& frame) {
  return frame.extended ? (frame.id | CAN_EFF_FLAG) : frame.id;
}

}  // namespace

bool SocketCanAvailable() {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) return false;
  close(s);
  return true;
}

SocketCanBus::SocketCanBus(SocketCanOptions options) : options_(std::move(options)) {
  const std::string& name = options_.interface;
  if (name.empty() || name.size() >= IFNAMSIZ) {
    throw std::runtime_error("SocketCAN bus: interface name '" + name + "' must have 1 to " +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }
  socket_ = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (socket_ < 0) {
    Fail(name, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno,
         errno == EAFNOSUPPORT ? "this kernel has no CAN: load the can and can-raw modules" : "");
  }
  try {
    const unsigned index = if_nametoindex(name.c_str());
    if (index == 0) {
      Fail(name, "if_nametoindex", errno, "no such network interface: see `ip link`");
    }
    if (options_.fd) {
      ifreq ifr{};
      std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
      if (ioctl(socket_, SIOCGIFMTU, &ifr) < 0) Fail(name, "ioctl(SIOCGIFMTU)", errno, "");
      if (ifr.ifr_mtu != CANFD_MTU) {
        throw std::runtime_error("SocketCAN bus " + name + ": CAN FD asked for, but the MTU is " +
                                 std::to_string(ifr.ifr_mtu) + ", not " +
                                 std::to_string(CANFD_MTU) + " (ip link set " + name +
                                 " mtu 72, or fd off)");
      }
      const int on = 1;
      if (setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) < 0) {
        Fail(name, "setsockopt(CAN_RAW_FD_FRAMES)", errno, "the kernel has no CAN FD");
      }
    }
    const can_err_mask_t errors = CAN_ERR_MASK;
    if (setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof(errors)) < 0) {
      Fail(name, "setsockopt(CAN_RAW_ERR_FILTER)", errno, "");
    }
    if (!options_.filters.empty()) {
      std::vector<can_filter> filters;
      for (const CanFilter& f : options_.filters) {
        can_filter k{};
        k.can_id = f.extended ? (f.id | CAN_EFF_FLAG) : f.id;
        k.can_mask = f.mask | CAN_EFF_FLAG | CAN_RTR_FLAG;
        filters.push_back(k);
      }
      if (setsockopt(socket_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
        Fail(name, "setsockopt(CAN_RAW_FILTER)", errno, "");
      }
    }
    const int stamping = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE |
                         SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE;
    if (setsockopt(socket_, SOL_SOCKET, SO_TIMESTAMPING, &stamping, sizeof(stamping)) < 0) {
      Fail(name, "setsockopt(SO_TIMESTAMPING)", errno, "");
    }
    const int on = 1;
    if (setsockopt(socket_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) < 0) {
      Fail(name, "setsockopt(SO_RXQ_OVFL)", errno, "");
    }
    if (options_.receive_buffer_bytes > 0 &&
        setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes,
                   sizeof(options_.receive_buffer_bytes)) < 0) {
      Fail(name, "setsockopt(SO_RCVBUF)", errno, "");
    }
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(index);
    if (bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) < 0) {
      Fail(name, "bind", errno, "");
    }
  } catch (...) {
    close(socket_);
    throw;
  }
}

SocketCanBus::~SocketCanBus() {
  if (socket_ >= 0) close(socket_);
}

CanStatus SocketCanBus::Write(const CanFrame& frame) {
  if (!IsValidCanFrame(frame) || (frame.fd && !options_.fd)) {
    ++counters_.tx_errors;
    return CanStatus::kInvalidFrame;
  }
  if (state_ == CanBusState::kBusOff) {
    ++counters_.tx_errors;
    return CanStatus::kBusOff;
  }
  canfd_frame k{};
  k.can_id = ToKernelId(frame);
  k.len = frame.len;
  if (frame.fd && frame.brs) k.flags = CANFD_BRS;
  std::memcpy(k.data, frame.data.data(), frame.len);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = write(socket_, &k, size);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.tx_frames;
    return CanStatus::kOk;
  }
  const int error = n < 0 ? errno : EIO;
  if (error == ENOBUFS || error == EAGAIN) {
    ++counters_.tx_queue_full;
    return CanStatus::kQueueFull;
  }
  ++counters_.tx_errors;
  return error == ENETDOWN ? CanStatus::kDown : CanStatus::kError;
}

CanStatus SocketCanBus::Read(CanFrame& out) {
  for (;;) {
    canfd_frame k{};
    iovec iov{&k, sizeof(k)};
    alignas(cmsghdr) char
        control[CMSG_SPACE(sizeof(scm_timestamping)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = recvmsg(socket_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int error = errno;
      if (error == EAGAIN || error == EWOULDBLOCK) return CanStatus::kEmpty;
      if (error == EINTR) continue;
      ++counters_.rx_errors;
      return error == ENETDOWN ? CanStatus::kDown : CanStatus::kError;
    }
    std::int64_t kernel_ns = 0;
    std::int64_t hardware_ns = 0;
    // Ancillary data cut short (no room for a stamp or the drop count) is not read at all: the
    // frame is kept, stamped at read time below, and the read counted.
    const bool truncated = (msg.msg_flags & MSG_CTRUNC) != 0;
    for (cmsghdr* c = truncated ? nullptr : CMSG_FIRSTHDR(&msg); c != nullptr;
         c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPING && c->cmsg_len >= CMSG_LEN(sizeof(scm_timestamping))) {
        scm_timestamping stamps{};
        std::memcpy(&stamps, CMSG_DATA(c), sizeof(stamps));
        kernel_ns = ToNs(stamps.ts[0]);
        hardware_ns = ToNs(stamps.ts[2]);
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        counters_.rx_overflows += drops - kernel_drops_;  // the kernel's count is cumulative
        kernel_drops_ = drops;
      }
    }
    if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
      ++counters_.rx_errors;
      continue;
    }
    if ((k.can_id & CAN_ERR_FLAG) != 0) {
      HandleErrorFrame(k.can_id, k.data);
      continue;
    }
    const bool fd = n == static_cast<ssize_t>(CANFD_MTU);
    out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
    out.id = k.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.fd = fd;
    out.brs = fd && (k.flags & CANFD_BRS) != 0;
    out.len = k.len;
    if (!IsValidCanFrame(out) || (k.can_id & CAN_RTR_FLAG) != 0) {
      // Remote frames are not used by CiA 402 here; count them with the malformed ones.
      ++counters_.rx_errors;
      continue;
    }
    std::memcpy(out.data.data(), k.data, k.len);
    if (truncated) ++counters_.rx_errors;
    // The kernel stamps in CLOCK_REALTIME; the process clock is CLOCK_MONOTONIC. The offset
    // is taken now, so an NTP step moves only frames stamped before it and read after it.
    const std::int64_t monotonic_now = ClockNs(CLOCK_MONOTONIC);
    out.timestamp_ns =
        kernel_ns != 0 ? kernel_ns - (ClockNs(CLOCK_REALTIME) - monotonic_now) : monotonic_now;
    out.hardware_timestamp_ns = hardware_ns;
    ++counters_.rx_frames;
    return CanStatus::kOk;
  }
}

void SocketCanBus::HandleErrorFrame(std::uint32_t can_id, const std::uint8_t* data) {
  ++counters_.error_frames;
  if ((can_id & CAN_ERR_BUSOFF) != 0) {
    if (state_ != CanBusState::kBusOff) ++counters_.bus_off_events;
    state_ = CanBusState::kBusOff;
    return;
  }
  if ((can_id & CAN_ERR_RESTARTED) != 0) {
    ++counters_.restarts;
    state_ = CanBusState::kErrorActive;
    return;
  }
  if ((can_id & CAN_ERR_CRTL) != 0) {
    const std::uint8_t crtl = data[1];
    if ((crtl & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) {
      ++counters_.controller_overflows;
    }
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = CanBusState::kErrorPassive;
    } else if ((crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      state_ = CanBusState::kErrorWarning;
#ifdef CAN_ERR_CRTL_ACTIVE
    } else if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = CanBusState::kErrorActive;
#endif
    }
  }
}

}  // namespace ace::io
