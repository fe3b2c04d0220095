// A latest-value mailbox between one writer and one reader: a triple buffer. The writer never
// waits and never overwrites the slot the reader holds; the reader always gets the newest
// complete value. This is how the policy thread hands a new 1 kHz segment to the CAN thread
// (../shared/design.md). Unlike a seqlock, no byte is ever read while it is written, so it is
// free of data races in the C++ memory model and works for any copyable T.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace ace::core {

template <typename T>
class Mailbox {
 public:
  Mailbox() = default;
  explicit Mailbox(const T& initial) { slots_.fill(initial); }

  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // Writer side: the writer fills Back() in place (no copy of a large T), then Publish()es it.
  // Publish() returns true if it replaced a value the reader had not taken.
  T& Back() { return slots_[back_]; }
  bool Publish() {
    const std::uint8_t old = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = old & kIndexMask;
    return (old & kFresh) != 0;
  }
  void Write(const T& value) {
    Back() = value;
    Publish();
  }

  // Reader side: takes the newest published value if there is one the reader has not taken
  // yet. Returns true if Front() changed. Front() stays valid until the next Take().
  bool Take() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndexMask;
    return true;
  }
  const T& Front() const { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0;                // writer's slot
  std::atomic<std::uint8_t> middle_{1};  // the exchanged slot, with the fresh bit
  std::uint8_t front_ = 2;               // reader's slot
};

}  // namespace ace::core
