// A private DDS domain per test process, so parallel ctest runs (and other engineers' runs) never meet.
#pragma once

#include <unistd.h>

#include <dds/dds.h>

namespace ev4wd::dds::testing {

/// 100..199 from the PID: outside the default domain 0 and the benchmarks' 200+ range.
inline dds_domainid_t private_domain() {
  return static_cast<dds_domainid_t>(100 + getpid() % 100);
}

}  // namespace ev4wd::dds::testing
