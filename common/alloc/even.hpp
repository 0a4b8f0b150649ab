// `even`: equal split of the total force plus a left-right difference for the yaw moment, each torque realised by
// the wheel's FOC. The simplest baseline. With limits active or a wheel lost it redistributes the residual
// (redistributed pseudo-inverse) and reports what stays unallocated.
#pragma once

#include "alloc/strategy.hpp"
#include "effectiveness/eq7.hpp"

namespace ev4wd {

class EvenStrategy final : public AllocationStrategy {
 public:
  explicit EvenStrategy(const StrategyContext& ctx);
  static constexpr std::string_view kName = "even";
  [[nodiscard]] std::string_view name() const override { return kName; }
  void on_reset() override;
  AllocationOutput allocate_checked(const AllocationInput& in) noexcept override;

 private:
  WheelEffectiveness eff_;
};

/// Torque commands for every wheel from planned torques (lost wheels get the safe mode).
void torque_commands(const PerWheel<double>& torque_nm, const PerWheel<WheelFeedback>& wheels, AllocationOutput& out);

}  // namespace ev4wd
