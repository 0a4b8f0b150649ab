#include "optref/bound.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "effectiveness/demand_cut.hpp"
#include "model/pmsm.hpp"

namespace ev4wd::optref {

DemandTrace reference_demand(const VehicleParams& vehicle, const Maneuver& maneuver, const MotionParams& motion,
                             double ts_s) {
  if (!(ts_s > 0.0) || !(maneuver.duration_s > 0.0)) {
    throw std::invalid_argument("reference_demand: ts and the maneuver duration must be positive");
  }
  const MotionController controller(vehicle, maneuver, motion);
  MotionState state;
  DemandTrace trace;
  trace.dt_s = ts_s;
  const auto steps = static_cast<std::size_t>(std::llround(maneuver.duration_s / ts_s));
  trace.samples.reserve(steps);
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * ts_s;
    // The ideal vehicle: on the reference speed profile and on the path (heading along it), no side slip.
    VehicleState s;
    s.vx_m_s = maneuver.speed_m_s.value(t);
    s.x_m = maneuver.speed_m_s.integral(0.0, t);
    if (maneuver.path) {
      constexpr double kDx = 0.01;
      s.y_m = maneuver.path->y_m(s.x_m);
      s.yaw_rad = std::atan((maneuver.path->y_m(s.x_m + kDx) - maneuver.path->y_m(s.x_m - kDx)) / (2.0 * kDx));
    }
    // Its yaw rate is the reference model's: the reference update does not depend on the measured yaw rate, so a
    // step on a copy gives it, and the real step then sees zero yaw-rate error (and zero speed error).
    MotionState probe = state;
    s.yaw_rate_rad_s = controller.step(probe, t, s, ts_s).yaw_rate_ref_rad_s;
    const MotionDemandOut d = controller.step(state, t, s, ts_s);
    trace.samples.push_back(DemandSample{t, Demand{s.vx_m_s, d.fx_total_n, d.mz_nm}});
  }
  return trace;
}

DemandTrace trace_demand(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot open trace");
  }
  std::string line;
  if (!std::getline(in, line)) {
    throw std::runtime_error(path + ": empty trace");
  }
  int col_t = -1;
  int col_v = -1;
  int col_fx = -1;
  int col_mz = -1;
  {
    std::istringstream h(line);
    std::string cell;
    for (int i = 0; std::getline(h, cell, ','); ++i) {
      col_t = cell == "t_s" ? i : col_t;
      col_v = cell == "vx_m_s" ? i : col_v;
      col_fx = cell == "fx_demand_n" ? i : col_fx;
      col_mz = cell == "mz_demand_nm" ? i : col_mz;
    }
  }
  if (col_t < 0 || col_v < 0 || col_fx < 0 || col_mz < 0) {
    throw std::runtime_error(path + ": trace lacks one of t_s, vx_m_s, fx_demand_n, mz_demand_nm");
  }
  const int needed = std::max({col_t, col_v, col_fx, col_mz});
  DemandTrace trace;
  std::vector<double> row;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    row.clear();
    std::istringstream r(line);
    std::string cell;
    while (std::getline(r, cell, ',') && static_cast<int>(row.size()) <= needed) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || !std::isfinite(v)) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": not a finite number");
      }
      row.push_back(v);
    }
    if (static_cast<int>(row.size()) <= needed) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": short row");
    }
    trace.samples.push_back(
        DemandSample{row[static_cast<std::size_t>(col_t)],
                     Demand{std::max(0.0, row[static_cast<std::size_t>(col_v)]), row[static_cast<std::size_t>(col_fx)],
                            row[static_cast<std::size_t>(col_mz)]}});
  }
  if (trace.samples.size() < 2) {
    throw std::runtime_error(path + ": fewer than two rows");
  }
  trace.dt_s = trace.samples[1].t_s - trace.samples[0].t_s;
  for (std::size_t k = 1; k < trace.samples.size(); ++k) {
    const double dt = trace.samples[k].t_s - trace.samples[k - 1].t_s;
    if (std::abs(dt - trace.dt_s) > 1e-6 * std::max(1.0, trace.dt_s) + 1e-9) {
      throw std::runtime_error(path + ": rows are not equally spaced in t_s (row " + std::to_string(k + 2) + ")");
    }
  }
  return trace;
}

namespace {

struct BlockPower {
  double power_w = 0.0;
  double mechanical_w = 0.0;
  double equal_split_w = 0.0;
  double inverter_w = 0.0;
  double slip_w = 0.0;
  SolveStatus status = SolveStatus::failed;
  bool saturated = false;  ///< the demand was beyond the drives and was cut to what they give
};

/// The demand cut to what the drives can give at its speed, Mz first: the cut every allocation strategy's shared
/// guard makes (effectiveness/demand_cut.hpp), over the drives' torque limits at i_dt = 0 and, with the friction limit
/// on, |T_j| <= mu Fz_j R.
Demand attainable(const VehicleSetup& vehicle, const Demand& d, bool& saturated) {
  PerWheel<TorqueLimits> limits{};
  const double omega = d.speed_m_s / vehicle.wheel_radius_m;
  for (std::size_t j = 0; j < kWheels; ++j) {
    limits[j] = PmsmCircuit(vehicle.drives[j].motor, vehicle.drives[j].inverter).torque_limits(omega);
    if (vehicle.friction_limit) {
      const double t_adh = vehicle.mu * vehicle.fz_n[j] * vehicle.wheel_radius_m;
      limits[j].max_nm = std::min(limits[j].max_nm, t_adh);
      limits[j].min_nm = std::max(limits[j].min_nm, -t_adh);
    }
  }
  const AttainableDemand a =
      attainable_demand(vehicle.wheel_radius_m, vehicle.track_m, d.fx_n, d.mz_nm, limits, {true, true, true, true});
  saturated = a.saturated;
  return Demand{d.speed_m_s, a.fx_n, a.mz_nm, d.accel_m_s2};
}

BlockPower block_power(AllocationSolver& solver, const VehicleSetup& vehicle, const Demand& demand,
                       std::optional<Currents>& warm) {
  BlockPower b;
  const Demand d = attainable(vehicle, demand, b.saturated);
  const AllocationProblem p = make_problem(vehicle, d);
  b.mechanical_w = d.fx_n * d.speed_m_s;
  b.equal_split_w = total_power_w(p, equal_split_currents(p));
  const AllocationSolution s = solver.solve(p, warm);
  b.status = s.status;
  if (is_solved(s.status)) {
    b.power_w = s.power_w;
    b.inverter_w = s.inverter_w;
    b.slip_w = s.slip_w;
    warm = s.x;
  } else {
    b.power_w = b.mechanical_w;  // losses >= 0: a lower bound for any allocation that meets the demand
    warm.reset();
  }
  return b;
}

/// The demand of sample i with the vehicle's acceleration there (central difference of the speed over +- half
/// samples, one-sided at the ends): the tire slip term needs the torque that goes into the wheels' inertia.
Demand with_accel(const DemandTrace& trace, std::size_t i, std::size_t half) {
  Demand d = trace.samples[i].demand;
  const std::size_t lo = i >= half ? i - half : 0;
  const std::size_t hi = std::min(i + half, trace.samples.size() - 1);
  if (hi > lo) {
    d.accel_m_s2 = (trace.samples[hi].demand.speed_m_s - trace.samples[lo].demand.speed_m_s) /
                   (static_cast<double>(hi - lo) * trace.dt_s);
  }
  return d;
}

}  // namespace

BoundResult energy_bound(const VehicleSetup& vehicle, const DemandTrace& trace, const BoundOptions& options) {
  if (options.stride < 1 || !(trace.dt_s > 0.0)) {
    throw std::invalid_argument("energy_bound: stride must be >= 1 and the trace spacing positive");
  }
  AllocationSolver solver(options.solver);
  BoundResult r;
  const auto stride = static_cast<std::size_t>(options.stride);
  const double block = static_cast<double>(stride) * trace.dt_s;
  r.block_s = block;
  const std::size_t n = trace.samples.size() / stride;
  r.samples = static_cast<int>(n);
  r.min_power_w = 0.0;
  const std::size_t half = std::max<std::size_t>(stride / 2, 1);
  std::optional<Currents> warm;
  for (std::size_t k = 0; k < n; ++k) {
    const BlockPower b = block_power(solver, vehicle, with_accel(trace, k * stride + stride / 2, half), warm);
    ++r.solves;
    r.bound_j += b.power_w * block;
    r.mechanical_j += b.mechanical_w * block;
    r.equal_split_j += b.equal_split_w * block;
    r.inverter_j += b.inverter_w * block;
    r.tire_slip_j += b.slip_w * block;
    r.solved += is_solved(b.status) ? 1 : 0;
    r.infeasible += b.status == SolveStatus::infeasible ? 1 : 0;
    r.failed += (!is_solved(b.status) && b.status != SolveStatus::infeasible) ? 1 : 0;
    r.saturated += b.saturated ? 1 : 0;
    if (options.zero_yaw_variant) {
      Demand d0 = with_accel(trace, k * stride + stride / 2, half);
      d0.mz_nm = 0.0;
      std::optional<Currents> none;
      r.bound_zero_yaw_j += block_power(solver, vehicle, d0, none).power_w * block;
      ++r.solves;
    }
    r.max_power_w = k == 0 ? b.power_w : std::max(r.max_power_w, b.power_w);
    r.min_power_w = k == 0 ? b.power_w : std::min(r.min_power_w, b.power_w);
  }
  // Coarse rule over the same span (n / 2 double blocks; an odd last fine block is added at the fine value).
  warm.reset();
  const std::size_t n2 = n / 2;
  for (std::size_t k = 0; k < n2; ++k) {
    const BlockPower b = block_power(solver, vehicle, with_accel(trace, k * 2 * stride + stride, half), warm);
    ++r.solves;
    r.bound_coarse_j += b.power_w * 2.0 * block;
  }
  if (n % 2 == 1) {
    std::optional<Currents> none;
    r.bound_coarse_j +=
        block_power(solver, vehicle, with_accel(trace, (n - 1) * stride + stride / 2, half), none).power_w * block;
    ++r.solves;
  }
  r.error_estimate_j = std::abs(r.bound_j - r.bound_coarse_j) / 3.0;
  return r;
}

}  // namespace ev4wd::optref
