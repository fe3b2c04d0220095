// Frame assembly (issue 4, deliverable 4): the datagrams of all cameras' masks, in whatever order
// and completeness the network delivers them, into one frame per trigger index. Fragments of a
// camera's mask are reassembled (their headers must agree and their runs follow each other); a
// frame goes on when every camera's mask is complete or its deadline, counted from its first
// datagram's arrival, has passed; datagrams for a trigger already passed on are late, counted
// and dropped. Every datagram that cannot be used is counted by reason. Fixed capacity, set at
// construction: nothing is allocated afterwards (the perception thread's path).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "ace/perception/mask_packet.hpp"

namespace ace::perception {

struct FrameAssemblerSettings {
  std::vector<std::uint16_t> camera_ids;  // the rig's cameras; a frame has one slot per id
  // A frame waits at most this long after its first datagram arrived [ns] (a fifth of the
  // 5 ms trigger period by default).
  std::int64_t deadline_ns = 1'000'000;
  std::uint32_t max_runs_per_mask = 4096;
  std::uint16_t max_fragments_per_mask = 64;
  // Frames being assembled at once; a datagram of a newer trigger when all are in use passes
  // the oldest on as it is (an evicted frame not yet popped when another must go is dropped).
  std::size_t max_pending_frames = 4;
  // A trigger more than this far from the newest one (ahead or behind) is out of the window:
  // counted and dropped, unless `resync_after` such datagrams come in a row, which means the
  // triggers really jumped (a restarted trigger source): the assembler then starts over.
  std::uint64_t trigger_window = 200;
  std::uint32_t resync_after = 50;
  // A frame due with datagrams of fewer cameras than this is discarded, not passed on, and does
  // not make older triggers late: one view cannot be triangulated, and a lone datagram whose
  // trigger index was damaged would otherwise end every frame before it.
  std::size_t min_cameras = 2;
};

// Why datagrams were not used, and what was passed on.
struct FrameAssemblerCounts {
  std::uint64_t datagrams = 0;
  std::uint64_t decode_errors[kMaskPacketErrorCount] = {};  // by MaskPacketError (kNone unused)
  std::uint64_t unknown_camera = 0;
  std::uint64_t late = 0;               // its trigger already passed on
  std::uint64_t duplicate = 0;          // a fragment already received
  std::uint64_t header_mismatch = 0;    // disagrees with the mask's earlier fragments
  std::uint64_t bad_reassembly = 0;     // fragments whose runs do not follow each other
  std::uint64_t too_large = 0;          // more runs or fragments than the capacity
  std::uint64_t frames = 0;             // passed on
  std::uint64_t incomplete_frames = 0;  // passed on without every camera's mask
  std::uint64_t evicted_frames = 0;     // passed on early for a newer trigger
  std::uint64_t dropped_frames = 0;     // evicted and replaced before they were popped
  std::uint64_t sparse_frames = 0;      // due with fewer than min_cameras: discarded
  std::uint64_t of_failed_masks = 0;    // more datagrams of a mask already refused
  std::uint64_t out_of_window = 0;
  std::uint64_t resyncs = 0;
};

// One camera's mask in an assembled frame. `complete` masks have every fragment, checked; the
// runs are ordered by row and column across the whole mask.
struct AssembledMask {
  bool complete = false;
  MaskHeader header;
  std::span<const MaskRun> runs;  // empty unless complete
};

struct AssembledFrame {
  std::uint64_t trigger_index = 0;
  std::int64_t first_arrival_ns = 0;
  std::span<const AssembledMask> masks;  // in the order of the settings' camera ids
  std::size_t complete_masks = 0;
};

class FrameAssembler {
 public:
  // Throws std::invalid_argument for no cameras, repeated ids, a non-positive deadline or zero
  // capacities.
  explicit FrameAssembler(const FrameAssemblerSettings& settings);

  // Takes one datagram that arrived at `arrival_ns` (the receiver's monotonic clock).
  void Push(std::span<const std::uint8_t> datagram, std::int64_t arrival_ns);

  // The oldest frame, if it is complete or its deadline has passed at `now_ns` (or it was
  // evicted). Its spans stay valid until the next Pop (Push never reuses its slot).
  std::optional<AssembledFrame> Pop(std::int64_t now_ns);

  // When the oldest pending frame's deadline passes; none without pending frames.
  std::optional<std::int64_t> NextDeadline() const;

  const FrameAssemblerCounts& counts() const { return counts_; }

 private:
  struct MaskSlot {
    bool started = false;
    bool complete = false;
    bool failed = false;  // a fragment disagreed: the mask is dropped for this frame
    MaskHeader header;
    std::uint16_t fragment_count = 0;
    std::uint16_t received = 0;
    std::uint32_t total_runs = 0;          // once complete
    std::vector<std::uint8_t> have;        // per fragment
    std::vector<std::uint32_t> first_run;  // per fragment
    std::vector<std::uint32_t> run_count;  // per fragment
    std::vector<MaskRun> runs;             // at their index in the mask
  };
  struct FrameSlot {
    bool used = false;
    bool evicted = false;
    std::uint64_t trigger_index = 0;
    std::int64_t first_arrival_ns = 0;
    std::size_t complete_masks = 0;
    std::size_t started_masks = 0;
    std::vector<MaskSlot> masks;
  };

  std::optional<std::size_t> CameraIndex(std::uint16_t id) const;
  FrameSlot* SlotFor(std::uint64_t trigger, std::int64_t arrival_ns);
  void AddFragment(FrameSlot& frame, MaskSlot& mask, const MaskFragment& fragment);
  void FinishMask(FrameSlot& frame, MaskSlot& mask);
  FrameSlot* Oldest();

  FrameAssemblerSettings settings_;
  std::vector<FrameSlot> frames_;
  std::vector<AssembledMask> out_;
  std::optional<std::uint64_t> last_passed_;  // the newest trigger passed on
  std::optional<std::uint64_t> newest_;       // the newest trigger accepted
  std::uint32_t out_of_window_run_ = 0;
  std::size_t released_ = SIZE_MAX;  // the slot handed out by the last Pop
  FrameAssemblerCounts counts_;
};

}  // namespace ace::perception
