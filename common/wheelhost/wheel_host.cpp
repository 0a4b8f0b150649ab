#include "wheelhost/wheel_host.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "model/vehicle.hpp"
#include "sim/stages.hpp"

namespace ev4wd {

std::vector<std::size_t> WheelHost::parse(const std::string& list) {
  std::vector<std::size_t> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    bool found = false;
    for (std::size_t w = 0; w < kWheels; ++w) {
      if (item == kWheelNames[w]) {
        if (std::find(out.begin(), out.end(), w) != out.end()) {
          throw std::invalid_argument("wheel '" + item + "' given twice");
        }
        out.push_back(w);
        found = true;
      }
    }
    if (!found) {
      throw std::invalid_argument("unknown wheel '" + item + "' (fl, fr, rl, rr)");
    }
  }
  if (out.empty()) {
    throw std::invalid_argument("no wheel given");
  }
  return out;
}

WheelHost::WheelHost(const SimConfig& cfg, const std::vector<std::size_t>& wheels) : ts_s_(cfg.ts_s) {
  const VehiclePlant plant(cfg.vehicle);  // only for the initial steady state (same function as ev4wd-sim)
  const VehicleState start = plant.rolling_state(cfg.maneuver.initial_speed_m_s);
  for (const std::size_t w : wheels) {
    if (w >= kWheels) {
      throw std::invalid_argument("wheel index out of range");
    }
    auto sim = std::make_unique<SimulatedInverter>(cfg.vehicle.drives[w], cfg.wheel);
    sim->reset(initial_wheel_state(sim->unit(), plant, cfg.vehicle, cfg.maneuver.initial_speed_m_s, w, start));
    auto& d = drives_.emplace_back(std::make_unique<HostedDrive>(w, std::move(sim)));
    d->omega_last_rad_s = start.omega_rad_s[w];
  }
}

std::string WheelHost::name(const std::vector<std::size_t>& wheels) {
  std::string s = "wheel-";
  for (const std::size_t w : wheels) {
    s += std::string(kWheelNames[w]);
  }
  return s;
}

std::string WheelHost::identity(const std::vector<std::size_t>& wheels) {
  std::string s = "wheel=";
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    s += std::string(i > 0 ? "," : "") + std::string(kWheelNames[wheels[i]]);
  }
  return s;
}

std::vector<std::uint16_t> WheelHost::indices(const std::vector<std::size_t>& wheels) {
  std::vector<std::uint16_t> v;
  for (const std::size_t w : wheels) {
    v.push_back(static_cast<std::uint16_t>(w));
  }
  return v;
}

std::uint64_t WheelHost::next_step(std::uint64_t steps) const {
  std::uint64_t k = steps;
  for (const auto& d : drives_) {
    k = std::min(k, d->k);
  }
  return k;
}

WheelStepOutput WheelHost::step(std::size_t i, const WheelCommandIn& cmd, double omega_m_rad_s) {
  HostedDrive& d = *drives_[i];
  const WheelStepOutput o = d.inverter.step(cmd, omega_m_rad_s, ts_s_);
  d.omega_last_rad_s = omega_m_rad_s;
  return o;
}

TorqueLimits WheelHost::reported_limits(std::size_t i, const WheelStepOutput& o, std::uint64_t step) const {
  const HostedDrive& d = *drives_[i];
  return step == 0 ? d.inverter.torque_limits(d.omega_last_rad_s) : o.limits;
}

bool WheelHost::inject_fault(std::size_t i, const WheelFault& f) {
  HostedDrive& d = *drives_[i];
  if (!d.inverter.inject(f)) {
    return false;
  }
  const WheelFault& now = d.inverter.fault();
  spdlog::warn("wheel {}: self-reported fault {} (fraction {:.2f}) from step {}{}", kWheelNames[d.wheel],
               static_cast<int>(now.kind), now.fraction, d.k,
               now.kind == WheelFaultKind::kTorqueStuck
                   ? fmt::format(", torque stuck at {:.3f} N m", d.inverter.stuck_torque_nm())
                   : std::string());
  return true;
}

}  // namespace ev4wd
