#include "wheelset/wheel_admission.hpp"

namespace ev4wd {

std::uint32_t WheelAdmission::admit(std::uint64_t k, std::uint32_t usable, std::uint32_t live, std::uint32_t faulted,
                                    const PerWheel<std::uint64_t>& state_step,
                                    const PerWheel<std::uint32_t>& state_health) {
  readmitted_ = 0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::uint32_t bit = 1U << w;
    if ((live & bit) == 0 || (faulted & bit) != 0) {
      rejoining_ |= bit;
    }
    if ((usable & bit) == 0) {
      admitted_ &= ~bit;
      good_states_[w] = 0;
    } else if ((admitted_ & bit) == 0 && (rejoining_ & bit) == 0) {
      admitted_ |= bit;  // back from a short staleness: no ramp
    } else if ((admitted_ & bit) == 0) {
      // N distinct states, each healthy, while the wheel stays usable (fresh within 5 periods); on a loaded
      // machine a tick may pass without a new state: it neither counts nor resets
      if (state_step[w] != counted_step_[w]) {
        counted_step_[w] = state_step[w];
        good_states_[w] = (state_health[w] & kUnhealthy) == 0 ? good_states_[w] + 1 : 0;
      }
      if (good_states_[w] >= kRejoinStates) {
        admitted_ |= bit;
        rejoining_ &= ~bit;
        ramping_[w] = true;
        ramp_start_[w] = k;
        readmitted_ |= bit;
      }
    }
    ramping_[w] = ramping_[w] && (admitted_ & bit) != 0 && k - ramp_start_[w] + 1 < kRejoinRampTicks;
    ramp_[w] = !ramping_[w] ? 1.0 : static_cast<double>(k - ramp_start_[w] + 1) / static_cast<double>(kRejoinRampTicks);
  }
  return usable & admitted_;
}

}  // namespace ev4wd
