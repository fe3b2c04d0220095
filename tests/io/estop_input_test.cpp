// The emergency-stop input fails safe: only a fresh, well-formed permit frame permits motion.
#include "ace/io/estop_input.hpp"

#include <gtest/gtest.h>

#include "ace/io/cia402_master.hpp"

namespace ace::io {
namespace {

constexpr std::int64_t kMs = 1'000'000;

CanFrame Permit(std::uint8_t value, std::int64_t stamp_ns, std::uint8_t len = 1) {
  CanFrame f;
  f.id = 0x010;
  f.len = len;
  f.data[0] = value;
  f.timestamp_ns = stamp_ns;
  return f;
}

TEST(EstopInput, OnlyAFreshWellFormedPermitPermitsMotion) {
  EstopInput input(0x010, 50 * kMs);
  EXPECT_FALSE(input.Permitted(0)) << "nothing heard yet";
  EXPECT_TRUE(input.Wants(Permit(1, 0)));
  CanFrame other = Permit(1, 0);
  other.id = 0x011;
  EXPECT_FALSE(input.Wants(other));
  other.id = 0x010;
  other.extended = true;
  EXPECT_FALSE(input.Wants(other));

  input.OnFrame(Permit(kEstopRunPermitted, 100 * kMs));
  EXPECT_TRUE(input.Permitted(150 * kMs));   // exactly the timeout old
  EXPECT_FALSE(input.Permitted(151 * kMs));  // silence: a stop
  input.OnFrame(Permit(0x00, 160 * kMs));
  EXPECT_FALSE(input.Permitted(160 * kMs));
  EXPECT_EQ(input.stop_frames(), 1u);
  input.OnFrame(Permit(kEstopRunPermitted, 170 * kMs, 0));  // no data byte: malformed, a stop
  EXPECT_FALSE(input.Permitted(170 * kMs));
  EXPECT_EQ(input.malformed(), 1u);
  input.OnFrame(Permit(kEstopRunPermitted, 180 * kMs));
  EXPECT_TRUE(input.Permitted(180 * kMs));
}

TEST(Cia402UsesIdentifier, TheMastersAndItsDrivesIdentifiersOnly) {
  Cia402MasterOptions o;
  o.drives.push_back({"joint", 3, 1e5, false});
  o.master_node = 127;
  for (const std::uint32_t id :
       {0x000u, 0x080u, 0x083u, 0x183u, 0x283u, 0x203u, 0x303u, 0x583u, 0x603u, 0x703u, 0x77Fu}) {
    EXPECT_TRUE(Cia402UsesIdentifier(o, id)) << std::hex << id;
  }
  for (const std::uint32_t id : {0x010u, 0x084u, 0x383u, 0x704u, 0x7E5u}) {
    EXPECT_FALSE(Cia402UsesIdentifier(o, id)) << std::hex << id;
  }
}

}  // namespace
}  // namespace ace::io
