// Which wheels a WheelState writer may speak for: the wheel partitions it writes in (qos.hpp,
// kWheelStatePartitioned). Under DDS Security the permissions bind a writer's partitions to its authenticated
// identity (wheel-fl may write partition "fl" only), so a reader that believes a state for wheel w only from a writer
// in w's partition cannot be fed another wheel's state by a wheel (docs/security.md).
#pragma once

#include <dds/dds.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "dds/entity.hpp"

namespace ev4wd::dds {

class WheelWriters {
 public:
  /// `reader`: a WheelState reader (it must outlive this object).
  explicit WheelWriters(const Entity& reader) noexcept : reader_(reader.handle()) {}

  /// True if the writer of a sample (its publication handle, dds_sample_info_t::publication_handle) writes in the
  /// partition of `wheel`. A new writer's partitions are looked up once (allocates: a new writer is rare) and
  /// cached; a writer no longer matched is unknown and speaks for no wheel. Not thread-safe: one caller at a time.
  [[nodiscard]] bool speaks_for(dds_instance_handle_t publication, std::uint16_t wheel) noexcept;

  /// The wheel mask of a matched writer (bit w: it writes in wheel w's partition); 0 if unknown.
  [[nodiscard]] std::uint32_t wheels_of(dds_instance_handle_t publication) noexcept;

 private:
  static constexpr std::size_t kCapacity = 32;
  dds_entity_t reader_;
  std::array<std::pair<dds_instance_handle_t, std::uint32_t>, kCapacity> cache_{};
  std::size_t count_ = 0;
  std::size_t next_ = 0;  // replaced next when the cache is full (writers come and go with restarts)
};

}  // namespace ev4wd::dds
