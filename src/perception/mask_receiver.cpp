// UDP reception of mask datagrams with recvmmsg.
#include "ace/perception/mask_receiver.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <system_error>

namespace ace::perception {
namespace {

constexpr std::size_t kMaxPorts = 64;

[[noreturn]] void Fail(const std::string& what, const MaskReceiverSettings& s, std::uint16_t port) {
  throw std::system_error(errno, std::generic_category(),
                          "mask receiver: " + what + " " + s.address + ":" + std::to_string(port));
}

}  // namespace

MaskReceiver::MaskReceiver(const MaskReceiverSettings& settings) : settings_(settings) {
  if (settings.ports.empty() || settings.ports.size() > kMaxPorts || settings.batch == 0 ||
      settings.max_datagram == 0 || settings.max_batches == 0) {
    throw std::invalid_argument(
        "mask receiver: expected 1 to 64 ports, a batch, batches per call and a datagram size");
  }
  ::sockaddr_in address{};
  address.sin_family = AF_INET;
  if (::inet_pton(AF_INET, settings.address.c_str(), &address.sin_addr) != 1) {
    throw std::invalid_argument("mask receiver: '" + settings.address + "' is not an IPv4 address");
  }
  try {
    for (const std::uint16_t port : settings.ports) {
      const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0) Fail("cannot open a UDP socket for", settings, port);
      sockets_.push_back(fd);
      // Best effort: without the privilege the kernel caps it at rmem_max.
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &settings.receive_buffer_bytes,
                   sizeof settings.receive_buffer_bytes);
      address.sin_port = htons(port);
      if (::bind(fd, reinterpret_cast<const ::sockaddr*>(&address), sizeof address) != 0) {
        Fail("cannot bind", settings, port);
      }
      ::sockaddr_in bound{};
      ::socklen_t length = sizeof bound;
      ::getsockname(fd, reinterpret_cast<::sockaddr*>(&bound), &length);
      bound_ports_.push_back(ntohs(bound.sin_port));
    }
  } catch (...) {
    for (const int fd : sockets_)
      ::close(fd);
    throw;
  }
  // One byte more than the largest datagram taken, so that MSG_TRUNC marks every longer one.
  const std::size_t slot = settings.max_datagram + 1;
  buffers_.resize(settings.batch * slot);
  iovecs_.resize(settings.batch);
  messages_.resize(settings.batch);
  for (std::size_t i = 0; i < settings.batch; ++i) {
    iovecs_[i] = {buffers_.data() + i * slot, slot};
    messages_[i] = {};
    messages_[i].msg_hdr.msg_iov = &iovecs_[i];
    messages_[i].msg_hdr.msg_iovlen = 1;
  }
}

MaskReceiver::~MaskReceiver() {
  for (const int fd : sockets_)
    ::close(fd);
}

bool MaskReceiver::Wait(int timeout_ms) {
  // (at most kMaxPorts: a fixed array keeps this allocation-free)
  ::pollfd fds[kMaxPorts];
  const std::size_t n = sockets_.size();
  for (std::size_t i = 0; i < n; ++i)
    fds[i] = {sockets_[i], POLLIN, 0};
  const int ready = ::poll(fds, n, timeout_ms);
  if (ready < 0 && errno != EINTR) {
    ++counts_.errors;
    counts_.last_errno = errno;
  }
  return ready > 0;
}

std::size_t MaskReceiver::Receive(std::int64_t now_ns, FrameAssembler& assembler,
                                  const DatagramTap* tap) {
  std::size_t handed = 0;
  for (const int fd : sockets_) {
    for (std::size_t batch = 0; batch < settings_.max_batches; ++batch) {
      for (::mmsghdr& m : messages_) {
        m.msg_hdr.msg_flags = 0;
        m.msg_len = 0;
      }
      const int received = ::recvmmsg(fd, messages_.data(), static_cast<unsigned>(messages_.size()),
                                      MSG_DONTWAIT, nullptr);
      if (received < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
          ++counts_.errors;
          counts_.last_errno = errno;
        }
        break;
      }
      for (int i = 0; i < received; ++i) {
        const ::mmsghdr& m = messages_[static_cast<std::size_t>(i)];
        if ((m.msg_hdr.msg_flags & MSG_TRUNC) || m.msg_len > settings_.max_datagram) {
          ++counts_.oversized;
          continue;
        }
        const std::span<const std::uint8_t> datagram(
            static_cast<const std::uint8_t*>(iovecs_[static_cast<std::size_t>(i)].iov_base),
            m.msg_len);
        if (tap != nullptr) (*tap)(datagram, now_ns);
        assembler.Push(datagram, now_ns);
        ++counts_.datagrams;
        ++handed;
      }
      if (static_cast<std::size_t>(received) < messages_.size()) break;
    }
  }
  return handed;
}

}  // namespace ace::perception
