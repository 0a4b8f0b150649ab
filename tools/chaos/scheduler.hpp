// When ev4wd-chaos acts: each fault of the campaign at its time of the run (t = 0 at RUN_START's epoch), in order,
// none once the run has ended; each delayed action (SIGCONT, restart, clear) once its time has come.
#pragma once

#include "state.hpp"

namespace ev4wd::chaos {

class Scheduler {
 public:
  explicit Scheduler(CampaignState& state) : st_(state) {}
  /// Injects every fault that is due (after RUN_START only), then does every delayed action that is due.
  void tick(int64_t now);

 private:
  CampaignState& st_;
  std::size_t next_fault_ = 0;
};

}  // namespace ev4wd::chaos
