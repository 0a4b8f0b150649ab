// Helper of test_dds: publishes WheelState for one wheel at about 1 kHz under the identity "wheel=<name>".
// Usage: ev4wd_dds_test_publisher DOMAIN WHEEL_INDEX [MAX_SECONDS]
// Ends by itself after MAX_SECONDS (default 30), or cleanly on SIGTERM/SIGINT (entities deleted, so readers
// see the writer leave at once). Exit code 0 on a clean end, 1 on a DDS error.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/types.hpp"
#include "dds/all.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s DOMAIN WHEEL_INDEX [MAX_SECONDS]\n", argv[0]);
    return 2;
  }
  const auto domain = static_cast<dds_domainid_t>(std::strtoul(argv[1], nullptr, 10));
  const auto wheel = static_cast<unsigned short>(std::strtoul(argv[2], nullptr, 10) % ev4wd::kWheels);
  const long max_s = argc > 3 ? std::strtol(argv[3], nullptr, 10) : 30;
  const ev4wd::dds::ShutdownSignal shutdown;
  try {
    using namespace ev4wd::dds;
    Participant participant(domain);
    Topic<ev4wd_WheelState> topic(participant, Clock::kLockstep);
    const std::string identity = "wheel=" + std::string(ev4wd::kWheelNames[wheel]);
    Writer<ev4wd_WheelState> writer(participant, topic, identity);
    ev4wd_WheelState s{};
    s.wheel = wheel;
    const dds_time_t end = dds_time() + DDS_SECS(max_s);
    while (!shutdown.requested() && dds_time() < end) {
      s.stamp_ns = dds_time();
      if (writer.write(s) < 0) {
        return 1;
      }
      ++s.step;
      dds_sleepfor(DDS_MSECS(1));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
