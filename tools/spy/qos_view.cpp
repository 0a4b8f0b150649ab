#include "qos_view.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace ev4wd::spy {

namespace {

struct Policies {
  dds_reliability_kind_t reliability = DDS_RELIABILITY_BEST_EFFORT;
  dds_durability_kind_t durability = DDS_DURABILITY_VOLATILE;
  dds_history_kind_t history = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  dds_duration_t deadline = DDS_INFINITY;
  dds_duration_t latency = 0;
  dds_liveliness_kind_t liveliness = DDS_LIVELINESS_AUTOMATIC;
  dds_duration_t lease = DDS_INFINITY;
  dds_ownership_kind_t ownership = DDS_OWNERSHIP_SHARED;
  dds_destination_order_kind_t order = DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP;
  dds_presentation_access_scope_kind_t scope = DDS_PRESENTATION_INSTANCE;
  bool coherent = false;
  bool ordered = false;
  std::vector<std::string> partitions;
};

Policies read(const dds_qos_t* q, bool writer) {
  Policies p;
  if (writer) {
    p.reliability = DDS_RELIABILITY_RELIABLE;
  }
  if (q == nullptr) {
    return p;
  }
  dds_duration_t blocking = 0;
  dds_qget_reliability(q, &p.reliability, &blocking);
  dds_qget_durability(q, &p.durability);
  dds_qget_history(q, &p.history, &p.depth);
  dds_qget_deadline(q, &p.deadline);
  dds_qget_latency_budget(q, &p.latency);
  dds_qget_liveliness(q, &p.liveliness, &p.lease);
  dds_qget_ownership(q, &p.ownership);
  dds_qget_destination_order(q, &p.order);
  dds_qget_presentation(q, &p.scope, &p.coherent, &p.ordered);
  uint32_t n = 0;
  char** ps = nullptr;
  if (dds_qget_partition(q, &n, &ps) && ps != nullptr) {
    for (uint32_t i = 0; i < n; ++i) {
      p.partitions.emplace_back(ps[i]);
      dds_free(ps[i]);
    }
    dds_free(ps);
  }
  return p;
}

const char* reliability_text(dds_reliability_kind_t k) {
  return k == DDS_RELIABILITY_RELIABLE ? "reliable" : "best-effort";
}
const char* durability_text(dds_durability_kind_t k) {
  switch (k) {
    case DDS_DURABILITY_VOLATILE:
      return "volatile";
    case DDS_DURABILITY_TRANSIENT_LOCAL:
      return "transient-local";
    case DDS_DURABILITY_TRANSIENT:
      return "transient";
    case DDS_DURABILITY_PERSISTENT:
      return "persistent";
  }
  return "?";
}
const char* liveliness_text(dds_liveliness_kind_t k) {
  switch (k) {
    case DDS_LIVELINESS_AUTOMATIC:
      return "automatic";
    case DDS_LIVELINESS_MANUAL_BY_PARTICIPANT:
      return "manual-by-participant";
    case DDS_LIVELINESS_MANUAL_BY_TOPIC:
      return "manual-by-topic";
  }
  return "?";
}
const char* scope_text(dds_presentation_access_scope_kind_t k) {
  switch (k) {
    case DDS_PRESENTATION_INSTANCE:
      return "instance";
    case DDS_PRESENTATION_TOPIC:
      return "topic";
    case DDS_PRESENTATION_GROUP:
      return "group";
  }
  return "?";
}
std::string history_text(const Policies& p) {
  return p.history == DDS_HISTORY_KEEP_ALL ? "keep-all" : fmt::format("keep-last {}", p.depth);
}

}  // namespace

std::string duration_text(dds_duration_t d) {
  if (d == DDS_INFINITY) {
    return "inf";
  }
  if (d % DDS_NSECS_IN_SEC == 0) {
    return fmt::format("{}s", d / DDS_NSECS_IN_SEC);
  }
  if (d % DDS_NSECS_IN_MSEC == 0) {
    return fmt::format("{}ms", d / DDS_NSECS_IN_MSEC);
  }
  if (d % DDS_NSECS_IN_USEC == 0) {
    return fmt::format("{}us", d / DDS_NSECS_IN_USEC);
  }
  return fmt::format("{}ns", d);
}

nlohmann::json qos_json(const dds_qos_t* q, bool writer) {
  const Policies p = read(q, writer);
  nlohmann::json j{{"reliability", reliability_text(p.reliability)},
                   {"durability", durability_text(p.durability)},
                   {"history", history_text(p)},
                   {"deadline", duration_text(p.deadline)},
                   {"latency_budget", duration_text(p.latency)},
                   {"liveliness", liveliness_text(p.liveliness)},
                   {"lease", duration_text(p.lease)},
                   {"ownership", p.ownership == DDS_OWNERSHIP_EXCLUSIVE ? "exclusive" : "shared"},
                   {"destination_order", p.order == DDS_DESTINATIONORDER_BY_SOURCE_TIMESTAMP ? "source" : "reception"},
                   {"presentation", scope_text(p.scope)},
                   {"partitions", p.partitions}};
  void* ud = nullptr;
  size_t sz = 0;
  if (q != nullptr && dds_qget_userdata(q, &ud, &sz) && ud != nullptr) {
    j["user_data"] = std::string(static_cast<const char*>(ud), strnlen(static_cast<const char*>(ud), sz));
    dds_free(ud);
  }
  return j;
}

std::string qos_line(const dds_qos_t* q, bool writer) {
  const Policies p = read(q, writer);
  std::string s =
      fmt::format("{} {} {}", reliability_text(p.reliability), durability_text(p.durability), history_text(p));
  if (p.deadline != DDS_INFINITY) {
    s += " deadline " + duration_text(p.deadline);
  }
  if (p.liveliness != DDS_LIVELINESS_AUTOMATIC) {
    s += std::string(" ") + liveliness_text(p.liveliness);
  }
  if (p.lease != DDS_INFINITY) {
    s += " lease " + duration_text(p.lease);
  }
  if (p.ownership == DDS_OWNERSHIP_EXCLUSIVE) {
    s += " exclusive";
  }
  if (!p.partitions.empty()) {
    s += " partitions";
    for (const auto& n : p.partitions) {
      s += " " + n;
    }
  }
  return s;
}

std::vector<QosMismatch> incompatible(const dds_qos_t* writer, const dds_qos_t* reader) {
  const Policies w = read(writer, true);
  const Policies r = read(reader, false);
  std::vector<QosMismatch> out;
  // Each: the offered value must be at least the requested one (DDS 1.4, 2.2.3, the "RxO" column).
  if (w.reliability < r.reliability) {
    out.push_back({"RELIABILITY", reliability_text(w.reliability), reliability_text(r.reliability)});
  }
  if (w.durability < r.durability) {
    out.push_back({"DURABILITY", durability_text(w.durability), durability_text(r.durability)});
  }
  if (w.deadline > r.deadline) {
    out.push_back({"DEADLINE", duration_text(w.deadline), duration_text(r.deadline)});
  }
  if (w.latency > r.latency) {
    out.push_back({"LATENCY_BUDGET", duration_text(w.latency), duration_text(r.latency)});
  }
  if (w.liveliness < r.liveliness || w.lease > r.lease) {
    out.push_back({"LIVELINESS", fmt::format("{} {}", liveliness_text(w.liveliness), duration_text(w.lease)),
                   fmt::format("{} {}", liveliness_text(r.liveliness), duration_text(r.lease))});
  }
  if (w.ownership != r.ownership) {
    out.push_back({"OWNERSHIP", w.ownership == DDS_OWNERSHIP_EXCLUSIVE ? "exclusive" : "shared",
                   r.ownership == DDS_OWNERSHIP_EXCLUSIVE ? "exclusive" : "shared"});
  }
  if (w.order < r.order) {
    out.push_back({"DESTINATION_ORDER", w.order == DDS_DESTINATIONORDER_BY_SOURCE_TIMESTAMP ? "source" : "reception",
                   r.order == DDS_DESTINATIONORDER_BY_SOURCE_TIMESTAMP ? "source" : "reception"});
  }
  if (w.scope < r.scope || (r.coherent && !w.coherent) || (r.ordered && !w.ordered)) {
    out.push_back({"PRESENTATION", scope_text(w.scope), scope_text(r.scope)});
  }
  return out;
}

bool partitions_match(const dds_qos_t* writer, const dds_qos_t* reader) {
  const auto w = read(writer, true).partitions;
  const auto r = read(reader, false).partitions;
  auto is_default = [](const std::vector<std::string>& p) { return p.empty() || (p.size() == 1 && p[0].empty()); };
  if (is_default(w) && is_default(r)) {
    return true;
  }
  return std::any_of(w.begin(), w.end(),
                     [&](const std::string& n) { return std::find(r.begin(), r.end(), n) != r.end(); });
}

}  // namespace ev4wd::spy
