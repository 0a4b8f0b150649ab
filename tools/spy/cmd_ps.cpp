// ev4wd-spy ps: every participant of the domain (ours, foreign ones, the spy itself) with host, PID and process
// name (Cyclone's participant properties), vendor (GUID prefix), and its writers and readers with their QoS.
// With --topic / --type only participants with a matching endpoint, and only those endpoints.
#include <fmt/format.h>

#include "cli.hpp"
#include "commands.hpp"

namespace ev4wd::spy {

int run_ps(int argc, char** argv) {
  return run_listing(
      argc, argv, "ev4wd-spy ps: participants with host, PID, process, vendor, their writers and readers",
      "ev4wd-spy-ps", [](Session& session, Discovery& d) {
        const CommonOptions& common = session.options();
        const bool filtered = !common.topic.empty() || !common.type.empty();
        nlohmann::json list = nlohmann::json::array();
        for (const auto& [guid, p] : d.participants()) {
          if (!p.alive) {
            continue;
          }
          nlohmann::json j = p.json();
          j["writers"] = nlohmann::json::array();
          j["readers"] = nlohmann::json::array();
          for (const auto& [eg, e] : d.endpoints()) {
            if (e.alive && e.participant_guid == guid && session.filters().match(e.topic, e.type)) {
              nlohmann::json ej = e.json();
              ej["qos_line"] = qos_line(e.qos.get(), e.writer);
              j[e.writer ? "writers" : "readers"].push_back(ej);
            }
          }
          if (filtered && j["writers"].empty() && j["readers"].empty()) {
            continue;
          }
          list.push_back(j);
        }
        if (common.json) {
          session.json_line({{"participants", list}, {"domain", common.domain}, {"self", d.self_guid()}});
          return 0;
        }
        session.line(fmt::format("{:<36} {:>8} {:<16} {:<20} {:<20} {:>3} {:>3}  {}", "participant", "pid", "host",
                                 "process", "vendor", "w", "r", "name"));
        for (const auto& j : list) {
          session.line(fmt::format(
              "{:<36} {:>8} {:<16} {:<20} {:<20} {:>3} {:>3}  {}{}", j["guid"].get<std::string>(),
              j["pid"].get<std::int64_t>() < 0 ? std::string("-") : std::to_string(j["pid"].get<std::int64_t>()),
              j["host"].get<std::string>(), j["process"].get<std::string>(), j["vendor"].get<std::string>(),
              j["writers"].size(), j["readers"].size(), j["name"].get<std::string>(),
              j["self"].get<bool>() ? " (this spy)" : ""));
          for (const char* kind : {"writers", "readers"}) {
            for (const auto& e : j[kind]) {
              session.line(fmt::format("    {} {:<32} {:<32} {}{}", kind[0] == 'w' ? "W" : "R",
                                       e["topic"].get<std::string>(), e["type"].get<std::string>(),
                                       e["qos_line"].get<std::string>(),
                                       e["typeinfo"].get<bool>() ? "" : " (no type information)"));
            }
          }
        }
        return 0;
      });
}

}  // namespace ev4wd::spy
