// A reader type for topics whose writers offer no type information: Cyclone 0.10 matches such writers by type
// name, and a reader needs a type; this one (a sertype of its own) keeps each sample as the serialized bytes that
// arrived, encapsulation header included, so that `echo` shows them as raw CDR in hex and `hz` / `bw` can count
// them. Keyless (every sample is one instance to the spy). `replay` writes through it: the recorded bytes as they
// are (a reader of the real type takes the key from the payload).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <span>
#include <string>

struct ddsi_sertype;
struct ddsi_serdata;

namespace ev4wd::spy {

/// A topic `topic` of type name `type_name` with the raw type, on `participant`; < 0 on failure (a return code).
/// `used`, if given, is set to the sertype the topic has (for raw_sample).
dds_entity_t create_raw_topic(dds_entity_t participant, const std::string& topic, const std::string& type_name,
                              const ddsi_sertype** used = nullptr);

/// A sample of the raw type holding `serialized` (encapsulation header included), for dds_writecdr (which takes
/// the reference); nullptr if out of memory.
ddsi_serdata* raw_sample(const ddsi_sertype* type, std::span<const std::uint8_t> serialized);

}  // namespace ev4wd::spy
