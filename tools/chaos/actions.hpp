// What ev4wd-chaos does to the system, by PID and only inside its process group: a fault injected (SIGKILL,
// SIGTERM, SIGSTOP, a kill and restart, a wheel's self-reported fault by SIGRTMIN+3), the delayed half of a fault
// (SIGCONT, the new process, the end of the wheel's fault), and the processes it started reaped. Each is a line of
// the fault log.
#pragma once

#include "state.hpp"

namespace ev4wd::chaos {

/// Injects fault `i` now (or logs why it could not).
void inject(CampaignState& st, std::size_t i, int64_t now);
/// Does the delayed action `p` (it is due).
void perform(CampaignState& st, Pending& p, int64_t now);
/// SIGCONT to every process still stopped by a fault: a hung process left stopped would never exit.
void resume_stopped(CampaignState& st);
/// Reaps the processes this tool started (restarts) that have exited.
void reap_restarted(CampaignState& st, int64_t now);

}  // namespace ev4wd::chaos
