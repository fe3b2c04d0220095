// Frame assembly: fragments of nine cameras' masks in any order into frames by trigger, the
// deadline, and every kind of unusable datagram counted by its reason, without allocating.
#include "ace/perception/frame_assembler.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "allocation_counter.hpp"

namespace ace::perception {
namespace {

using Datagram = std::vector<std::uint8_t>;

constexpr std::int64_t kMs = 1'000'000;

FrameAssemblerSettings NineCameras() {
  FrameAssemblerSettings s;
  for (std::uint16_t id = 0; id < 9; ++id)
    s.camera_ids.push_back(static_cast<std::uint16_t>(10 + id));  // ids 10 .. 18
  return s;
}

// A mask of `blobs` square blobs of side 12, different per camera and trigger.
std::vector<MaskRun> MaskOf(int camera, std::uint64_t trigger, int blobs) {
  std::vector<MaskRun> runs;
  for (int b = 0; b < blobs; ++b) {
    const int row0 = 20 * b + static_cast<int>(trigger % 7);
    for (int r = 0; r < 12; ++r)
      runs.push_back(
          {static_cast<std::uint16_t>(row0 + r), static_cast<std::uint16_t>(30 * camera + b), 12});
  }
  return runs;
}

MaskHeader HeaderOf(int camera, std::uint64_t trigger) {
  MaskHeader h;
  h.camera_id = static_cast<std::uint16_t>(10 + camera);
  h.trigger_index = trigger;
  h.exposure_ns = static_cast<std::int64_t>(trigger) * 5 * kMs;
  h.width = 1440;
  h.height = 1080;
  return h;
}

// Every camera's datagrams for one trigger; 40 blobs is 480 runs, three fragments.
std::vector<Datagram> FrameDatagrams(std::uint64_t trigger, int blobs = 40) {
  std::vector<Datagram> all;
  for (int camera = 0; camera < 9; ++camera) {
    for (Datagram& d : EncodeMask(HeaderOf(camera, trigger), MaskOf(camera, trigger, blobs)))
      all.push_back(std::move(d));
  }
  return all;
}

void ExpectFrame(const AssembledFrame& frame, std::uint64_t trigger, int blobs = 40) {
  EXPECT_EQ(frame.trigger_index, trigger);
  ASSERT_EQ(frame.masks.size(), 9u);
  for (int camera = 0; camera < 9; ++camera) {
    const AssembledMask& m = frame.masks[camera];
    if (!m.complete) continue;
    EXPECT_EQ(m.header, HeaderOf(camera, trigger));
    const std::vector<MaskRun> expected = MaskOf(camera, trigger, blobs);
    EXPECT_TRUE(std::equal(m.runs.begin(), m.runs.end(), expected.begin(), expected.end()))
        << "camera " << camera << " trigger " << trigger;
  }
}

TEST(FrameAssembler, ShuffledFragmentsOfTwoTriggersBecomeTheirFramesInOrder) {
  FrameAssembler assembler(NineCameras());
  std::vector<Datagram> datagrams = FrameDatagrams(7);
  ASSERT_EQ(datagrams.size(), 27u);
  for (Datagram& d : FrameDatagrams(8))
    datagrams.push_back(std::move(d));
  core::Rng rng(1);
  for (std::size_t i = datagrams.size() - 1; i > 0; --i)
    std::swap(datagrams[i],
              datagrams[static_cast<std::size_t>(rng.Uniform() * static_cast<double>(i + 1))]);
  for (const Datagram& d : datagrams)
    assembler.Push(d, 1 * kMs);
  // Both complete: passed on at once, the older first, without waiting for the deadline.
  auto first = assembler.Pop(1 * kMs);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->complete_masks, 9u);
  ExpectFrame(*first, 7);
  auto second = assembler.Pop(1 * kMs);
  ASSERT_TRUE(second.has_value());
  ExpectFrame(*second, 8);
  EXPECT_FALSE(assembler.Pop(1 * kMs).has_value());
  EXPECT_FALSE(assembler.NextDeadline().has_value());
  EXPECT_EQ(assembler.counts().frames, 2u);
  EXPECT_EQ(assembler.counts().incomplete_frames, 0u);
  EXPECT_EQ(assembler.counts().datagrams, 54u);
}

TEST(FrameAssembler, AMissingCameraHoldsTheFrameUntilItsDeadline) {
  FrameAssemblerSettings settings = NineCameras();
  settings.deadline_ns = 2 * kMs;
  FrameAssembler assembler(settings);
  const std::vector<Datagram> datagrams = FrameDatagrams(3);
  // Camera 4's three fragments are lost, and one of camera 5's.
  for (std::size_t i = 0; i < datagrams.size(); ++i) {
    if (i / 3 == 4 || i == 16) continue;
    assembler.Push(datagrams[i], 10 * kMs + static_cast<std::int64_t>(i));
  }
  EXPECT_EQ(assembler.NextDeadline(), 12 * kMs);
  EXPECT_FALSE(assembler.Pop(12 * kMs - 1).has_value());
  const auto frame = assembler.Pop(12 * kMs);
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->complete_masks, 7u);
  EXPECT_FALSE(frame->masks[4].complete);
  EXPECT_FALSE(frame->masks[5].complete);
  EXPECT_TRUE(frame->masks[5].runs.empty());
  ExpectFrame(*frame, 3);
  EXPECT_EQ(assembler.counts().incomplete_frames, 1u);
  // The lost fragments turn up after all: late.
  assembler.Push(datagrams[12], 13 * kMs);
  assembler.Push(datagrams[16], 13 * kMs);
  EXPECT_EQ(assembler.counts().late, 2u);
  EXPECT_FALSE(assembler.Pop(20 * kMs).has_value());
}

TEST(FrameAssembler, DuplicatesMismatchesAndBadTilingsAreCountedAndTheRestKept) {
  FrameAssembler assembler(NineCameras());
  std::vector<Datagram> datagrams = FrameDatagrams(5);
  // Camera 0: fragment 1 twice (the second a duplicate).
  assembler.Push(datagrams[1], 0);
  // Camera 1: fragment 2 with another exposure time stamp (a byte of offset 16 changed).
  datagrams[5][16] ^= 1;
  // Camera 2: fragment 1 claims to start one run later than fragment 0 ended.
  std::uint32_t first_run = 0;
  std::memcpy(&first_run, &datagrams[7][32], 4);
  ++first_run;
  std::memcpy(&datagrams[7][32], &first_run, 4);
  for (const Datagram& d : datagrams)
    assembler.Push(d, 0);
  const auto frame = assembler.Pop(10 * kMs);
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->complete_masks, 7u);
  EXPECT_TRUE(frame->masks[0].complete);
  EXPECT_FALSE(frame->masks[1].complete);
  EXPECT_FALSE(frame->masks[2].complete);
  ExpectFrame(*frame, 5);
  const FrameAssemblerCounts& c = assembler.counts();
  EXPECT_EQ(c.duplicate, 1u);
  EXPECT_EQ(c.header_mismatch, 1u);
  EXPECT_EQ(c.bad_reassembly, 1u);
}

TEST(FrameAssembler, UnknownCamerasAndMalformedDatagramsAreCountedByReason) {
  FrameAssembler assembler(NineCameras());
  Datagram stranger = EncodeMask(HeaderOf(20, 1), {}).front();  // camera id 30
  assembler.Push(stranger, 0);
  Datagram truncated = FrameDatagrams(1).front();
  truncated.resize(30);
  assembler.Push(truncated, 0);
  Datagram bad_magic = FrameDatagrams(1).front();
  bad_magic[0] = 'X';
  assembler.Push(bad_magic, 0);
  assembler.Push({}, 0);
  const FrameAssemblerCounts& c = assembler.counts();
  EXPECT_EQ(c.unknown_camera, 1u);
  EXPECT_EQ(c.decode_errors[static_cast<int>(MaskPacketError::kTruncated)], 2u);
  EXPECT_EQ(c.decode_errors[static_cast<int>(MaskPacketError::kBadMagic)], 1u);
  EXPECT_EQ(c.datagrams, 4u);
  EXPECT_FALSE(assembler.NextDeadline().has_value());
}

TEST(FrameAssembler, TooManyPendingTriggersPassTheOldestOn) {
  FrameAssemblerSettings settings = NineCameras();
  settings.max_pending_frames = 2;
  settings.min_cameras = 1;
  FrameAssembler assembler(settings);
  // One camera's mask of triggers 1, 2 and 3, nothing else: the third passes trigger 1 on.
  for (std::uint64_t t = 1; t <= 3; ++t)
    assembler.Push(EncodeMask(HeaderOf(0, t), MaskOf(0, t, 2)).front(), 0);
  EXPECT_EQ(assembler.counts().evicted_frames, 1u);
  EXPECT_EQ(assembler.NextDeadline(), 0);
  const auto frame = assembler.Pop(0);  // before any deadline
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->trigger_index, 1u);
  EXPECT_EQ(frame->complete_masks, 1u);
  ExpectFrame(*frame, 1, 2);
  EXPECT_FALSE(assembler.Pop(0).has_value());
  // Triggers 4 and 5 without popping: 2 is evicted, then dropped for 3 when 5 comes.
  assembler.Push(EncodeMask(HeaderOf(0, 4), MaskOf(0, 4, 2)).front(), 0);
  assembler.Push(EncodeMask(HeaderOf(0, 5), MaskOf(0, 5, 2)).front(), 0);
  EXPECT_EQ(assembler.counts().evicted_frames, 3u);
  EXPECT_EQ(assembler.counts().dropped_frames, 1u);
  const auto next = assembler.Pop(0);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->trigger_index, 3u);
  // The dropped trigger's datagrams are late now.
  assembler.Push(EncodeMask(HeaderOf(1, 2), MaskOf(1, 2, 2)).front(), 0);
  EXPECT_EQ(assembler.counts().late, 1u);
}

TEST(FrameAssembler, AStragglerOlderThanEveryPendingFrameEvictsNothing) {
  FrameAssemblerSettings settings = NineCameras();
  settings.max_pending_frames = 2;
  settings.min_cameras = 1;
  FrameAssembler assembler(settings);
  assembler.Push(EncodeMask(HeaderOf(0, 10), MaskOf(0, 10, 1)).front(), 0);
  ASSERT_TRUE(assembler.Pop(5 * kMs).has_value());  // 10 passed on at its deadline
  assembler.Push(EncodeMask(HeaderOf(0, 12), MaskOf(0, 12, 1)).front(), 6 * kMs);
  assembler.Push(EncodeMask(HeaderOf(0, 13), MaskOf(0, 13, 1)).front(), 6 * kMs);
  // Trigger 11 comes after 12 and 13 took both slots: late, and nothing evicted for it.
  assembler.Push(EncodeMask(HeaderOf(1, 11), MaskOf(1, 11, 1)).front(), 6 * kMs);
  EXPECT_EQ(assembler.counts().late, 1u);
  EXPECT_EQ(assembler.counts().evicted_frames, 0u);
  // One Pop, then a new trigger with both slots pending: the popped frame's slot stays valid,
  // the oldest is evicted and the new one gets a slot.
  const auto twelve = assembler.Pop(7 * kMs);
  ASSERT_TRUE(twelve.has_value());
  EXPECT_EQ(twelve->trigger_index, 12u);
  assembler.Push(EncodeMask(HeaderOf(0, 14), MaskOf(0, 14, 1)).front(), 8 * kMs);
  assembler.Push(EncodeMask(HeaderOf(0, 15), MaskOf(0, 15, 1)).front(), 8 * kMs);
  ExpectFrame(*twelve, 12, 1);
  EXPECT_EQ(assembler.counts().late, 1u);
  EXPECT_EQ(assembler.counts().evicted_frames, 1u);  // 13, for 15
  // A datagram of a trigger older than the evicted 13 would go out of order: late.
  assembler.Push(EncodeMask(HeaderOf(2, 12), MaskOf(2, 12, 1)).front(), 8 * kMs);
  EXPECT_EQ(assembler.counts().late, 2u);
  std::vector<std::uint64_t> order;
  while (const auto f = assembler.Pop(100 * kMs))
    order.push_back(f->trigger_index);
  EXPECT_EQ(order, (std::vector<std::uint64_t>{13, 14, 15}));
}

TEST(FrameAssembler, AFarTriggerIsDroppedUntilTheJumpIsForGood) {
  FrameAssemblerSettings settings = NineCameras();
  settings.resync_after = 5;
  FrameAssembler assembler(settings);
  assembler.Push(EncodeMask(HeaderOf(0, 100'000), {}).front(), 0);
  // One corrupt-looking trigger far ahead: dropped.
  assembler.Push(EncodeMask(HeaderOf(1, 1'000'000'000), {}).front(), 0);
  EXPECT_EQ(assembler.counts().out_of_window, 1u);
  assembler.Push(EncodeMask(HeaderOf(1, 100'000), {}).front(), 0);
  // The trigger source restarted at 0: five datagrams in a row out of the window resync.
  for (int camera = 0; camera < 5; ++camera)
    assembler.Push(EncodeMask(HeaderOf(camera, 1), {}).front(), 0);
  EXPECT_EQ(assembler.counts().out_of_window, 6u);
  EXPECT_EQ(assembler.counts().resyncs, 1u);
  for (int camera = 0; camera < 9; ++camera)
    assembler.Push(EncodeMask(HeaderOf(camera, 1), {}).front(), 0);
  const auto frame = assembler.Pop(0);
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->trigger_index, 1u);
  EXPECT_EQ(frame->complete_masks, 9u);
}

TEST(FrameAssembler, GarbageAmongFramesIsSurvivedAndNothingIsAllocated) {
  FrameAssembler assembler(NineCameras());
  core::Rng rng(3);
  std::vector<std::vector<Datagram>> frames;
  for (std::uint64_t t = 1; t <= 50; ++t)
    frames.push_back(FrameDatagrams(t, 1 + static_cast<int>(t % 30)));
  std::vector<Datagram> garbage;
  for (int i = 0; i < 200; ++i) {
    // Valid datagrams damaged at random bytes, and random bytes.
    Datagram d = frames[static_cast<std::size_t>(i % 50)][static_cast<std::size_t>(i % 9)];
    for (int k = 0; k < 3; ++k)
      d[static_cast<std::size_t>(rng.Uniform() * static_cast<double>(d.size()))] =
          static_cast<std::uint8_t>(rng.Next());
    garbage.push_back(d);
    Datagram random(static_cast<std::size_t>(rng.Uniform(0.0, 200.0)));
    for (std::uint8_t& b : random)
      b = static_cast<std::uint8_t>(rng.Next());
    garbage.push_back(random);
  }
  std::size_t passed = 0;
  std::size_t complete = 0;
  const std::uint64_t before = test::AllocationCount();
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const std::int64_t now = static_cast<std::int64_t>(t) * 5 * kMs;
    for (std::size_t i = 0; i < frames[t].size(); ++i) {
      assembler.Push(frames[t][i], now);
      assembler.Push(garbage[(t * 7 + i) % garbage.size()], now);
    }
    while (const auto frame = assembler.Pop(now + 2 * kMs)) {
      ++passed;
      complete += frame->complete_masks;
    }
  }
  EXPECT_EQ(test::AllocationCount(), before);
  EXPECT_EQ(passed, 50u);
  // Damaged datagrams that still decode can spoil a mask (a changed run or header); most masks
  // come through.
  EXPECT_GT(complete, 50u * 9u * 8u / 10u);
  EXPECT_EQ(
      assembler.counts().datagrams, 2u * [&] {
        std::size_t n = 0;
        for (const auto& f : frames)
          n += f.size();
        return n;
      }());
}

TEST(FrameAssembler, ALoneDatagramOfAFutureTriggerDoesNotEndTheFramesBeforeIt) {
  FrameAssembler assembler(NineCameras());
  // Trigger 1 complete; a lone datagram claims trigger 30 (a damaged index); then 2 .. 29.
  for (const Datagram& d : FrameDatagrams(1))
    assembler.Push(d, 0);
  assembler.Push(EncodeMask(HeaderOf(3, 30), {}).front(), 0);
  ASSERT_TRUE(assembler.Pop(0).has_value());
  // Trigger 30 is due first and has one camera: discarded, 2 .. 29 still welcome.
  EXPECT_FALSE(assembler.Pop(5 * kMs).has_value());
  EXPECT_EQ(assembler.counts().sparse_frames, 1u);
  for (std::uint64_t t = 2; t < 30; ++t) {
    for (const Datagram& d : FrameDatagrams(t, 2))
      assembler.Push(d, static_cast<std::int64_t>(t) * 5 * kMs);
    const auto frame = assembler.Pop(static_cast<std::int64_t>(t) * 5 * kMs);
    ASSERT_TRUE(frame.has_value()) << t;
    EXPECT_EQ(frame->trigger_index, t);
    EXPECT_EQ(frame->complete_masks, 9u);
  }
  EXPECT_EQ(assembler.counts().late, 0u);
}

TEST(FrameAssembler, BadSettingsAreRefused) {
  FrameAssemblerSettings s;
  EXPECT_THROW(FrameAssembler{s}, std::invalid_argument);
  s.camera_ids = {1, 2, 1};
  EXPECT_THROW(FrameAssembler{s}, std::invalid_argument);
  s.camera_ids = {1, 2};
  s.deadline_ns = 0;
  EXPECT_THROW(FrameAssembler{s}, std::invalid_argument);
}

}  // namespace
}  // namespace ace::perception
