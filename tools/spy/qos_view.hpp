// Endpoint QoS as the spy shows it (a JSON object and a one-line summary) and the request-versus-offer check of
// the DDS specification (DDS 1.4, 2.2.3: the "RxO" policies), so that the spy can say why a reader and a writer
// of the same topic never match, whoever they belong to.
#pragma once

#include <dds/dds.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace ev4wd::spy {

/// Owns a copy of a dds_qos_t (the built-in topics' samples are returned to Cyclone after each take).
class QosCopy {
 public:
  QosCopy() = default;
  explicit QosCopy(const dds_qos_t* q) : q_(dds_create_qos()) {
    if (q != nullptr) {
      dds_copy_qos(q_, q);
    }
  }
  ~QosCopy() {
    if (q_ != nullptr) {
      dds_delete_qos(q_);
    }
  }
  QosCopy(const QosCopy& o) : QosCopy(o.q_) {}
  QosCopy& operator=(const QosCopy& o) {
    if (this != &o) {
      QosCopy t(o);
      std::swap(q_, t.q_);
    }
    return *this;
  }
  [[nodiscard]] const dds_qos_t* get() const noexcept { return q_; }
  [[nodiscard]] dds_qos_t* get() noexcept { return q_; }

 private:
  dds_qos_t* q_ = nullptr;
};

/// The policies a spy user asks about first, with the defaults of the specification where a policy is absent
/// (`writer`: whether the QoS is a writer's, whose reliability defaults to reliable).
nlohmann::json qos_json(const dds_qos_t* qos, bool writer);
/// "reliable transient-local keep-last 1 deadline 5ms lease 50ms" (only what differs from the defaults, but
/// always reliability, durability and history).
std::string qos_line(const dds_qos_t* qos, bool writer);

/// The policies where the reader requests more than the writer offers (names as in the specification:
/// "RELIABILITY", "DURABILITY", "DEADLINE", "LATENCY_BUDGET", "LIVELINESS", "OWNERSHIP", "DESTINATION_ORDER",
/// "PRESENTATION"), with what each side has; empty: compatible.
struct QosMismatch {
  std::string policy;
  std::string offered;
  std::string requested;
};
std::vector<QosMismatch> incompatible(const dds_qos_t* writer, const dds_qos_t* reader);

/// Whether a writer and a reader share a partition (both empty, or one name equal; wildcards compared as names).
bool partitions_match(const dds_qos_t* writer, const dds_qos_t* reader);

/// "5ms", "1s", "inf".
std::string duration_text(dds_duration_t d);

}  // namespace ev4wd::spy
