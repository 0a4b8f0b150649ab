#include "scheduler.hpp"

#include <cmath>

#include "actions.hpp"

namespace ev4wd::chaos {

void Scheduler::tick(int64_t now) {
  if (st_.epoch > 0) {
    const std::vector<Fault>& faults = st_.faults;
    while (next_fault_ < faults.size() &&
           now >= st_.epoch + static_cast<int64_t>(std::llround(faults[next_fault_].at_s * 1e9))) {
      if (st_.stop_seen || st_.recorder_done) {
        st_.event({{"event", "not_injected"},
                   {"index", next_fault_},
                   {"fault", fault_kind_name(faults[next_fault_].kind)},
                   {"target", faults[next_fault_].target},
                   {"reason", "the run had ended"}},
                  now);
        ++st_.failed;
      } else {
        inject(st_, next_fault_, now);
      }
      ++next_fault_;
    }
  }
  for (Pending& p : st_.pending) {
    if (!p.done && now >= p.at_ns) {
      perform(st_, p, now);
    }
  }
}

}  // namespace ev4wd::chaos
