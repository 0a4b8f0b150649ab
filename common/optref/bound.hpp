// Energy lower bound of a maneuver (docs/optref.md, "Energy lower bound"): the pointwise loss-minimising
// allocation (Ipopt, allocation_solver.hpp) along a demand trace of speed, total Fx and yaw moment, integrated.
//
// Two demand sources:
//  - reference_demand(): the maneuver's reference motion. The vehicle is put exactly on the reference (speed
//    profile, path, heading along the path, yaw rate equal to the reference model's), and the project's own motion
//    layer (control/motion.hpp) computes the demand there: with zero tracking error it is the feedforward
//    Fx = m_eff a_ref + drag(v_ref) + rolling and Mz = Iz dr_ref/dt. One trace per maneuver, the same for every
//    strategy.
//  - a run (ev4wd-sim trace.csv, or a run the tool makes itself): the demand the motion layer actually issued in
//    that run, at that run's speeds; this bounds the allocation of that run's demand.
#pragma once

#include <string>
#include <vector>

#include "control/motion.hpp"
#include "model/vehicle_params.hpp"
#include "optref/allocation_solver.hpp"
#include "scenario/maneuver.hpp"

namespace ev4wd::optref {

/// One sample of a demand trace; samples are equally spaced in time.
struct DemandSample {
  double t_s = 0.0;
  Demand demand;
};

struct DemandTrace {
  double dt_s = 1e-3;  ///< spacing of the samples; sample k holds over [t_k, t_k + dt)
  std::vector<DemandSample> samples;
};

/// The reference motion's demand at the control period ts_s (the motion layer's feedforward on the ideal state).
[[nodiscard]] DemandTrace reference_demand(const VehicleParams& vehicle, const Maneuver& maneuver,
                                           const MotionParams& motion = {}, double ts_s = 1e-3);

/// Demand of a recorded run: columns t_s, vx_m_s, fx_demand_n, mz_demand_nm of an ev4wd-sim trace.csv (equally
/// spaced rows, e.g. --trace-every 10 gives 10 ms). Throws std::runtime_error naming the file on bad input.
[[nodiscard]] DemandTrace trace_demand(const std::string& trace_csv_path);

struct BoundOptions {
  int stride = 50;               ///< samples per integration block (50 x 1 ms: one Ipopt solve per 50 ms)
  bool zero_yaw_variant = true;  ///< also integrate with Mz = 0 (bound_zero_yaw_j)
  SolverSettings solver;
};

struct BoundResult {
  double bound_j = 0.0;           ///< midpoint rule over blocks of `stride` samples
  double bound_coarse_j = 0.0;    ///< the same with blocks of 2 stride (for the error estimate)
  double error_estimate_j = 0.0;  ///< |bound - bound_coarse| / 3 (midpoint rule, Richardson)
  double mechanical_j = 0.0;      ///< integral of Fx v over the same blocks (lossless motor; the cut Fx if saturated)
  double equal_split_j = 0.0;     ///< the same demand with the equal split at i_dt = 0 (steady state)
  double inverter_j = 0.0;        ///< of bound_j: inverter losses at the optimum (0 for a lossless power stage)
  double tire_slip_j = 0.0;       ///< of bound_j: tire slip power at the optimum (VehicleSetup::tire_slip)
  /// The same speeds and Fx with Mz = 0. For left/right-identical drives with Ld = Lq, P*(v, Fx, Mz) is convex
  /// (value of a convex QCQP in its right-hand side) and even in Mz (mirror symmetry), so this is a lower bound
  /// for any yaw-moment demand, whatever the yaw controller asked for.
  double bound_zero_yaw_j = 0.0;
  double block_s = 0.0;  ///< stride * dt
  int solves = 0;        ///< fine + coarse
  int samples = 0;       ///< fine blocks
  int solved = 0;        ///< fine blocks solved to optimal / acceptable
  int infeasible = 0;    ///< fine blocks whose demand no allocation meets (count only Fx v there)
  int failed = 0;        ///< fine blocks Ipopt did not solve (iteration limit, failure): Fx v there
  int saturated = 0;     ///< fine blocks whose demand was beyond the drives: cut to what they give, Mz first
  double max_power_w = 0.0;
  double min_power_w = 0.0;
};

/// Integrates the pointwise minimum motor input power over the trace. Each block of `stride` samples is
/// represented by its middle sample (the midpoint rule; for the reference trace at 1 ms and stride 50 the
/// midpoints are at 25 + 50 k ms and never fall on a breakpoint of a profile given at whole or half seconds).
/// Blocks the trace does not fill are left out, and the trace's length is reported by block_s * samples.
/// A block whose demand is beyond what the drives can give at its speed (torque limits at i_dt = 0, friction) is
/// solved at the demand cut to that set, Mz first (effectiveness/demand_cut.hpp): the demand every strategy's shared
/// guard passes on, so the result bounds any allocation that gives the attainable demand. A block still infeasible
/// or unsolved counts its mechanical power Fx v only (losses >= 0).
[[nodiscard]] BoundResult energy_bound(const VehicleSetup& vehicle, const DemandTrace& trace,
                                       const BoundOptions& options = {});

}  // namespace ev4wd::optref
