// Helpers shared by the MCAP log writers of this module: typed channels with their `omgidl`
// schemas, log times, and the conversion of Eigen vectors to IDL arrays.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "ace/io/mcap_writer.hpp"
#include "ace/msgs/schema.hpp"

namespace ace::app {

inline std::array<double, 3> ToArray(const Eigen::Vector3d& x) {
  return {x.x(), x.y(), x.z()};
}

inline Eigen::Vector3d FromArray(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// A channel on `topic` carrying `cdr` messages of the generated `type`, with its IDL schema.
inline std::uint16_t AddTypedChannel(io::McapWriter& writer, std::string_view type,
                                     std::string_view topic) {
  const std::string_view idl = msgs::IdlSchemaText(type).value();
  const std::uint16_t schema = writer.AddSchema(
      type, "omgidl", std::as_bytes(std::span<const char>(idl.data(), idl.size())));
  return writer.AddChannel(schema, topic, "cdr");
}

// MCAP times are unsigned: times before the clock's origin are logged at 0.
inline std::uint64_t LogTime(std::int64_t stamp_ns) {
  return stamp_ns < 0 ? 0 : static_cast<std::uint64_t>(stamp_ns);
}

}  // namespace ace::app
