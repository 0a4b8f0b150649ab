// ev4wd-spy events: what happens on the domain, one line per event, as it happens:
// - from the built-in topics: participants and writers / readers appearing and leaving; for every writer and
//   reader of the same topic and partition, the QoS policies where the reader requests more than the writer
//   offers ("incompatible_qos": the pair never matches, and neither side's owner may be told why), and type names
//   that differ on one topic;
// - with --subscribe, from the spy's own best-effort readers of the matching topics (their deadline requested
//   as the writer offers it): liveliness lost and regained per writer, deadlines missed, samples lost and
//   rejected, and writers incompatible with the spy's reader.
#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <set>
#include <thread>
#include <utility>

#include "any_reader.hpp"
#include "cli.hpp"
#include "commands.hpp"

namespace ev4wd::spy {

namespace {

nlohmann::json who(const Discovery& d, const EndpointInfo& e) {
  nlohmann::json j{{"guid", e.guid},
                   {"participant", e.participant_guid},
                   {"type", e.type},
                   {"qos", qos_line(e.qos.get(), e.writer)}};
  if (const ParticipantInfo* p = d.participant_of(e)) {
    j["pid"] = p->pid;
    j["process"] = p->process;
    j["host"] = p->host;
    j["vendor"] = p->vendor;
  }
  return j;
}

std::string who_text(const nlohmann::json& j) {
  return fmt::format("{} (pid {} {})", j.value("guid", "?"), j.contains("pid") ? j["pid"].dump() : "?",
                     j.value("process", "?"));
}

/// The writer/reader pairs of `e`'s topic that do not match for their QoS or type names.
/// Each pair is reported once (both of its endpoints may be discovered in the same poll).
void pair_events(const Discovery& d, const EndpointInfo& e, std::set<std::string>& reported,
                 std::vector<nlohmann::json>& out) {
  for (const auto& [g, o] : d.endpoints()) {
    if (!o.alive || o.writer == e.writer || o.topic != e.topic || o.participant_guid == d.self_guid() ||
        e.participant_guid == d.self_guid()) {
      continue;
    }
    const EndpointInfo& w = e.writer ? e : o;
    const EndpointInfo& r = e.writer ? o : e;
    if (!partitions_match(w.qos.get(), r.qos.get()) || !reported.insert(w.guid + "/" + r.guid).second) {
      continue;
    }
    const auto mismatches = incompatible(w.qos.get(), r.qos.get());
    if (!mismatches.empty()) {
      nlohmann::json policies = nlohmann::json::array();
      for (const auto& m : mismatches) {
        policies.push_back({{"policy", m.policy}, {"offered", m.offered}, {"requested", m.requested}});
      }
      out.push_back({{"event", "incompatible_qos"},
                     {"topic", e.topic},
                     {"writer", who(d, w)},
                     {"reader", who(d, r)},
                     {"policies", policies}});
    }
    if (w.type != r.type) {
      out.push_back({{"event", "type_names_differ"}, {"topic", e.topic}, {"writer", who(d, w)}, {"reader", who(d, r)}});
    }
  }
}

std::string text(const nlohmann::json& ev) {
  const std::string name = ev["event"].get<std::string>();
  std::string s = fmt::format("{:9.3f} {:<22}", ev["t_s"].get<double>(), name);
  if (name.starts_with("participant_")) {
    const auto& p = ev["participant"];
    s += fmt::format(" {} pid {} process {} host {} vendor {}{}", p["guid"].get<std::string>(), p["pid"].dump(),
                     p["process"].get<std::string>(), p["host"].get<std::string>(), p["vendor"].get<std::string>(),
                     p.value("self", false) ? " (this spy)" : "");
  } else if (name.starts_with("writer_") || name.starts_with("reader_")) {
    s += fmt::format(" {} [{}] {} {}", ev["topic"].get<std::string>(), ev["endpoint"]["type"].get<std::string>(),
                     who_text(ev["endpoint"]), ev["endpoint"]["qos"].get<std::string>());
  } else if (name == "incompatible_qos") {
    s += fmt::format(" {}: writer {} reader {}:", ev["topic"].get<std::string>(), who_text(ev["writer"]),
                     who_text(ev["reader"]));
    for (const auto& p : ev["policies"]) {
      s += fmt::format(" {} offered {} requested {};", p["policy"].get<std::string>(), p["offered"].get<std::string>(),
                       p["requested"].get<std::string>());
    }
  } else if (name == "type_names_differ") {
    s += fmt::format(" {}: writer {} [{}] reader {} [{}]", ev["topic"].get<std::string>(), who_text(ev["writer"]),
                     ev["writer"]["type"].get<std::string>(), who_text(ev["reader"]),
                     ev["reader"]["type"].get<std::string>());
  } else {
    nlohmann::json rest = ev;
    rest.erase("t_s");
    rest.erase("event");
    s += " " + rest.dump();
  }
  return s;
}

/// The spy's own reader of one topic (--subscribe) and the status counts it last reported.
struct Watch {
  std::unique_ptr<AnyReader> reader;
  std::uint32_t deadline_missed = 0;
  std::uint32_t lost = 0;
  std::uint32_t rejected = 0;
  std::uint32_t incompatible = 0;
  std::uint64_t samples = 0;
};

std::string writer_of(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, publication);
  if (e == nullptr) {
    return "?";
  }
  std::string g = guid_text(e->key);
  dds_builtintopic_free_endpoint(e);
  return g;
}

/// If a status's total count has grown past `seen`: an event `name` on `topic` with the growth as "count" appended to
/// `out` (returned, for the fields of that status) and `seen` brought up to it; otherwise nullptr.
nlohmann::json* counted(const char* name, const std::string& topic, std::uint32_t total, std::uint32_t& seen,
                        std::vector<nlohmann::json>& out) {
  if (total <= seen) {
    return nullptr;
  }
  out.push_back({{"event", name}, {"topic", topic}, {"count", total - seen}});
  seen = total;
  return &out.back();
}

void watch_statuses(const std::string& topic, Watch& w, std::vector<nlohmann::json>& out) {
  const dds_entity_t r = w.reader->reader();
  dds_liveliness_changed_status_t lc{};
  if (dds_get_liveliness_changed_status(r, &lc) == DDS_RETCODE_OK) {
    for (const auto& [event, change] : {std::pair{"liveliness_lost", lc.not_alive_count_change},
                                        std::pair{"liveliness_alive", lc.alive_count_change}}) {
      if (change > 0) {
        out.push_back({{"event", event},
                       {"topic", topic},
                       {"writer", writer_of(r, lc.last_publication_handle)},
                       {"alive_writers", lc.alive_count},
                       {"not_alive_writers", lc.not_alive_count}});
      }
    }
  }
  dds_requested_deadline_missed_status_t dm{};
  if (dds_get_requested_deadline_missed_status(r, &dm) == DDS_RETCODE_OK) {
    if (nlohmann::json* e = counted("deadline_missed", topic, dm.total_count, w.deadline_missed, out)) {
      (*e)["total"] = dm.total_count;
    }
  }
  dds_sample_lost_status_t sl{};
  if (dds_get_sample_lost_status(r, &sl) == DDS_RETCODE_OK) {
    if (nlohmann::json* e = counted("sample_lost", topic, sl.total_count, w.lost, out)) {
      (*e)["total"] = sl.total_count;
    }
  }
  dds_sample_rejected_status_t sr{};
  if (dds_get_sample_rejected_status(r, &sr) == DDS_RETCODE_OK) {
    if (nlohmann::json* e = counted("sample_rejected", topic, sr.total_count, w.rejected, out)) {
      (*e)["total"] = sr.total_count;
      (*e)["last_reason"] = static_cast<int>(sr.last_reason);
    }
  }
  dds_requested_incompatible_qos_status_t iq{};
  if (dds_get_requested_incompatible_qos_status(r, &iq) == DDS_RETCODE_OK) {
    if (nlohmann::json* e = counted("incompatible_with_spy", topic, iq.total_count, w.incompatible, out)) {
      (*e)["last_policy_id"] = iq.last_policy_id;
    }
  }
  std::vector<AnyReader::Received> drained;
  if (w.reader->take(drained) > 0) {
    if (w.samples == 0) {
      out.push_back({{"event", "first_sample"}, {"topic", topic}});  // data flows to the spy
    }
    w.samples += drained.size();
  }
}

}  // namespace

int run_events(int argc, char** argv) {
  Command app{
      "ev4wd-spy events: participants and endpoints appearing and leaving, incompatible QoS, and (with "
      "--subscribe) liveliness, deadlines missed, samples lost and rejected"};
  double duration_s = 0.0;
  bool subscribe = false;
  double lookup_s = 10.0;
  add_duration(app, duration_s);
  app.add_flag("--subscribe", subscribe,
               "also read the matching topics (best effort, one sample kept) for liveliness, deadline, lost and "
               "rejected samples: one more copy of each sample is sent to the spy");
  add_lookup_timeout(app, lookup_s, "seconds to wait for a type lookup (--subscribe)");
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, "ev4wd-spy-events", [&](Session& session) {
    Discovery d(session.participant());
    std::map<std::string, Watch> watches;
    std::set<std::string> reported_pairs;
    std::map<std::string, std::string> unwatchable;  // topic -> why (said once)
    const auto end = deadline(duration_s);
    const double t0 = elapsed_s();
    auto emit = [&](nlohmann::json ev) {
      ev["t_s"] = elapsed_s() - t0;
      if (app.common.json) {
        session.json_line(ev);
      } else {
        session.line(text(ev));
      }
    };
    std::vector<DiscoveryEvent> changes;
    while (!dds::ShutdownSignal::requested() && std::chrono::steady_clock::now() < end) {
      changes.clear();
      d.poll(changes);
      std::vector<nlohmann::json> out;
      for (const auto& c : changes) {
        if (c.event.starts_with("participant_")) {
          out.push_back({{"event", c.event}, {"participant", c.detail}});
          continue;
        }
        const auto it = d.endpoints().find(c.detail["guid"].get<std::string>());
        if (it == d.endpoints().end() || !session.filters().match(it->second.topic, it->second.type)) {
          continue;
        }
        out.push_back({{"event", c.event}, {"topic", it->second.topic}, {"endpoint", who(d, it->second)}});
        if (c.event.ends_with("_appeared")) {
          pair_events(d, it->second, reported_pairs, out);
          const EndpointInfo& e = it->second;
          if (subscribe && e.writer && e.participant_guid != d.self_guid() && !watches.contains(e.topic)) {
            AnyReaderOptions o;
            o.lookup_timeout_ns = static_cast<dds_duration_t>(lookup_s * 1e9);
            o.depth = 1;
            dds_duration_t offered = DDS_INFINITY;
            dds_qget_deadline(e.qos.get(), &offered);
            o.deadline_ns = offered;
            try {
              watches[e.topic].reader = std::make_unique<AnyReader>(session.participant(), e, o);
              out.push_back({{"event", "watching"}, {"topic", e.topic}, {"deadline", duration_text(offered)}});
            } catch (const std::exception& ex) {
              watches.erase(e.topic);
              if (!unwatchable.contains(e.topic)) {
                unwatchable[e.topic] = ex.what();
                out.push_back({{"event", "not_watched"}, {"topic", e.topic}, {"why", ex.what()}});
              }
            }
          }
        }
      }
      for (auto& [topic, w] : watches) {
        watch_statuses(topic, w, out);
      }
      for (auto& ev : out) {
        emit(std::move(ev));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return 0;
  });
}

}  // namespace ev4wd::spy
