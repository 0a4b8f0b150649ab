// The intake every service shares: each sample a reader holds is taken and checked (valid(): every double finite,
// indices in range; a WheelState also from a writer in its wheel's partition) and handed to the service, or counted
// and logged as dropped; a write that fails is logged. The log is rate-limited; no allocation.
#pragma once

#include <string_view>

#include "dds/all.hpp"
#include "runtime/shell.hpp"

namespace ev4wd::svc {

/// "VehicleState" for ev4wd_VehicleState: the topic's name without the "ev4wd_" prefix (the name in the logs).
template <typename T>
[[nodiscard]] constexpr std::string_view sample_name() {
  constexpr std::string_view name = dds::TopicTraits<T>::kName;
  return name.substr(name.find('_') + 1);
}

/// Takes every sample `reader` holds: a valid one goes to `use(sample)`; one with a non-finite field is counted in
/// `rejected` and logged ("VehicleState step 12 dropped: non-finite field"). Not for WheelState (take_valid_states).
template <typename T, typename Count, typename Use>
void take_valid(dds::Reader<T>& reader, RateLimitedLog& log, Count& rejected, Use&& use) {
  T s{};
  while (reader.take_one(s) == 1) {
    if (!valid(s)) {
      ++rejected;
      log.warn("{} step {} dropped: non-finite field", sample_name<T>(), s.step);
      continue;
    }
    use(s);
  }
}

/// The same for WheelState, which counts only from a writer in its wheel's partition (`writers`): a valid state from
/// such a writer goes to `use(state)`; any other is counted in `rejected` and logged with the reason.
template <typename Count, typename Use>
void take_valid_states(dds::Reader<ev4wd_WheelState>& reader, dds::WheelWriters& writers, RateLimitedLog& log,
                       Count& rejected, Use&& use) {
  ev4wd_WheelState s{};
  dds_sample_info_t info{};
  while (reader.take_one(s, &info) == 1) {
    if (!valid(s)) {
      ++rejected;
      log.warn("WheelState (wheel {}) step {} dropped: non-finite field or wheel out of range", s.wheel, s.step);
      continue;
    }
    if (!writers.speaks_for(info.publication_handle, s.wheel)) {
      ++rejected;
      log.warn("WheelState (wheel {}) step {} dropped: its writer does not write that wheel's partition", s.wheel,
               s.step);
      continue;
    }
    use(s);
  }
}

/// Writes `sample`; a failed write is logged ("VehicleState write failed: ...").
template <typename T>
void write_logged(dds::Writer<T>& writer, const T& sample, RateLimitedLog& log) {
  const dds_return_t rc = writer.write(sample);
  if (rc < 0) {
    log.warn("{} write failed: {}", sample_name<T>(), dds::retcode_name(rc));
  }
}

}  // namespace ev4wd::svc
