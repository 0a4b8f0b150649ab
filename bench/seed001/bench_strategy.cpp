// The whole `mpca-slip` strategy step at an MPC sample (slip estimator + set_data + one C/GMRES update with
// kmax 4 + eq. 25 + the friction-circle clamp), as the simulator calls it, and a `twuo` step (QP) for comparison.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "alloc/mpca_slip.hpp"
#include "alloc/twuo.hpp"
#include "params/presets.hpp"

namespace {

using namespace ev4wd;

AllocationInput cornering_input(const VehicleParams& v) {
  AllocationInput in;
  in.vx_m_s = 80.0 / 3.6;
  in.mu = 0.85;
  in.fx_demand_n = 300.0;
  in.mz_demand_nm = 600.0;
  for (std::size_t w = 0; w < kWheels; ++w) {
    in.fz_n[w] = v.static_load_n(w);
    in.fy_n[w] = 0.3 * in.fz_n[w];
    in.wheels[w].omega_rad_s = in.vx_m_s / v.wheel_radius_m * 1.001;
    in.wheels[w].torque_nm = 0.25 * in.fx_demand_n * v.wheel_radius_m;
    in.wheels[w].limits = TorqueLimits{540.0, -540.0};
  }
  return in;
}

/// One strategy step per iteration on the cornering input, its yaw demand varying in time; `stride` control steps
/// between iterations.
template <typename Strategy>
void run_steps(benchmark::State& state, Strategy& s, const VehicleParams& v, std::uint64_t stride) {
  AllocationInput in = cornering_input(v);
  std::uint64_t k = 0;
  for (auto _ : state) {
    in.step = k;
    in.t_s = 1e-3 * static_cast<double>(k);
    in.mz_demand_nm = 600.0 + 200.0 * std::sin(in.t_s * 2.0);
    benchmark::DoNotOptimize(s.allocate(in));
    k += stride;
  }
}

// Every iteration is an MPC sample (step advanced by 10 control steps).
void BM_MpcaSlipStrategySample(benchmark::State& state) {
  const VehicleParams v = vehicle_b();
  MpcaSlipStrategy s(StrategyContext{v, 1e-3}, MpcaSlipStrategy::Mode::kCgmres);
  run_steps(state, s, v, 10);
}
BENCHMARK(BM_MpcaSlipStrategySample);

void BM_TwuoStrategyStep(benchmark::State& state) {
  const VehicleParams v = vehicle_b();
  TwuoStrategy s(StrategyContext{v, 1e-3});
  run_steps(state, s, v, 1);
}
BENCHMARK(BM_TwuoStrategyStep);

}  // namespace
