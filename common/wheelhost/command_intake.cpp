#include "wheelhost/command_intake.hpp"

#include <optional>
#include <stdexcept>

#include "control/wheel_unit.hpp"
#include "core/types.hpp"

namespace ev4wd::svc {

std::uint32_t command_mode_mask(const std::vector<std::string>& names) {
  std::uint32_t mask = 0;
  for (const auto& m : names) {
    const std::optional<ev4wd_CommandMode> mode = parse_name(kCommandModeNames, m);
    if (!mode) {
      throw std::invalid_argument("unknown command mode '" + m + "' (torque, voltage or safe)");
    }
    mask |= 1U << *mode;
  }
  return mask;
}

CommandIntake::Verdict CommandIntake::offer(const ev4wd_WheelCommand& c, bool from_allocator, std::size_t wheel,
                                            std::uint64_t step, bool realtime, std::int64_t now_ns,
                                            CommandBudget& budget, RateLimitedLog& log) {
  ++taken;
  if (!from_allocator) {
    ++foreign;
    ++rejected;
    log.warn("WheelCommand for {} step {} dropped: not from the allocator (an unknown writer)", kWheelNames[wheel],
             c.step);
    return Verdict::kForeign;
  }
  const bool mode_accepted = c.mode >= 0 && c.mode < 3 && ((accepted_modes >> c.mode) & 1U) != 0;
  if (!valid(c) || c.wheel != wheel || !mode_accepted) {
    ++rejected;
    log.warn("WheelCommand for {} step {} dropped: non-finite field, wrong wheel ({}) or bad mode ({})",
             kWheelNames[wheel], c.step, c.wheel, static_cast<int>(c.mode));
    return Verdict::kRefused;
  }
  if (realtime) {
    overwritten += have_cmd && !cmd_applied ? 1U : 0U;
    cmd = c;
    have_cmd = true;
    cmd_applied = false;
    cmd_arrival_ns = now_ns;
    budget.command_to_wheel.add_interval_ns(c.stamp_ns, now_ns);
    if (c.state_stamp_ns != 0) {
      budget.state_to_command.add_interval_ns(c.state_stamp_ns, now_ns);  // every command, however late
    }
    // A command computed from this wheel's last state (a stamp of 0: none yet, e.g. a command sent before the first
    // state, which would otherwise match the initial 0 and count the uptime as a latency).
    if (c.state_stamp_ns != 0 && c.state_stamp_ns == last_state_stamp_ns) {
      last_latency_us = static_cast<double>(now_ns - c.state_stamp_ns) * 1e-3;
      latency.add(last_latency_us);
    }
    return Verdict::kKept;
  }
  if (c.step == step) {
    cmd = c;
    have_cmd = true;
    return Verdict::kKept;
  }
  log.warn("WheelCommand for {} step {} ignored (expecting {})", kWheelNames[wheel], c.step, step);
  return Verdict::kOtherStep;
}

CommandIntake::Applied CommandIntake::at_tick(std::uint64_t k, std::uint64_t k0, std::int64_t now_ns,
                                              std::int64_t timeout_ns, CommandBudget& budget) {
  if (k > k0 && (!have_cmd || cmd.state_stamp_ns != last_state_stamp_ns)) {
    ++deadline_misses;  // no command computed from our last state arrived within the period
  }
  const bool fresh = have_cmd && now_ns - cmd_arrival_ns <= timeout_ns;
  Applied a;
  a.cmd = cmd;
  if (fresh && !cmd_applied) {
    // the loop budget's last stamp: this command is applied now (its first tick)
    budget.command_to_apply.add_ns(now_ns - cmd_arrival_ns);
    if (a.cmd.state_stamp_ns != 0) {
      budget.state_to_apply.add_interval_ns(a.cmd.state_stamp_ns, now_ns);
    }
  }
  cmd_applied = true;
  if (!fresh) {
    a.cmd.mode = ev4wd_MODE_SAFE;
    a.extra_health = wheel_health::kCommandStale;
    ++stale_steps;
  }
  return a;
}

}  // namespace ev4wd::svc
