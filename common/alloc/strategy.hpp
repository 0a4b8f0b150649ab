// The allocation-strategy interface: one interface, many strategies, chosen by name (DESIGN.md).
// A strategy turns the demanded total longitudinal force and yaw moment into four wheel commands. It never throws
// from allocate() and never emits NaN: bad input is rejected with a status and the last safe command is held.
// It always reports how much force and moment it could not allocate (PX4 control-allocator style).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "control/wheel_unit.hpp"
#include "core/types.hpp"
#include "effectiveness/demand_cut.hpp"
#include "model/pmsm.hpp"
#include "model/vehicle_params.hpp"

namespace ev4wd {

/// What the allocator knows of each wheel at the start of a step.
struct WheelFeedback {
  double i_d_a = 0.0;  ///< measured stator currents
  double i_q_a = 0.0;
  double omega_rad_s = 0.0;
  double torque_nm = 0.0;  ///< mean torque of the last step
  TorqueLimits limits;     ///< at the present speed
  bool alive = true;       ///< false: the wheel is lost; allocate over the others
  /// The drive reports its torque stuck (wheel_health::kTorqueStuck): it gives torque_nm whatever it is told. The
  /// shared guard allocates it as a known disturbance: its force and moment are subtracted from the demand and the
  /// others allocated for the rest (docs/faults.md).
  bool torque_fixed = false;
};

struct AllocationInput {
  std::uint64_t step = 0;
  double t_s = 0.0;
  double fx_demand_n = 0.0;
  double mz_demand_nm = 0.0;
  double vx_m_s = 0.0;
  double vy_m_s = 0.0;
  double yaw_rate_rad_s = 0.0;
  double steer_rad = 0.0;
  double mu = 1.0;
  PerWheel<double> fz_n{};  ///< vertical loads (estimated or measured)
  PerWheel<double> fy_n{};  ///< lateral tire forces (measured at the end of the previous step; seed 001 eq. 24)
  PerWheel<WheelFeedback> wheels{};
  /// Set by the shared guard (AllocationStrategy::allocate) when it cut the demand to what the drives can give:
  /// the demand then lies on the edge of the attainable set, and a strategy that trades Fx against Mz keeps Mz.
  bool demand_saturated = false;
};

/// Status bits of an allocation.
namespace alloc_status {
inline constexpr std::uint32_t kOk = 0;
inline constexpr std::uint32_t kInputRejected = 1U << 0;  ///< non-finite input: last safe command held
/// The demand was outside what the wheels can give: the alive wheels' drive torque limits (set by the shared guard
/// for every strategy), or a stricter limit the strategy itself models (tire adhesion, seed 001's eq. 24/27 box).
inline constexpr std::uint32_t kSaturated = 1U << 1;
inline constexpr std::uint32_t kFallback = 1U << 2;       ///< solver failed: the static split was used
inline constexpr std::uint32_t kInaccurate = 1U << 3;     ///< solver stopped before full accuracy
inline constexpr std::uint32_t kNoWheels = 1U << 4;       ///< no wheel alive
inline constexpr std::uint32_t kReinitialised = 1U << 5;  ///< warm start discarded (strategy-specific)
inline constexpr std::uint32_t kLowSpeedFallback = 1U << 6;
inline constexpr std::uint32_t kNoInputs = 1U << 7;  ///< distributed, real time: no vehicle state / demand yet, 0 N m
/// Distributed, real time: the allocation is degraded: over fewer than four wheels, or with a drive that reports a
/// fault (torque stuck, derated). With kSaturated it tells motion to govern its speed reference (docs/faults.md).
inline constexpr std::uint32_t kDegraded = 1U << 8;
}  // namespace alloc_status

struct AllocationOutput {
  PerWheel<WheelCommandIn> commands{};
  PerWheel<double> torque_planned_nm{};  ///< the torque each wheel is expected to give
  double fx_unallocated_n = 0.0;
  double mz_unallocated_nm = 0.0;
  std::uint32_t status = alloc_status::kOk;
  double solve_time_us = 0.0;  ///< 0 for strategies that do not solve
  bool solved = false;         ///< a solver ran in this step (only such steps enter solve-time stats)
  int iterations = 0;
  PerWheel<bool> saturated{};
};

struct StrategyContext {
  VehicleParams vehicle;
  double ts_s = 1e-3;
  std::string map_path{};  ///< optimal-allocation map file (optref) for strategies that use one (map-opt)
  /// Numeric strategy options by name, e.g. "mpc.horizon" (ev4wd-sim --option mpc.horizon=6). A strategy refuses
  /// every key it does not know (check_options), also one meant for another strategy.
  std::map<std::string, double> options{};
};

/// The option `key` of ctx, or `fallback` if not given.
double option_or(const StrategyContext& ctx, const std::string& key, double fallback);
/// Throws std::invalid_argument, naming `strategy`, the key and the keys in `known`, if ctx has an option that is
/// not in `known`, or naming the key if its value is not finite. Every strategy calls it at construction.
void check_options(const StrategyContext& ctx, std::string_view strategy, const std::vector<std::string>& known);

class AllocationStrategy {
 public:
  virtual ~AllocationStrategy() = default;
  /// The vehicle's wheel radius and track define the attainable set that allocate() checks every demand against.
  explicit AllocationStrategy(const VehicleParams& vehicle)
      : eq7_wheel_radius_m_(vehicle.wheel_radius_m), eq7_track_m_(vehicle.track_m) {}
  AllocationStrategy(const AllocationStrategy&) = delete;
  AllocationStrategy& operator=(const AllocationStrategy&) = delete;

  [[nodiscard]] virtual std::string_view name() const = 0;

  /// One allocation; the same guard and the same saturation rule for every strategy (the strategy's work is
  /// allocate_checked()). Input with a non-finite field is rejected: the last accepted output is held with
  /// kInputRejected. A demand outside what the alive wheels' torque limits can give (attainable_demand(), eq. 7)
  /// is flagged kSaturated and reduced to the attainable one, the yaw moment first, before the strategy sees it;
  /// the unallocated Fx / Mz returned are against the demand as it came. The cut follows the degraded-mode policy
  /// (set_degraded_policy). A wheel with torque_fixed is a known disturbance: its eq. 7 force and moment are
  /// subtracted from the demand first, the strategy allocates the rest over the other alive wheels, and the fixed
  /// wheel's planned torque is its own. An output with a non-finite command or
  /// planned torque is never passed on: the last accepted output is held with kFallback. Never throws, never
  /// allocates.
  AllocationOutput allocate(const AllocationInput& in) noexcept;

  /// Which part of a demand the wheels cannot meet is given up first (default: the yaw moment is kept first).
  void set_degraded_policy(DegradedPolicy policy) { policy_ = policy; }
  [[nodiscard]] DegradedPolicy degraded_policy() const { return policy_; }

  /// Forget warm starts and filters (new run); the held output becomes zero torque.
  void reset();

  /// Whether allocate() spends time in a solver (solve_time_us meaningful).
  [[nodiscard]] virtual bool solves() const { return false; }
  /// Strategy-specific run statistics (name, value) for summary.json's "strategy_diagnostics" (call at the end).
  [[nodiscard]] virtual std::vector<std::pair<std::string, double>> diagnostics() const { return {}; }
  /// Debug option: append every QP this strategy solves to `path` (docs/qp-solver.md, QP dump format) so a run can
  /// be replayed in another solver. File I/O in the loop: not for real-time use. Throws std::runtime_error if the
  /// file cannot be opened, std::invalid_argument if the strategy solves no QPs.
  virtual void record_qps(const std::string& path);

 protected:
  /// The strategy's allocation, for finite input. noexcept: failures are reported in the status.
  virtual AllocationOutput allocate_checked(const AllocationInput& in) noexcept = 0;
  /// The strategy's part of reset().
  virtual void on_reset() = 0;

 private:
  AllocationOutput held_;
  double eq7_wheel_radius_m_;
  double eq7_track_m_;
  DegradedPolicy policy_ = DegradedPolicy::kMzFirst;
};

using StrategyFactory = std::unique_ptr<AllocationStrategy> (*)(const StrategyContext&);

/// Registered strategy names.
std::vector<std::string> strategy_names();

/// Make a strategy by name. Throws std::invalid_argument for an unknown name (at setup, never in the loop).
std::unique_ptr<AllocationStrategy> make_strategy(std::string_view name, const StrategyContext& ctx);

/// True if any input field is non-finite.
bool input_has_non_finite(const AllocationInput& in);

}  // namespace ev4wd
