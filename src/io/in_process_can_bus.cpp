#include "ace/io/in_process_can_bus.hpp"

#include <limits>
#include <stdexcept>

namespace ace::io {

bool InProcessCanNode::Ring::Push(const Queued& q) {
  if (size == slots.size()) return false;
  slots[(head + size) % slots.size()] = q;
  ++size;
  return true;
}

void InProcessCanNode::Ring::Pop() {
  head = (head + 1) % slots.size();
  --size;
}

InProcessCanNode::InProcessCanNode(InProcessCanNetwork& network, std::size_t index,
                                   const InProcessCanBusOptions& options)
    : network_(&network), index_(index) {
  tx_.slots.resize(options.tx_queue_frames);
  rx_.slots.resize(options.rx_queue_frames);
}

CanStatus InProcessCanNode::Write(const CanFrame& frame) {
  if (!IsValidCanFrame(frame) || (frame.fd && !network_->options_.fd)) {
    ++counters_.tx_errors;
    return CanStatus::kInvalidFrame;
  }
  network_->Pump();
  if (network_->bus_off_) {
    ++counters_.tx_errors;
    return CanStatus::kBusOff;
  }
  if (!tx_.Push({frame, network_->clock_->NowNs()})) {
    ++counters_.tx_queue_full;
    return CanStatus::kQueueFull;
  }
  return CanStatus::kOk;
}

CanStatus InProcessCanNode::Read(CanFrame& out) {
  network_->Pump();
  if (rx_.size == 0) return CanStatus::kEmpty;
  out = rx_.Front().frame;
  out.timestamp_ns = rx_.Front().time_ns;
  rx_.Pop();
  ++counters_.rx_frames;
  return CanStatus::kOk;
}

CanBusState InProcessCanNode::state() const {
  return network_->bus_off_ ? CanBusState::kBusOff : CanBusState::kErrorActive;
}

std::string_view InProcessCanNode::name() const {
  return network_->options_.name;
}

InProcessCanNetwork::InProcessCanNetwork(core::Clock& clock, InProcessCanBusOptions options)
    : clock_(&clock), options_(std::move(options)) {
  if (!(options_.rates.nominal_bps > 0.0) || options_.rates.data_bps < 0.0) {
    throw std::invalid_argument("in-process CAN bus " + options_.name +
                                ": bit rates must be positive");
  }
  if (options_.tx_queue_frames == 0 || options_.rx_queue_frames == 0) {
    throw std::invalid_argument("in-process CAN bus " + options_.name +
                                ": queue lengths must be positive");
  }
  start_ns_ = clock_->NowNs();
  bus_free_ns_ = start_ns_;
}

InProcessCanNode& InProcessCanNetwork::AddNode() {
  nodes_.push_back(
      std::unique_ptr<InProcessCanNode>(new InProcessCanNode(*this, nodes_.size(), options_)));
  return *nodes_.back();
}

void InProcessCanNetwork::Pump() {
  const std::int64_t now = clock_->NowNs();
  for (;;) {
    // The bus goes idle at bus_free_ns_ or when the first frame is queued, whichever is later;
    // the frames queued by then arbitrate, the lowest identifier winning (node order on a tie,
    // which a real bus would not have: two nodes never send the same identifier).
    std::int64_t earliest = std::numeric_limits<std::int64_t>::max();
    for (const auto& node : nodes_) {
      if (node->tx_.size > 0) earliest = std::min(earliest, node->tx_.Front().time_ns);
    }
    if (earliest == std::numeric_limits<std::int64_t>::max()) return;
    const std::int64_t start = std::max(bus_free_ns_, earliest);
    if (start > now) return;
    InProcessCanNode* winner = nullptr;
    for (const auto& node : nodes_) {
      if (node->tx_.size == 0 || node->tx_.Front().time_ns > start) continue;
      const CanFrame& f = node->tx_.Front().frame;
      if (winner == nullptr || f.id < winner->tx_.Front().frame.id) winner = node.get();
    }
    const CanFrame& frame = winner->tx_.Front().frame;
    const std::int64_t end = start + WorstCaseFrameTimeNs(frame, options_.rates);
    if (end > now) return;
    for (const auto& node : nodes_) {
      if (node.get() == winner) continue;
      if (!node->rx_.Push({frame, end})) ++node->counters_.rx_overflows;
    }
    ++winner->counters_.tx_frames;
    winner->tx_.Pop();
    busy_ns_ += end - start;
    bus_free_ns_ = end;
  }
}

std::int64_t InProcessCanNetwork::IdleAtNs() const {
  std::int64_t t = std::max(bus_free_ns_, clock_->NowNs());
  for (const auto& node : nodes_) {
    const InProcessCanNode::Ring& tx = node->tx_;
    for (std::size_t i = 0; i < tx.size; ++i) {
      t += WorstCaseFrameTimeNs(tx.slots[(tx.head + i) % tx.slots.size()].frame, options_.rates);
    }
  }
  return t;
}

void InProcessCanNetwork::SetBusOff(bool bus_off) {
  if (bus_off == bus_off_) return;
  bus_off_ = bus_off;
  for (const auto& node : nodes_) {
    if (bus_off) {
      ++node->counters_.bus_off_events;
      // A controller going bus-off abandons its pending transmissions.
      node->tx_.head = 0;
      node->tx_.size = 0;
    } else {
      ++node->counters_.restarts;
    }
  }
}

double InProcessCanNetwork::Load() const {
  const std::int64_t elapsed = clock_->NowNs() - start_ns_;
  return elapsed > 0 ? static_cast<double>(busy_ns_) / static_cast<double>(elapsed) : 0.0;
}

}  // namespace ace::io
