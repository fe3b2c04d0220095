// A bounded single-producer single-consumer ring buffer: the queues between the pipeline's
// threads and the recorder and telemetry threads (../shared/design.md). Wait-free on both ends,
// no allocation after construction. A full queue refuses the push; the producer counts it as a
// drop (a real-time thread must never wait for a slow consumer).
#pragma once

#include <atomic>
#include <bit>
#include <cstddef>
#include <memory>
#include <new>
#include <stdexcept>
#include <utility>

namespace ace::core {

// Two indices written by different threads live on their own cache lines.
inline constexpr std::size_t kCacheLineBytes = 64;

template <typename T>
class SpscQueue {
 public:
  // Holds up to `capacity` elements, rounded up to a power of two. Throws std::invalid_argument
  // for a capacity of 0.
  explicit SpscQueue(std::size_t capacity)
      : mask_(RoundedCapacity(capacity) - 1), slots_(std::make_unique<T[]>(mask_ + 1)) {}

  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  // Producer side. False (and `value` untouched) when the queue is full.
  bool TryPush(const T& value) { return Emplace(value); }
  bool TryPush(T&& value) { return Emplace(std::move(value)); }

  // Consumer side. False when the queue is empty.
  bool TryPop(T& out) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return false;
    out = std::move(slots_[head & mask_]);
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  std::size_t capacity() const { return mask_ + 1; }
  // Exact when called from either end while the other is idle; a snapshot otherwise.
  std::size_t size() const {
    return tail_.load(std::memory_order_acquire) - head_.load(std::memory_order_acquire);
  }

 private:
  static std::size_t RoundedCapacity(std::size_t capacity) {
    if (capacity == 0) throw std::invalid_argument("SpscQueue: capacity must be positive");
    return std::bit_ceil(capacity);
  }

  template <typename U>
  bool Emplace(U&& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) > mask_) return false;
    slots_[tail & mask_] = std::forward<U>(value);
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  const std::size_t mask_;
  std::unique_ptr<T[]> slots_;
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};  // next slot to pop
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};  // next slot to push
};

}  // namespace ace::core
