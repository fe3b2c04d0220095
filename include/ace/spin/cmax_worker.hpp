// CMax off the pipeline's thread (issue 5, deliverable 5: "it runs asynchronously and never
// blocks the pipeline"): the design's `cmax` thread. The spin thread hands each view's window to
// the worker through a latest-value mailbox (a window still waiting when the next one of its view
// comes is superseded: CMax is the slow refinement, the newest window is the one worth its
// time); the worker estimates and hands the results back through a bounded queue. Neither side
// ever waits for the other (no lock: the worker sleeps on an atomic), and the spin thread's side
// does not allocate once the mailboxes' windows have reached their largest size. The worker's
// CMax allocates its workspace per window: it is not a real-time thread.
//
// An estimate is the same, bit for bit, as CmaxEstimator::Estimate on the same window and start:
// replay, which must not depend on thread timing, calls the estimator directly instead.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>

#include "ace/core/clock.hpp"
#include "ace/core/mailbox.hpp"
#include "ace/core/spsc_queue.hpp"
#include "ace/spin/cmax.hpp"
#include "ace/spin/spin_fusion.hpp"

namespace ace::spin {

inline constexpr std::size_t kMaxCmaxViews = static_cast<std::size_t>(kMaxSpinViews);

// One view's window and where to start from (the fused spin, or the view's last estimate).
struct CmaxJob {
  std::uint8_t view = 0;
  std::int64_t window_end_ns = 0;  // the window's last event, process clock
  CmaxWindow window;
  Eigen::Vector3d initial_w = Eigen::Vector3d::Zero();
};

struct CmaxEstimate {
  std::uint8_t view = 0;
  std::int64_t window_end_ns = 0;
  std::int64_t started_ns = 0;   // when the worker took the window
  std::int64_t finished_ns = 0;  // when its estimate was done
  CmaxResult result;
};

struct CmaxWorkerCounters {
  std::uint64_t submitted = 0;
  // Replaced by their view's next window before the worker took them.
  std::uint64_t superseded = 0;
  // Windows the worker took and estimated (their results queued or dropped).
  std::uint64_t estimated = 0;
  std::uint64_t no_estimate = 0;      // of those, the ones without a usable result (status not ok)
  std::uint64_t results_dropped = 0;  // the results queue was full
  std::uint64_t refused = 0;          // a view out of range
};

class CmaxWorker {
 public:
  // `thread_setup` runs first on the worker's thread (priority, affinity, name). The worker does
  // not run until Start(). Throws std::invalid_argument for an unusable CMax configuration or a
  // results capacity of 0.
  CmaxWorker(CmaxConfig config, const core::Clock& clock, std::size_t result_capacity = 16,
             std::function<void()> thread_setup = {});
  ~CmaxWorker();  // stops and joins the thread; a window being estimated is finished first

  CmaxWorker(const CmaxWorker&) = delete;
  CmaxWorker& operator=(const CmaxWorker&) = delete;

  void Start();

  // The spin thread's side (one thread). Submit: fill every field of Job(view) in place (it holds
  // an older window; its vectors keep their capacity from window to window), then Submit(view).
  // False, and counted, for a view out of range.
  CmaxJob* Job(std::size_t view);
  bool Submit(std::size_t view);
  // The estimates finished since the last call, oldest first, into `out` (at most its size).
  std::size_t Poll(CmaxEstimate* out, std::size_t capacity);

  // Counters, from any thread.
  CmaxWorkerCounters counters() const;

 private:
  void Run();

  CmaxEstimator estimator_;
  const core::Clock& clock_;
  std::function<void()> thread_setup_;
  std::array<core::Mailbox<CmaxJob>, kMaxCmaxViews> jobs_;
  core::SpscQueue<CmaxEstimate> results_;
  // Bumped by every Submit; the worker sleeps on it (atomic wait: no lock on either side).
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> submitted_{0}, superseded_{0}, estimated_{0}, no_estimate_{0},
      results_dropped_{0}, refused_{0};
  std::thread thread_;
};

}  // namespace ace::spin
