#include "wheelhost/fault_signal.hpp"

#include <signal.h>

namespace ev4wd {

void WheelFaultSignal::receive(int v) noexcept {
  const std::uint32_t mask = v == 0 ? 0xFU : (static_cast<std::uint32_t>(v) >> 4) & 0xFU;
  for (std::size_t w = 0; w < value_.size(); ++w) {
    if (((mask >> w) & 1U) != 0) {
      value_[w].store((static_cast<std::uint32_t>(v) & 0xFU) == 0 ? 0 : v, std::memory_order_relaxed);
    }
  }
}

WheelFaultSignal& WheelFaultSignal::process() {
  static WheelFaultSignal s;
  return s;
}

namespace {
void on_fault_signal(int /*sig*/, siginfo_t* info, void* /*ctx*/) {
  WheelFaultSignal::process().receive(info->si_value.sival_int);
}
}  // namespace

void WheelFaultSignal::install() {
  static_cast<void>(process());  // constructed before the first signal
  struct sigaction sa {};
  sa.sa_sigaction = &on_fault_signal;
  sa.sa_flags = SA_SIGINFO | SA_RESTART;
  sigemptyset(&sa.sa_mask);
  sigaction(wheel_fault_signal(), &sa, nullptr);
}

}  // namespace ev4wd
