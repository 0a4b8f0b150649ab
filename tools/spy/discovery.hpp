// What the domain holds, from Cyclone's built-in topics (DCPSParticipant, DCPSPublication, DCPSSubscription):
// every participant (ours, foreign ones, the spy itself) with the host, PID and process name Cyclone announces
// in its participant properties and the vendor of its GUID prefix, and every writer and reader with its topic,
// type, QoS and whether it offers type information. Built-in readers are local: they add nothing on the wire.
#pragma once

#include <dds/dds.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "dds/all.hpp"
#include "qos_view.hpp"

namespace ev4wd::spy {

/// "0110a1b2.c3d4e5f6.01020304.000001c1" (prefix in three words, entity id).
std::string guid_text(const dds_guid_t& g);
/// The vendor named by the first two bytes of a GUID prefix (DDSI-RTPS 2.x, 8.2.4.2 and 8.3.3.1.3: the vendor
/// id; Cyclone, Fast DDS and OpenDDS put theirs there), e.g. "Eclipse Cyclone DDS"; "unknown 0xNNNN" otherwise.
std::string vendor_name(const dds_guid_t& g);

struct ParticipantInfo {
  std::string guid;
  std::string vendor;
  std::string name;                               // ENTITY_NAME, if set
  std::string host;                               // Cyclone's "__Hostname" property
  std::string process;                            // "__ProcessName"
  std::int64_t pid = -1;                          // "__Pid"; -1: not announced (not Cyclone)
  std::map<std::string, std::string> properties;  // every property announced
  bool self = false;
  bool alive = true;
  dds_instance_handle_t handle = 0;
  [[nodiscard]] nlohmann::json json() const;
};

struct EndpointInfo {
  std::string guid;
  std::string participant_guid;
  bool writer = false;
  std::string topic;
  std::string type;
  QosCopy qos;
  bool has_typeinfo = false;
  bool alive = true;
  dds_instance_handle_t handle = 0;
  [[nodiscard]] nlohmann::json json() const;
  /// The endpoint's TypeInformation (discovery data), nullptr if it offers none.
  [[nodiscard]] const dds_typeinfo_t* typeinfo() const;
};

struct DiscoveryEvent {
  std::string event;  // participant_appeared, participant_left, writer_appeared, writer_left, reader_appeared, ...
  nlohmann::json detail;
};

/// Topic and type name filters (`--topic`, `--type`: ECMAScript regular expressions matched against the whole
/// name; empty: everything).
struct Filters {
  std::string topic_pattern;
  std::string type_pattern;
  Filters() = default;
  Filters(std::string topic, std::string type);
  [[nodiscard]] bool match(const std::string& topic, const std::string& type) const;

 private:
  std::regex topic_;
  std::regex type_;
};

class Discovery {
 public:
  /// Throws dds::DdsError when a built-in reader cannot be created.
  explicit Discovery(const dds::Participant& participant);

  /// Takes what the built-in readers hold; appends what changed to `events`. Never throws on a sample.
  void poll(std::vector<DiscoveryEvent>& events);
  /// Polls for `seconds` (discovery of a domain takes a moment: SPDP every few seconds, SEDP at once after it).
  void settle(double seconds);

  [[nodiscard]] const std::map<std::string, ParticipantInfo>& participants() const { return participants_; }
  [[nodiscard]] const std::map<std::string, EndpointInfo>& endpoints() const { return endpoints_; }
  [[nodiscard]] const std::string& self_guid() const { return self_; }
  /// The participant of an endpoint (nullptr if not, or no longer, known).
  [[nodiscard]] const ParticipantInfo* participant_of(const EndpointInfo& e) const;

 private:
  void take_participants(std::vector<DiscoveryEvent>& events);
  void take_endpoints(dds::Entity& reader, bool writers, std::vector<DiscoveryEvent>& events);

  std::string self_;
  dds::Entity participant_reader_;
  dds::Entity publication_reader_;
  dds::Entity subscription_reader_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, EndpointInfo> endpoints_;
  std::map<dds_instance_handle_t, std::string> by_handle_;  // instance handle -> GUID (for not-alive samples)
};

}  // namespace ev4wd::spy
