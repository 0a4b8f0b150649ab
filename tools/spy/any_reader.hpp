// A reader of any topic, ours or foreign. Where its writers offer type information the topic is created from the
// descriptor Cyclone builds from the writer's TypeObjects (dds_create_topic_descriptor, which asks the writer's
// participant through type lookup for what the domain does not know yet), samples are taken serialized
// (dds_takecdr) and decoded with the complete TypeObjects (xtypes.hpp). Best effort, volatile: it never
// acknowledges, is never sent a retransmit, and the services' start barriers never count it. Where they offer
// none, the topic has a raw type of the writer's type name (raw_type.hpp) and the samples stay undecoded.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dds/all.hpp"
#include "discovery.hpp"
#include "xtypes.hpp"

namespace ev4wd::spy {

/// Why a topic cannot be read, for the user: no writer, no type information, the lookup failed.
class NotReadable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The alive writer of `topic` to take the type from: the first one offering type information and matching
/// `filters`' type pattern, else the first one without (AnyReader then reads raw CDR); nullptr if none. `any` is
/// set when there is a writer at all.
const EndpointInfo* type_source(const Discovery& d, const std::string& topic, const Filters& filters, bool& any);

struct AnyReaderOptions {
  dds_duration_t lookup_timeout_ns = DDS_SECS(10);
  std::int32_t depth = 1000;                  // keep-last per instance
  dds_duration_t deadline_ns = DDS_INFINITY;  // requested deadline (events: the writers' offer)
  std::string partition;                      // the one partition to read ("": the default partition)
  bool raw = false;                           // the raw type even where the writer offers type information
  TypeResolver* resolver = nullptr;           // one shared by several readers (its cache); nullptr: a new one
};

class AnyReader {
 public:
  /// Throws NotReadable with the reason.
  AnyReader(const dds::Participant& participant, const EndpointInfo& writer, const AnyReaderOptions& o);
  ~AnyReader();
  AnyReader(const AnyReader&) = delete;
  AnyReader& operator=(const AnyReader&) = delete;

  struct Received {
    std::vector<std::uint8_t> bytes;  // the serialized sample with its encapsulation header
    dds_sample_info_t info{};
  };
  /// Takes up to `max` samples (valid data only) into `out` (cleared first). Returns their number or < 0.
  dds_return_t take(std::vector<Received>& out, std::size_t max = 256) noexcept;
  /// As take, without a copy per sample: `each(bytes, info)` for every valid sample, the bytes in a buffer of this
  /// reader's that the next sample reuses; `each` returns false to stop (the samples taken after it are dropped).
  dds_return_t take_each(const std::function<bool(std::span<const std::uint8_t>, const dds_sample_info_t&)>& each,
                         std::size_t max = 256) noexcept;

  [[nodiscard]] const std::string& topic() const { return topic_; }
  [[nodiscard]] const std::string& type_name() const { return type_name_; }
  /// The decoded type tree; nullptr when it could not be built (then `type_error()` says why).
  [[nodiscard]] const TypeNode* type() const { return type_error_.empty() ? type_.get() : nullptr; }
  /// The type tree as far as it was resolved (typeof shows it with its unsupported parts); may be nullptr.
  [[nodiscard]] const TypeNode* tree() const { return type_.get(); }
  [[nodiscard]] const std::string& type_error() const { return type_error_; }
  [[nodiscard]] dds_entity_t reader() const { return reader_.handle(); }

 private:
  std::string topic_;
  std::string type_name_;
  dds_topic_descriptor_t* descriptor_ = nullptr;
  dds::Entity topic_entity_;
  dds::Entity reader_;
  std::shared_ptr<const TypeNode> type_;
  std::string type_error_;
  std::vector<std::uint8_t> scratch_;  // take_each's buffer
};

}  // namespace ev4wd::spy
