// Fragment reassembly and frame assembly by trigger index, with fixed capacity.
#include "ace/perception/frame_assembler.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace ace::perception {
namespace {

// Whether run a comes before run b in a mask: by row, then column, without overlap.
bool Before(const MaskRun& a, const MaskRun& b) {
  return a.row < b.row || (a.row == b.row && a.column + a.length <= b.column);
}

}  // namespace

FrameAssembler::FrameAssembler(const FrameAssemblerSettings& settings) : settings_(settings) {
  const std::set<std::uint16_t> ids(settings.camera_ids.begin(), settings.camera_ids.end());
  if (settings.camera_ids.empty() || ids.size() != settings.camera_ids.size()) {
    throw std::invalid_argument("frame assembler: expected one or more distinct camera ids");
  }
  if (!(settings.deadline_ns > 0) || settings.max_runs_per_mask == 0 ||
      settings.max_fragments_per_mask == 0 || settings.max_pending_frames == 0 ||
      settings.trigger_window == 0 || settings.resync_after == 0 || settings.min_cameras == 0) {
    throw std::invalid_argument(
        "frame assembler: expected a positive deadline, capacities, window and resync count");
  }
  // Two slots more than the pending frames: an evicted frame waits in one to be popped, and the
  // frame handed out by the last Pop stays valid in the other.
  frames_.resize(settings.max_pending_frames + 2);
  for (FrameSlot& frame : frames_) {
    frame.masks.resize(settings.camera_ids.size());
    for (MaskSlot& mask : frame.masks) {
      mask.have.resize(settings.max_fragments_per_mask);
      mask.first_run.resize(settings.max_fragments_per_mask);
      mask.run_count.resize(settings.max_fragments_per_mask);
      mask.runs.resize(settings.max_runs_per_mask);
    }
  }
  out_.resize(settings.camera_ids.size());
}

std::optional<std::size_t> FrameAssembler::CameraIndex(std::uint16_t id) const {
  for (std::size_t i = 0; i < settings_.camera_ids.size(); ++i) {
    if (settings_.camera_ids[i] == id) return i;
  }
  return std::nullopt;
}

FrameAssembler::FrameSlot* FrameAssembler::Oldest() {
  FrameSlot* oldest = nullptr;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    FrameSlot& f = frames_[i];
    if (f.used && i != released_ && (!oldest || f.trigger_index < oldest->trigger_index)) {
      oldest = &f;
    }
  }
  return oldest;
}

FrameAssembler::FrameSlot* FrameAssembler::SlotFor(std::uint64_t trigger, std::int64_t arrival_ns) {
  std::size_t pending = 0;
  FrameSlot* oldest_pending = nullptr;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    FrameSlot& f = frames_[i];
    if (!f.used || i == released_) continue;
    if (f.trigger_index == trigger) return f.evicted ? nullptr : &f;
    // A frame older than one already evicted would be passed on out of order: late.
    if (f.evicted && trigger < f.trigger_index) return nullptr;
    if (f.evicted) continue;
    ++pending;
    if (!oldest_pending || f.trigger_index < oldest_pending->trigger_index) oldest_pending = &f;
  }
  if (pending >= settings_.max_pending_frames) {
    // A datagram older than every pending frame is late rather than a reason to evict one.
    if (trigger < oldest_pending->trigger_index) return nullptr;
    // Pass the oldest on as it is; an evicted one still waiting to be popped is dropped.
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      FrameSlot& f = frames_[i];
      if (f.used && f.evicted && i != released_) {
        f.used = false;
        ++counts_.dropped_frames;
        last_passed_ = std::max(last_passed_.value_or(0), f.trigger_index);
      }
    }
    oldest_pending->evicted = true;
    ++counts_.evicted_frames;
  }
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    FrameSlot& f = frames_[i];
    if (f.used || i == released_) continue;
    f.used = true;
    f.evicted = false;
    f.trigger_index = trigger;
    f.first_arrival_ns = arrival_ns;
    f.complete_masks = 0;
    f.started_masks = 0;
    for (MaskSlot& m : f.masks) {
      m.started = m.complete = m.failed = false;
      m.received = 0;
    }
    return &f;
  }
  return nullptr;  // (unreachable: two slots more than the pending frames)
}

void FrameAssembler::Push(std::span<const std::uint8_t> datagram, std::int64_t arrival_ns) {
  ++counts_.datagrams;
  MaskFragment fragment;
  const MaskPacketError error = DecodeMaskFragment(datagram, fragment);
  if (error != MaskPacketError::kNone) {
    ++counts_.decode_errors[static_cast<int>(error)];
    return;
  }
  const auto camera = CameraIndex(fragment.header.camera_id);
  if (!camera) {
    ++counts_.unknown_camera;
    return;
  }
  const std::uint64_t trigger = fragment.header.trigger_index;
  if (newest_) {
    const std::uint64_t distance = trigger > *newest_ ? trigger - *newest_ : *newest_ - trigger;
    if (distance > settings_.trigger_window) {
      ++counts_.out_of_window;
      if (++out_of_window_run_ < settings_.resync_after) return;
      // The triggers jumped for good: start over from this datagram.
      ++counts_.resyncs;
      for (std::size_t i = 0; i < frames_.size(); ++i) {
        if (i != released_) frames_[i].used = false;
      }
      last_passed_.reset();
      newest_.reset();
    }
  }
  out_of_window_run_ = 0;
  if (last_passed_ && trigger <= *last_passed_) {
    ++counts_.late;
    return;
  }
  if (fragment.fragment_count > settings_.max_fragments_per_mask) {
    ++counts_.too_large;
    return;
  }
  FrameSlot* frame = SlotFor(trigger, arrival_ns);
  if (!frame) {
    ++counts_.late;
    return;
  }
  newest_ = std::max(newest_.value_or(trigger), trigger);
  AddFragment(*frame, frame->masks[*camera], fragment);
}

void FrameAssembler::AddFragment(FrameSlot& frame, MaskSlot& mask, const MaskFragment& fragment) {
  if (mask.failed) {
    ++counts_.of_failed_masks;
    return;
  }
  if (!mask.started) {
    mask.started = true;
    ++frame.started_masks;
    mask.header = fragment.header;
    mask.fragment_count = fragment.fragment_count;
    std::fill_n(mask.have.begin(), mask.fragment_count, std::uint8_t{0});
  } else if (!(fragment.header == mask.header) || fragment.fragment_count != mask.fragment_count) {
    ++counts_.header_mismatch;
    mask.failed = true;
    return;
  }
  const std::uint16_t index = fragment.fragment_index;
  if (mask.complete || mask.have[index]) {
    ++counts_.duplicate;
    return;
  }
  if (std::uint64_t{fragment.first_run} + fragment.run_count > settings_.max_runs_per_mask) {
    ++counts_.too_large;
    mask.failed = true;
    return;
  }
  for (std::uint32_t i = 0; i < fragment.run_count; ++i)
    mask.runs[fragment.first_run + i] = fragment.Run(i);
  mask.have[index] = 1;
  mask.first_run[index] = fragment.first_run;
  mask.run_count[index] = fragment.run_count;
  if (++mask.received == mask.fragment_count) FinishMask(frame, mask);
}

void FrameAssembler::FinishMask(FrameSlot& frame, MaskSlot& mask) {
  // The fragments must tile the mask in order: each starts where the previous ended, and the
  // runs stay ordered across the boundary (each fragment's own order the decoder checked).
  std::uint32_t next = 0;
  for (std::uint16_t i = 0; i < mask.fragment_count; ++i) {
    if (mask.first_run[i] != next ||
        (next > 0 && mask.run_count[i] > 0 && !Before(mask.runs[next - 1], mask.runs[next]))) {
      ++counts_.bad_reassembly;
      mask.failed = true;
      return;
    }
    next += mask.run_count[i];
  }
  mask.complete = true;
  mask.total_runs = next;
  ++frame.complete_masks;
}

std::optional<AssembledFrame> FrameAssembler::Pop(std::int64_t now_ns) {
  if (released_ < frames_.size()) frames_[released_].used = false;
  released_ = SIZE_MAX;
  FrameSlot* oldest = Oldest();
  bool all = false;
  while (true) {
    if (!oldest) return std::nullopt;
    all = oldest->complete_masks == oldest->masks.size();
    if (!all && !oldest->evicted && now_ns - oldest->first_arrival_ns < settings_.deadline_ns) {
      return std::nullopt;
    }
    if (oldest->started_masks >= settings_.min_cameras) break;
    oldest->used = false;
    ++counts_.sparse_frames;
    oldest = Oldest();
  }
  for (std::size_t k = 0; k < out_.size(); ++k) {
    const MaskSlot& m = oldest->masks[k];
    out_[k].complete = m.complete;
    out_[k].header = m.header;
    out_[k].runs = m.complete ? std::span<const MaskRun>(m.runs.data(), m.total_runs)
                              : std::span<const MaskRun>();
  }
  ++counts_.frames;
  if (!all) ++counts_.incomplete_frames;
  last_passed_ = std::max(last_passed_.value_or(0), oldest->trigger_index);
  released_ = static_cast<std::size_t>(oldest - frames_.data());
  AssembledFrame frame;
  frame.trigger_index = oldest->trigger_index;
  frame.first_arrival_ns = oldest->first_arrival_ns;
  frame.masks = out_;
  frame.complete_masks = oldest->complete_masks;
  return frame;
}

std::optional<std::int64_t> FrameAssembler::NextDeadline() const {
  std::optional<std::int64_t> deadline;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const FrameSlot& f = frames_[i];
    if (!f.used || i == released_) continue;
    const std::int64_t d =
        f.evicted ? f.first_arrival_ns : f.first_arrival_ns + settings_.deadline_ns;
    deadline = std::min(deadline.value_or(d), d);
  }
  return deadline;
}

}  // namespace ace::perception
