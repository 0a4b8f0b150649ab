#include "sim/record_assembler.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

namespace ev4wd {

namespace {

constexpr std::uint32_t bit(std::size_t stream) {
  return 1U << stream;
}

}  // namespace

RecordAssembler::RecordAssembler(const RecordAssemblerConfig& config, Sink sink)
    : cfg_(config),
      sink_(std::move(sink)),
      ledger_(static_cast<std::size_t>(config.steps) + 1),
      slots_(std::max<std::size_t>(config.ring, 1)),
      bin_residual_j_(static_cast<std::size_t>(config.steps / std::max<std::uint64_t>(config.balance_bin_steps, 1)) +
                      1) {}

void RecordAssembler::set_live_mask(std::uint32_t mask) {
  live_ = mask;
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (((mask >> w) & 1U) == 0) {
      wheels_[w].lost_seen = true;
    }
  }
  emit_ready();
}

RecordAssembler::Slot* RecordAssembler::slot_for(std::size_t stream, std::uint64_t k) {
  const bool in_order = k >= expected_[stream];
  if (!in_order) {
    ++out_of_order_;  // at or before a step this stream already sent (a duplicate is never written twice)
  }
  expected_[stream] = std::max(expected_[stream], k + 1);
  if (k >= cfg_.steps) {
    return nullptr;
  }
  if (k < next_) {
    if (in_order) {
      ++late_;  // its step was emitted without it
    }
    return nullptr;
  }
  while (k >= next_ + slots_.size()) {
    emit_next(/*forced=*/true);  // overflow policy: the oldest pending step is emitted as it is
  }
  max_seen_ = seen_any_ ? std::max(max_seen_, k) : k;
  seen_any_ = true;
  Slot& s = slots_[k % slots_.size()];
  if (s.k != k) {
    s = Slot{};
    s.k = k;
    s.r.step = k;
    s.r.t_s = static_cast<double>(k) * cfg_.ts_s;
    s.r.mu = cfg_.mu;
  }
  if ((s.have & bit(stream)) != 0) {
    return nullptr;  // a duplicate: the first one stays
  }
  s.have |= bit(stream);
  return &s;
}

void RecordAssembler::add(const VehicleSample& v) {
  ++received_;
  if (Slot* s = slot_for(kVehicle, v.step)) {
    StepRecord& r = s->r;
    r.x_m = v.x_m;
    r.y_m = v.y_m;
    r.yaw_rad = v.yaw_rad;
    r.vx_m_s = v.vx_m_s;
    r.vy_m_s = v.vy_m_s;
    r.yaw_rate_rad_s = v.yaw_rate_rad_s;
    r.omega_rad_s = v.omega_rad_s;
  }
  emit_ready();
}

void RecordAssembler::add(const DemandSample& d) {
  ++received_;
  if (Slot* s = slot_for(kDemand, d.step)) {
    s->r.vx_ref_m_s = d.vx_ref_m_s;
    s->r.yaw_rate_ref_rad_s = d.yaw_rate_ref_rad_s;
    s->r.steer_rad = d.steer_rad;
    s->r.fx_demand_n = d.fx_total_n;
    s->r.mz_demand_nm = d.mz_nm;
  }
  emit_ready();
}

void RecordAssembler::add(const AllocatorSample& a) {
  ++received_;
  if (Slot* s = slot_for(kAllocator, a.step)) {
    StepRecord& r = s->r;
    r.fx_unallocated_n = a.fx_unallocated_n;
    r.mz_unallocated_nm = a.mz_unallocated_nm;
    r.alloc_status = a.status;
    r.wheels_allocated = a.wheels_alive_mask;
    r.solve_time_us = a.solve_time_us;
    r.iterations = a.iterations;
    r.solved = a.solved;
    r.torque_planned_nm = a.torque_planned_nm;
  }
  emit_ready();
}

void RecordAssembler::add(const PlantSample& p) {
  ++received_;
  if (!kinetic_start_set_) {
    ledger_.set_kinetic_start(p.kinetic_start_j);
    kinetic_start_set_ = true;
  }
  if (Slot* s = slot_for(kPlant, p.step)) {
    StepRecord& r = s->r;
    r.fz_n = p.fz_n;
    r.fx_n = p.fx_n;
    r.fy_n = p.fy_n;
    r.kappa = p.slip_ratio;
    r.alpha_rad = p.slip_angle_rad;
    r.e_drive_j = p.e_drive_j;
    r.e_slip_long_j = p.e_slip_long_j;
    r.e_slip_lat_j = p.e_slip_lat_j;
    r.e_drag_j = p.e_drag_j;
    r.e_rolling_j = p.e_rolling_j;
    r.kinetic_after_j = p.kinetic_after_j;
  }
  emit_ready();
}

void RecordAssembler::add(const WheelSample& ws) {
  ++received_;
  if (ws.step == 0 || ws.wheel >= kWheels) {
    return;  // the initial state: no step behind it
  }
  const std::size_t w = ws.wheel;
  const std::size_t stream = kWheel0 + w;
  const std::uint64_t k = ws.step - 1;
  WheelTrack& t = wheels_[w];
  const bool new_writer = t.writer != 0 && ws.writer != 0 && ws.writer != t.writer;
  if (k > expected_[stream] && (new_writer || t.lost_seen)) {
    // The wheel comes back after it was lost: the steps it did not send are recorded without it (not lost).
    const std::uint64_t first = std::max(expected_[stream], next_);
    if (first < k) {
      t.exempt.emplace_back(first, k - 1);
    }
  }
  if (ws.writer != 0) {
    t.writer = ws.writer;
  }
  t.lost_seen = false;  // a sample: its writer was alive when it sent it
  if (Slot* s = slot_for(stream, k)) {
    StepRecord& r = s->r;
    r.torque_nm[w] = ws.torque_nm;
    r.i_d_a[w] = ws.i_d_a;
    r.i_q_a[w] = ws.i_q_a;
    r.u_d_v[w] = ws.u_d_v;
    r.u_q_v[w] = ws.u_q_v;
    r.p_in_w[w] = ws.e_in_j / cfg_.ts_s;
    r.wheel_health[w] = ws.health;
    s->e[w] = {ws.e_in_j,   ws.e_copper_j,          ws.e_series_j,  ws.e_iron_j,
               ws.e_mech_j, ws.e_magnetic_change_j, ws.e_inverter_j};
  }
  emit_ready();
}

std::uint32_t RecordAssembler::required(std::uint64_t k, bool forced) const {
  std::uint32_t need = (1U << kStreams) - 1U;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const std::size_t stream = kWheel0 + w;
    bool exempt = false;
    for (const auto& [first, last] : wheels_[w].exempt) {
      exempt = exempt || (k >= first && k <= last);
    }
    const bool alive = ((live_ >> w) & 1U) != 0;
    const bool held_long_enough = forced || (seen_any_ && k + cfg_.lost_wheel_hold_steps <= max_seen_);
    if (exempt || (k >= expected_[stream] && !alive && held_long_enough)) {
      need &= ~bit(stream);
    }
  }
  return need;
}

void RecordAssembler::emit_ready() {
  while (next_ < cfg_.steps) {
    const Slot& s = slots_[next_ % slots_.size()];
    const std::uint32_t have = s.k == next_ ? s.have : 0U;
    if (have == 0 && !seen_any_) {
      return;
    }
    // Ready when every required part is there or its stream has passed this step (it will not come).
    const std::uint32_t need = required(next_, false);
    bool ready = true;
    for (std::size_t stream = 0; stream < kStreams; ++stream) {
      if ((need & bit(stream)) != 0 && (have & bit(stream)) == 0 && expected_[stream] <= next_) {
        ready = false;
      }
    }
    if (!ready) {
      return;
    }
    emit_next(false);
  }
}

void RecordAssembler::note_absent(std::size_t w, std::uint64_t k) {
  auto& v = absent_[w];
  if (!v.empty() && v.back().second + 1 == k) {
    v.back().second = k;
  } else {
    v.emplace_back(k, k);
  }
}

void RecordAssembler::emit_next(bool forced) {
  Slot& s = slots_[next_ % slots_.size()];
  if (s.k != next_) {
    s = Slot{};
    s.k = next_;
    s.r.step = next_;
    s.r.t_s = static_cast<double>(next_) * cfg_.ts_s;
    s.r.mu = cfg_.mu;
  }
  const std::uint32_t need = required(next_, forced);
  const std::uint32_t missing = need & ~s.have;
  const bool complete = missing == 0;
  lost_ += static_cast<std::uint64_t>(std::popcount(missing));
  for (std::size_t w = 0; w < kWheels; ++w) {
    if ((s.have & bit(kWheel0 + w)) == 0 && (need & bit(kWheel0 + w)) == 0) {
      note_absent(w, next_);
    }
  }
  StepRecord& r = s.r;
  for (std::size_t w = 0; w < kWheels; ++w) {  // wheel order, as Simulation::step sums them
    r.e_in_j += s.e[w][0];
    r.e_copper_j += s.e[w][1];
    r.e_series_j += s.e[w][2];
    r.e_iron_j += s.e[w][3];
    r.e_motor_mech_j += s.e[w][4];
    r.e_magnetic_change_j += s.e[w][5];
    r.e_inverter_j += s.e[w][6];
  }
  if (complete) {
    if (!last_in_ledger_) {
      // Steps before this one were left out: the kinetic change is taken from where this step starts.
      if (last_plant_known_) {
        ledger_.resume_after_gap(last_kinetic_after_j_);
      } else {
        kinetic_known_ = false;
      }
    }
    ledger_.add(r);
    // this step's part of the residual: the residual after it less the residual after the last step in the ledger
    // (the kinetic change of steps left out between is not in the balance)
    const double after_j = ledger_.energy().balance_residual_j();
    const std::size_t bin = static_cast<std::size_t>(next_ / std::max<std::uint64_t>(cfg_.balance_bin_steps, 1));
    if (bin < bin_residual_j_.size()) {
      bin_residual_j_[bin] += after_j - residual_after_j_;
    }
    residual_after_j_ = after_j;
  }
  last_in_ledger_ = complete;
  last_plant_known_ = (s.have & bit(kPlant)) != 0;
  last_kinetic_after_j_ = r.kinetic_after_j;
  ++recorded_;
  if (sink_) {
    sink_(r, complete);
  }
  s.k = ~0ULL;
  ++next_;
  for (WheelTrack& t : wheels_) {
    std::erase_if(t.exempt, [this](const auto& iv) { return iv.second < next_; });
  }
}

void RecordAssembler::finish() {
  while (seen_any_ && next_ < cfg_.steps && next_ <= max_seen_) {
    emit_next(/*forced=*/true);
  }
}

bool RecordAssembler::balance_closes() const {
  return kinetic_known_ && ledger_.energy().balance_rel_error() <= cfg_.balance_tolerance;
}

bool RecordAssembler::complete() const {
  return recorded_ == cfg_.steps && ledger_.steps() == cfg_.steps && lost_ == 0 && late_ == 0 && balance_closes();
}

nlohmann::json RecordAssembler::recorder_json() const {
  nlohmann::json wheels = nlohmann::json::object();
  for (std::size_t w = 0; w < kWheels; ++w) {
    if (absent_[w].empty()) {
      continue;
    }
    std::uint64_t steps = 0;
    nlohmann::json intervals = nlohmann::json::array();
    for (const auto& [first, last] : absent_[w]) {
      steps += last - first + 1;
      intervals.push_back({first, last});
    }
    wheels[std::string(kWheelNames[w])] = {
        {"steps", steps}, {"first_step", absent_[w].front().first}, {"intervals", intervals}};
  }
  const EnergyTotals& e = ledger_.energy();
  nlohmann::json j = {{"complete", complete()},
                      {"steps_expected", cfg_.steps},
                      {"steps_recorded", recorded_},
                      {"steps_complete", ledger_.steps()},
                      {"steps_incomplete", recorded_ - ledger_.steps()},
                      {"samples_received", received_},
                      {"samples_lost", lost_},
                      {"samples_late", late_},
                      {"samples_out_of_order", out_of_order_},
                      {"samples_rejected", rejected_},
                      {"wheel_steps_lost", wheels},
                      {"energy_balance_closes", balance_closes()},
                      {"energy_balance_tolerance", cfg_.balance_tolerance}};
  j["energy_balance_rel_error"] = kinetic_known_ ? nlohmann::json(e.balance_rel_error()) : nlohmann::json();
  j["energy_balance_residual_kj"] = kinetic_known_ ? nlohmann::json(e.balance_residual_j() / 1e3) : nlohmann::json();
  j["energy_balance_worst_steps"] = worst_balance_steps();
  return j;
}

nlohmann::json RecordAssembler::worst_balance_steps() const {
  std::vector<std::size_t> bins;
  for (std::size_t i = 0; i < bin_residual_j_.size(); ++i) {
    if (bin_residual_j_[i] != 0.0) {
      bins.push_back(i);
    }
  }
  std::sort(bins.begin(), bins.end(), [this](std::size_t a, std::size_t b) {
    return std::abs(bin_residual_j_[a]) > std::abs(bin_residual_j_[b]);
  });
  nlohmann::json out = nlohmann::json::array();
  const std::uint64_t n = std::max<std::uint64_t>(cfg_.balance_bin_steps, 1);
  for (std::size_t i = 0; i < bins.size() && i < kWorstBins; ++i) {
    const std::uint64_t first = bins[i] * n;
    out.push_back({{"first_step", first},
                   {"last_step", std::min(first + n, cfg_.steps) - 1},
                   {"residual_kj", bin_residual_j_[bins[i]] / 1e3}});
  }
  return out;
}

nlohmann::json RecordAssembler::summary(const SummaryMeta& meta) const {
  nlohmann::json j = make_summary(meta, ledger_);
  // The run's length is the steps recorded; every figure is over the complete ones (recorder.steps_complete).
  const double sim_time_s = static_cast<double>(recorded_) * meta.ts_s;
  j["steps"] = recorded_;
  j["sim_time_s"] = sim_time_s;
  j["realtime_factor"] = meta.wall_s > 0.0 ? sim_time_s / meta.wall_s : 0.0;
  if (!kinetic_known_) {
    j["stored_change_kj"]["kinetic"] = nullptr;
    j["energy_balance_residual_kj"] = nullptr;
    j["energy_balance_rel_error"] = nullptr;
  }
  j["recorder"] = recorder_json();
  if (!complete()) {
    std::string why =
        fmt::format("{} samples lost, {} late, {} of {} steps complete", lost_, late_, ledger_.steps(), cfg_.steps);
    if (!kinetic_known_) {
      why += ", the energy balance of the complete steps cannot be formed (a plant state is missing)";
    } else if (!balance_closes()) {
      why += fmt::format(", the energy balance of the complete steps does not close (rel. error {:.3g} > {:.3g})",
                         ledger_.energy().balance_rel_error(), cfg_.balance_tolerance);
      const nlohmann::json worst = worst_balance_steps();
      std::string where;
      for (const auto& b : worst) {
        where +=
            fmt::format("{}steps {}-{} ({:.3g} kJ)", where.empty() ? "" : ", ", b["first_step"].get<std::uint64_t>(),
                        b["last_step"].get<std::uint64_t>(), b["residual_kj"].get<double>());
      }
      if (!where.empty()) {
        why += fmt::format(" of {:.3g} kJ, the most in {}", ledger_.energy().balance_residual_j() / 1e3, where);
      }
    }
    j["warning"] = "INCOMPLETE RECORD: " + why + "; the figures above cover the complete steps only";
  }
  return j;
}

}  // namespace ev4wd
