// Basic vocabulary shared by every ev4wd component.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>

namespace ev4wd {

/// Wheels are indexed 0..3 = front left, front right, rear left, rear right (models.md).
inline constexpr std::size_t kWheels = 4;
enum class WheelId : int { kFrontLeft = 0, kFrontRight = 1, kRearLeft = 2, kRearRight = 3 };

template <typename T>
using PerWheel = std::array<T, kWheels>;

inline constexpr std::array<std::string_view, kWheels> kWheelNames{"fl", "fr", "rl", "rr"};

inline constexpr bool is_front(std::size_t wheel) {
  return wheel < 2;
}
inline constexpr bool is_left(std::size_t wheel) {
  return wheel % 2 == 0;
}

inline constexpr double kGravity_m_s2 = 9.80665;
inline constexpr double kPi = 3.14159265358979323846;

inline bool all_finite(double v) {
  return std::isfinite(v);
}
template <typename... Ts>
bool all_finite(double v, Ts... rest) {
  return std::isfinite(v) && all_finite(rest...);
}

/// Smooth sign: tanh(x / width). Used where a physical sign() would make an ODE non-Lipschitz at zero.
inline double smooth_sign(double x, double width) {
  return std::tanh(x / width);
}

}  // namespace ev4wd
