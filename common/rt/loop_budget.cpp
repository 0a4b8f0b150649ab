#include "rt/loop_budget.hpp"

#include <map>
#include <string>

#include "rt/latency_histogram.hpp"

namespace ev4wd::rt {

nlohmann::json merge_realtime_reports(const std::vector<nlohmann::json>& reports) {
  nlohmann::json out;
  out["scheduling"] = nlohmann::json::object();
  out["resources"] = nlohmann::json::object();
  out["own_stalls"] = nlohmann::json::object();
  std::map<std::string, LatencyHistogram> hops;
  std::map<std::string, LatencyHistogram> wake_late;
  nlohmann::json counts = nlohmann::json::object();
  nlohmann::json services = nlohmann::json::array();
  for (const nlohmann::json& r : reports) {
    const std::string service = r.at("service").get<std::string>();
    services.push_back(service);
    out["scheduling"][service] = r.at("scheduling");
    out["resources"][service] = r.at("resources");
    if (r.contains("own_stalls")) {
      out["own_stalls"][service] = r.at("own_stalls");
    }
    for (const auto& [name, h] : r.at("loop_budget").items()) {
      if (name == "wake_late") {
        wake_late[service].merge(histogram_from_json(h));
      } else {
        hops[name].merge(histogram_from_json(h));
      }
    }
    const nlohmann::json report_counts = r.value("counts", nlohmann::json::object());
    for (const auto& [name, n] : report_counts.items()) {
      const std::uint64_t before = counts.contains(name) ? counts[name].get<std::uint64_t>() : 0U;
      counts[name] = before + n.get<std::uint64_t>();
    }
  }
  nlohmann::json b;
  b["hops"] = nlohmann::json::object();
  b["order"] = nlohmann::json::array();
  for (const HopInfo& hop : kLoopHops) {
    const auto it = hops.find(std::string(hop.name));
    if (it == hops.end()) {
      continue;
    }
    nlohmann::json j = to_json(it->second, /*buckets=*/false);
    j["measured_by"] = hop.measured_by;
    j["from_to"] = hop.from_to;
    b["hops"][std::string(hop.name)] = j;
    b["order"].push_back(hop.name);
    hops.erase(it);
  }
  if (const auto it = hops.find("allocator_wait"); it != hops.end()) {
    b["allocator_wait"] = to_json(it->second, false);
    hops.erase(it);
  }
  for (const auto& [name, h] : hops) {  // a hop this launcher does not know (a newer service): kept, unordered
    b["hops"][name] = to_json(h, false);
  }
  b["wake_late"] = nlohmann::json::object();
  for (const auto& [service, h] : wake_late) {
    b["wake_late"][service] = to_json(h, false);
  }
  b["counts"] = counts;
  b["services"] = services;
  out["loop_budget"] = b;
  return out;
}

}  // namespace ev4wd::rt
