#include "ace/spin/cmax_worker.hpp"

#include <stdexcept>
#include <utility>

namespace ace::spin {

CmaxWorker::CmaxWorker(CmaxConfig config, const core::Clock& clock, std::size_t result_capacity,
                       std::function<void()> thread_setup)
    : estimator_(std::move(config)),
      clock_(clock),
      thread_setup_(std::move(thread_setup)),
      results_(result_capacity) {}

CmaxWorker::~CmaxWorker() {
  stop_.store(true, std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void CmaxWorker::Start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { Run(); });
}

CmaxJob* CmaxWorker::Job(std::size_t view) {
  return view < jobs_.size() ? &jobs_[view].Back() : nullptr;
}

bool CmaxWorker::Submit(std::size_t view) {
  if (view >= jobs_.size()) {
    refused_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  jobs_[view].Back().view = static_cast<std::uint8_t>(view);
  submitted_.fetch_add(1, std::memory_order_relaxed);
  if (jobs_[view].Publish()) superseded_.fetch_add(1, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_one();
  return true;
}

std::size_t CmaxWorker::Poll(CmaxEstimate* out, std::size_t capacity) {
  std::size_t n = 0;
  while (n < capacity && results_.TryPop(out[n]))
    ++n;
  return n;
}

CmaxWorkerCounters CmaxWorker::counters() const {
  CmaxWorkerCounters c;
  c.submitted = submitted_.load(std::memory_order_relaxed);
  c.superseded = superseded_.load(std::memory_order_relaxed);
  c.estimated = estimated_.load(std::memory_order_acquire);
  c.no_estimate = no_estimate_.load(std::memory_order_relaxed);
  c.results_dropped = results_dropped_.load(std::memory_order_relaxed);
  c.refused = refused_.load(std::memory_order_relaxed);
  return c;
}

void CmaxWorker::Run() {
  if (thread_setup_) thread_setup_();
  CmaxEstimate estimate;
  while (true) {
    const std::uint32_t seen = generation_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    bool worked = false;
    for (core::Mailbox<CmaxJob>& mailbox : jobs_) {
      if (!mailbox.Take()) continue;
      worked = true;
      const CmaxJob& job = mailbox.Front();
      estimate.view = job.view;
      estimate.window_end_ns = job.window_end_ns;
      estimate.started_ns = clock_.NowNs();
      estimate.result = estimator_.Estimate(job.window, job.initial_w);
      estimate.finished_ns = clock_.NowNs();
      if (estimate.result.status != CmaxStatus::kOk)
        no_estimate_.fetch_add(1, std::memory_order_relaxed);
      if (!results_.TryPush(estimate)) results_dropped_.fetch_add(1, std::memory_order_relaxed);
      // Last, so that a reader who sees the count also sees the estimate queued (or dropped).
      estimated_.fetch_add(1, std::memory_order_release);
      if (stop_.load(std::memory_order_acquire)) return;
    }
    // Sleep until a Submit (or the destructor) bumps the generation past what was seen before
    // the mailboxes were read: a window published meanwhile is not slept through.
    if (!worked) generation_.wait(seen, std::memory_order_acquire);
  }
}

}  // namespace ace::spin
