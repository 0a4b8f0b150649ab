// The command line of `ev4wd-chaos run` for the process tests: the campaign on a private domain with the build's
// binaries and the single-host Cyclone configuration.
#pragma once

#include <string>
#include <vector>

#include "process.hpp"

namespace ev4wd::testing {

inline std::vector<std::string> chaos_args(const std::string& campaign, const std::string& out) {
  return {bin("ev4wd-chaos"),
          "run",
          campaign,
          "--out",
          out,
          "--bin-dir",
          EV4WD_BIN_DIR,
          "--domain",
          std::to_string(private_domain()),
          "--dds-config",
          std::string(EV4WD_CYCLONEDDS_DIR) + "/single-host.xml"};
}

}  // namespace ev4wd::testing
