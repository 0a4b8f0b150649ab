// ev4wd-spy ls: every topic of the domain (as its writers and readers announce it) with its type names, writer and
// reader counts, the distinct QoS of each side, whether type information is offered, and how many writer/reader
// pairs do not match for their QoS (`events` says which and why).
#include <fmt/format.h>

#include <set>

#include "cli.hpp"
#include "commands.hpp"

namespace ev4wd::spy {

int run_ls(int argc, char** argv) {
  return run_listing(
      argc, argv, "ev4wd-spy ls: topics with type names, writer and reader counts, QoS", "ev4wd-spy-ls",
      [](Session& session, Discovery& d) {
        const CommonOptions& common = session.options();
        struct Topic {
          std::set<std::string> types;
          int writers = 0;
          int readers = 0;
          std::set<std::string> writer_qos;
          std::set<std::string> reader_qos;
          bool typeinfo = false;
          int incompatible_pairs = 0;
        };
        std::map<std::string, Topic> topics;
        for (const auto& [g, e] : d.endpoints()) {
          if (!e.alive || e.participant_guid == d.self_guid() || !session.filters().match(e.topic, e.type)) {
            continue;
          }
          Topic& t = topics[e.topic];
          t.types.insert(e.type);
          (e.writer ? t.writers : t.readers) += 1;
          (e.writer ? t.writer_qos : t.reader_qos).insert(qos_line(e.qos.get(), e.writer));
          t.typeinfo = t.typeinfo || (e.writer && e.has_typeinfo);
        }
        for (const auto& [gw, w] : d.endpoints()) {
          if (!w.alive || !w.writer || !topics.contains(w.topic)) {
            continue;
          }
          for (const auto& [gr, r] : d.endpoints()) {
            if (r.alive && !r.writer && r.topic == w.topic && r.participant_guid != d.self_guid() &&
                partitions_match(w.qos.get(), r.qos.get()) && !incompatible(w.qos.get(), r.qos.get()).empty()) {
              ++topics[w.topic].incompatible_pairs;
            }
          }
        }
        if (common.json) {
          nlohmann::json list = nlohmann::json::array();
          for (const auto& [name, t] : topics) {
            list.push_back({{"topic", name},
                            {"types", t.types},
                            {"writers", t.writers},
                            {"readers", t.readers},
                            {"writer_qos", t.writer_qos},
                            {"reader_qos", t.reader_qos},
                            {"typeinfo", t.typeinfo},
                            {"incompatible_pairs", t.incompatible_pairs}});
          }
          session.json_line({{"topics", list}, {"domain", common.domain}});
          return 0;
        }
        session.line(fmt::format("{:<32} {:<28} {:>3} {:>3} {:>6}  {}", "topic", "type", "w", "r", "incomp", "qos"));
        for (const auto& [name, t] : topics) {
          std::string types;
          for (const auto& ty : t.types) {
            types += (types.empty() ? "" : ",") + ty;
          }
          std::string qos;
          for (const auto& q : t.writer_qos) {
            qos += (qos.empty() ? "" : "; ") + std::string("W ") + q;
          }
          for (const auto& q : t.reader_qos) {
            qos += (qos.empty() ? "" : "; ") + std::string("R ") + q;
          }
          session.line(fmt::format("{:<32} {:<28} {:>3} {:>3} {:>6}  {}{}", name, types, t.writers, t.readers,
                                   t.incompatible_pairs, qos,
                                   t.typeinfo || t.writers == 0 ? "" : "  (no type information)"));
        }
        return 0;
      });
}

}  // namespace ev4wd::spy
