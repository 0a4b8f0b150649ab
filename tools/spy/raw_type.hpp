// A reader type for topics whose writers offer no type information: Cyclone 0.10 matches such writers by type
// name, and a reader needs a type; this one (a sertype of its own) keeps each sample as the serialized bytes that
// arrived, encapsulation header included, so that `echo` shows them as raw CDR in hex and `hz` / `bw` can count
// them. Keyless (every sample is one instance to the spy); never used to write.
#pragma once

#include <dds/dds.h>

#include <string>

namespace ev4wd::spy {

/// A topic `topic` of type name `type_name` with the raw type, on `participant`; < 0 on failure (a return code).
dds_entity_t create_raw_topic(dds_entity_t participant, const std::string& topic, const std::string& type_name);

}  // namespace ev4wd::spy
