#include "discovery.hpp"

#include <fmt/format.h>

#include <array>
#include <chrono>
#include <string_view>
#include <thread>

namespace ev4wd::spy {

std::string guid_text(const dds_guid_t& g) {
  std::string s;
  for (std::size_t i = 0; i < 16; ++i) {
    s += fmt::format("{}{:02x}", i > 0 && i % 4 == 0 ? "." : "", g.v[i]);
  }
  return s;
}

std::string vendor_name(const dds_guid_t& g) {
  const unsigned id = (unsigned{g.v[0]} << 8U) | g.v[1];
  switch (id) {
    case 0x0101:
      return "RTI Connext DDS";
    case 0x0102:
      return "ADLINK OpenSplice";
    case 0x0103:
      return "OCI OpenDDS";
    case 0x0104:
      return "Milsoft";
    case 0x0105:
      return "Kongsberg InterCOM";
    case 0x0106:
      return "TwinOaks CoreDX";
    case 0x0107:
      return "Lakota";
    case 0x0108:
      return "ICOUP";
    case 0x0109:
      return "ETRI";
    case 0x010a:
      return "RTI Connext Micro";
    case 0x010b:
      return "ADLINK Java";
    case 0x010c:
      return "ADLINK Gateway";
    case 0x010d:
      return "ADLINK Lite";
    case 0x010e:
      return "Technicolor";
    case 0x010f:
      return "eProsima Fast DDS";
    case 0x0110:
      return "Eclipse Cyclone DDS";
    case 0x0120:
      return "ADLINK Cloud";
    default:
      return fmt::format("unknown 0x{:04x}", id);
  }
}

nlohmann::json ParticipantInfo::json() const {
  return {{"guid", guid}, {"vendor", vendor}, {"name", name},
          {"host", host}, {"pid", pid},       {"process", process},
          {"self", self}, {"alive", alive},   {"properties", properties}};
}

nlohmann::json EndpointInfo::json() const {
  return {{"guid", guid},
          {"participant", participant_guid},
          {"kind", writer ? "writer" : "reader"},
          {"topic", topic},
          {"type", type},
          {"typeinfo", has_typeinfo},
          {"alive", alive},
          {"qos", qos_json(qos.get(), writer)}};
}

const dds_typeinfo_t* EndpointInfo::typeinfo() const {
  dds_builtintopic_endpoint_t e{};
  e.qos = const_cast<dds_qos_t*>(qos.get());  // only read
  const dds_typeinfo_t* ti = nullptr;
  return dds_builtintopic_get_endpoint_type_info(&e, &ti) == DDS_RETCODE_OK ? ti : nullptr;
}

Filters::Filters(std::string topic, std::string type)
    : topic_pattern(std::move(topic)),
      type_pattern(std::move(type)),
      topic_(topic_pattern.empty() ? ".*" : topic_pattern),
      type_(type_pattern.empty() ? ".*" : type_pattern) {}

bool Filters::match(const std::string& topic, const std::string& type) const {
  return (topic_pattern.empty() || std::regex_match(topic, topic_)) &&
         (type_pattern.empty() || std::regex_match(type, type_));
}

Discovery::Discovery(const dds::Participant& participant) {
  dds_guid_t g{};
  dds::check(dds_get_guid(participant.handle(), &g), "dds_get_guid");
  self_ = guid_text(g);
  participant_reader_ = dds::Entity(
      dds::check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                 "dds_create_reader(DCPSParticipant)"));
  publication_reader_ = dds::Entity(
      dds::check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                 "dds_create_reader(DCPSPublication)"));
  subscription_reader_ = dds::Entity(
      dds::check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
                 "dds_create_reader(DCPSSubscription)"));
}

namespace {

constexpr std::size_t kBatch = 32;

/// Takes all that a built-in reader holds, kBatch samples at a time, and hands each (its info and the sample as a
/// `Sample`) to `each`.
template <typename Sample, typename F>
void take_all(const dds::Entity& reader, F&& each) {
  std::array<void*, kBatch> buf{};
  std::array<dds_sample_info_t, kBatch> info{};
  for (;;) {
    buf.fill(nullptr);
    const dds_return_t n = dds_take(reader.handle(), buf.data(), info.data(), kBatch, kBatch);
    if (n <= 0) {
      return;
    }
    for (dds_return_t i = 0; i < n; ++i) {
      each(info[static_cast<std::size_t>(i)], static_cast<const Sample*>(buf[static_cast<std::size_t>(i)]));
    }
    dds_return_loan(reader.handle(), buf.data(), n);
    if (static_cast<std::size_t>(n) < kBatch) {
      return;
    }
  }
}

/// The entry of a not-alive instance (by the GUID its handle was seen with), marked not alive; nullptr if it is
/// unknown or was already not alive.
template <typename Info>
Info* mark_left(const std::map<dds_instance_handle_t, std::string>& by_handle, std::map<std::string, Info>& entries,
                dds_instance_handle_t handle) {
  const auto h = by_handle.find(handle);
  if (h == by_handle.end()) {
    return nullptr;
  }
  auto it = entries.find(h->second);
  if (it == entries.end() || !it->second.alive) {
    return nullptr;
  }
  it->second.alive = false;
  return &it->second;
}

}  // namespace

void Discovery::take_participants(std::vector<DiscoveryEvent>& events) {
  take_all<dds_builtintopic_participant_t>(
      participant_reader_, [&](const dds_sample_info_t& si, const dds_builtintopic_participant_t* s) {
        if (si.valid_data && si.instance_state == DDS_IST_ALIVE) {
          ParticipantInfo p;
          p.guid = guid_text(s->key);
          p.vendor = vendor_name(s->key);
          p.self = p.guid == self_;
          p.handle = si.instance_handle;
          char* name = nullptr;
          if (s->qos != nullptr && dds_qget_entity_name(s->qos, &name) && name != nullptr) {
            p.name = name;
            dds_free(name);
          }
          uint32_t np = 0;
          char** names = nullptr;
          if (s->qos != nullptr && dds_qget_propnames(s->qos, &np, &names) && names != nullptr) {
            for (uint32_t k = 0; k < np; ++k) {
              char* value = nullptr;
              if (dds_qget_prop(s->qos, names[k], &value) && value != nullptr) {
                p.properties[names[k]] = value;
                dds_free(value);
              }
              dds_free(names[k]);
            }
            dds_free(names);
          }
          auto prop = [&](const char* k) {
            const auto it = p.properties.find(k);
            return it == p.properties.end() ? std::string() : it->second;
          };
          p.host = prop("__Hostname");
          p.process = prop("__ProcessName");
          if (const std::string pid = prop("__Pid"); !pid.empty()) {
            try {
              p.pid = std::stoll(pid);
            } catch (const std::exception&) {
              p.pid = -1;
            }
          }
          const bool known = participants_.contains(p.guid) && participants_[p.guid].alive;
          by_handle_[si.instance_handle] = p.guid;
          if (!known) {
            events.push_back({"participant_appeared", p.json()});
          }
          participants_[p.guid] = std::move(p);
        } else if (si.instance_state != DDS_IST_ALIVE) {
          if (const ParticipantInfo* left = mark_left(by_handle_, participants_, si.instance_handle)) {
            nlohmann::json d = left->json();
            d["reason"] =
                si.instance_state == DDS_IST_NOT_ALIVE_DISPOSED ? "disposed (left)" : "lease expired or unregistered";
            events.push_back({"participant_left", d});
          }
        }
      });
}

void Discovery::take_endpoints(dds::Entity& reader, bool writers, std::vector<DiscoveryEvent>& events) {
  const char* kind = writers ? "writer" : "reader";
  take_all<dds_builtintopic_endpoint_t>(reader, [&](const dds_sample_info_t& si, const dds_builtintopic_endpoint_t* s) {
    if (si.valid_data && si.instance_state == DDS_IST_ALIVE && s->topic_name != nullptr &&
        std::string_view(s->topic_name).starts_with("DCPS") && s->qos != nullptr) {
      // Cyclone's local readers of the built-in topics (this spy's own, in "__BUILT-IN PARTITION__"): never
      // on the wire, not shown.
      uint32_t np = 0;
      char** ps = nullptr;
      bool builtin = false;
      if (dds_qget_partition(s->qos, &np, &ps) && ps != nullptr) {
        for (uint32_t k = 0; k < np; ++k) {
          builtin = builtin || std::string_view(ps[k]) == "__BUILT-IN PARTITION__";
          dds_free(ps[k]);
        }
        dds_free(ps);
      }
      if (builtin) {
        return;
      }
    }
    if (si.valid_data && si.instance_state == DDS_IST_ALIVE) {
      EndpointInfo e;
      e.guid = guid_text(s->key);
      e.participant_guid = guid_text(s->participant_key);
      e.writer = writers;
      e.topic = s->topic_name != nullptr ? s->topic_name : "";
      e.type = s->type_name != nullptr ? s->type_name : "";
      e.qos = QosCopy(s->qos);
      e.has_typeinfo = e.typeinfo() != nullptr;
      e.handle = si.instance_handle;
      const bool known = endpoints_.contains(e.guid) && endpoints_[e.guid].alive;
      by_handle_[si.instance_handle] = e.guid;
      if (!known) {
        events.push_back({std::string(kind) + "_appeared", e.json()});
      }
      endpoints_[e.guid] = std::move(e);
    } else if (si.instance_state != DDS_IST_ALIVE) {
      if (const EndpointInfo* left = mark_left(by_handle_, endpoints_, si.instance_handle)) {
        events.push_back({std::string(kind) + "_left", left->json()});
      }
    }
  });
}

void Discovery::poll(std::vector<DiscoveryEvent>& events) {
  try {
    take_participants(events);
    take_endpoints(publication_reader_, true, events);
    take_endpoints(subscription_reader_, false, events);
  } catch (const std::exception&) {
    // A sample that cannot be stored (allocation): dropped, the next poll goes on.
  }
}

void Discovery::settle(double seconds) {
  std::vector<DiscoveryEvent> ignored;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end && !dds::ShutdownSignal::requested()) {
    poll(ignored);
    ignored.clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  poll(ignored);
}

const ParticipantInfo* Discovery::participant_of(const EndpointInfo& e) const {
  const auto it = participants_.find(e.participant_guid);
  return it == participants_.end() ? nullptr : &it->second;
}

}  // namespace ev4wd::spy
