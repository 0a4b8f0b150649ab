// The vehicle plant, our stand-in for CarSim: planar chassis (seed 000 eq. 1 in full, no small-angle
// simplification), four wheel-spin states (seed 000 eq. 5: J dw/dt = T - R Fx), Magic Formula tires with combined
// slip, quasi-static longitudinal and lateral load transfer, rolling resistance and aerodynamic drag.
//
// Integration at the control step: the stiff wheel-spin mode by a linearly implicit Euler step (stable down to
// standstill), the chassis explicitly; every power term is evaluated with the forces actually applied and the
// step's mid-point velocities, so the energy bookkeeping matches the discrete dynamics (see docs/physics.md).
#pragma once

#include "core/types.hpp"
#include "model/tire.hpp"
#include "model/vehicle_params.hpp"

namespace ev4wd {

struct VehicleState {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  double vx_m_s = 0.0;  ///< body frame
  double vy_m_s = 0.0;
  double yaw_rate_rad_s = 0.0;
  PerWheel<double> omega_rad_s{};
  double ax_m_s2 = 0.0;  ///< body-frame accelerations, filtered (drive the load transfer)
  double ay_m_s2 = 0.0;
};

struct VehicleInput {
  PerWheel<double> torque_nm{};  ///< mean drive torque of each wheel over the step
  double steer_rad = 0.0;        ///< road-wheel angle of both front wheels
  double mu = 1.0;               ///< road adhesion (scales the tire peaks)
};

/// Per-wheel tire quantities at the start of a step.
struct WheelContact {
  PerWheel<double> fz_n{};
  PerWheel<double> fx_n{};
  PerWheel<double> fy_n{};
  PerWheel<double> kappa{};
  PerWheel<double> alpha_rad{};
  PerWheel<double> v_long_m_s{};
  PerWheel<double> v_lat_m_s{};
};

struct VehicleStepResult {
  VehicleState next;
  WheelContact contact;        ///< at the start of the step (forces as applied)
  double e_drive_j = 0.0;      ///< work of the drive torques on the wheels
  double e_slip_long_j = 0.0;  ///< tire slip losses (seed 001 eqs. 44-45)
  double e_slip_lat_j = 0.0;
  double e_drag_j = 0.0;
  double e_rolling_j = 0.0;
};

class VehiclePlant {
 public:
  explicit VehiclePlant(const VehicleParams& p);

  [[nodiscard]] const VehicleParams& params() const { return p_; }

  /// A state rolling straight at vx with free-rolling wheels.
  [[nodiscard]] VehicleState rolling_state(double vx_m_s) const;

  /// Vertical loads with quasi-static load transfer for the given accelerations.
  [[nodiscard]] PerWheel<double> vertical_loads_n(double ax_m_s2, double ay_m_s2) const;

  /// Tire slip and forces for a state (no integration).
  [[nodiscard]] WheelContact contact(const VehicleState& s, double steer_rad, double mu) const;

  /// Advance one step of length ts_s.
  [[nodiscard]] VehicleStepResult step(const VehicleState& s, const VehicleInput& in, double ts_s) const;

  /// Kinetic energy of chassis and wheels.
  [[nodiscard]] double kinetic_energy_j(const VehicleState& s) const;

  /// Aerodynamic drag force along x (positive opposes forward motion).
  [[nodiscard]] double drag_force_n(double vx_m_s) const;

 private:
  VehicleParams p_;
  MagicFormulaTire tire_;
};

}  // namespace ev4wd
