// The wheels one wheel process hosts (ev4wd-wheel --wheel fl or --wheel fl,fr,rl,rr): per hosted wheel its inverter
// backend (the simulated PMSM drive, SimulatedInverter, behind a FaultInjector), the next step it integrates and
// the speed it last integrated at. Every hosted wheel starts as ev4wd-sim's wheel does (initial_wheel_state) and
// steps on its own: hosting four wheels in one process gives each the numbers it would have alone. Memory at
// construction only; step() never allocates. Not thread-safe (the service holds its mutex).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "control/inverter.hpp"
#include "sim/sim_config.hpp"

namespace ev4wd {

struct HostedDrive {
  HostedDrive(std::size_t w, std::unique_ptr<InverterBackend> backend) : wheel(w), inverter(std::move(backend)) {}
  std::size_t wheel = 0;          ///< 0..3 (fl, fr, rl, rr)
  FaultInjector inverter;         ///< over the wheel's backend
  std::uint64_t k = 0;            ///< the next step to integrate
  double omega_last_rad_s = 0.0;  ///< the speed of the last step integrated
};

class WheelHost {
 public:
  /// "fl,rr" -> {0, 3}; throws std::invalid_argument for an unknown wheel, one given twice, or none.
  static std::vector<std::size_t> parse(const std::string& list);

  /// The wheels `wheels` (0..3, distinct) of the run `cfg`, each at its initial state (rolling at the maneuver's
  /// initial speed, as Simulation) on the simulated backend.
  WheelHost(const SimConfig& cfg, const std::vector<std::size_t>& wheels);

  [[nodiscard]] std::size_t size() const { return drives_.size(); }
  [[nodiscard]] HostedDrive& drive(std::size_t i) { return *drives_[i]; }
  [[nodiscard]] const HostedDrive& drive(std::size_t i) const { return *drives_[i]; }

  /// For the wheels `wheels`: the process's name ("wheel-flfr"), its writer identity when one writer serves every
  /// hosted wheel ("wheel=fl,fr") and its ServiceStatus instances ({0, 1}).
  [[nodiscard]] static std::string name(const std::vector<std::size_t>& wheels);
  [[nodiscard]] static std::string identity(const std::vector<std::size_t>& wheels);
  [[nodiscard]] static std::vector<std::uint16_t> indices(const std::vector<std::size_t>& wheels);

  /// The least next step of the hosted wheels, at most `steps` (the process's step).
  [[nodiscard]] std::uint64_t next_step(std::uint64_t steps) const;

  /// One step of hosted wheel i: `cmd` applied at `omega_m_rad_s` (the step's frozen speed, which becomes its
  /// omega_last_rad_s) for the run's period. Its step counter is the caller's.
  WheelStepOutput step(std::size_t i, const WheelCommandIn& cmd, double omega_m_rad_s);

  /// Hosted wheel i takes the self-reported fault `f` in force (the fault signal's; FaultInjector::inject) from its
  /// next step on; a change is logged with that step. Returns true if the fault changed.
  bool inject_fault(std::size_t i, const WheelFault& f);

  /// The torque limits wheel i reports at step `step` for a step that did `o`: at step 0 (nothing integrated yet)
  /// those at its speed, later those of the step (WheelStepOutput::limits).
  [[nodiscard]] TorqueLimits reported_limits(std::size_t i, const WheelStepOutput& o, std::uint64_t step) const;

 private:
  double ts_s_;
  std::vector<std::unique_ptr<HostedDrive>> drives_;
};

}  // namespace ev4wd
