// The curves maneuvers are made of: piecewise-linear functions of time and half-cosine lane paths.
#include "scenario/maneuver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace ev4wd {

PiecewiseLinear::PiecewiseLinear(std::vector<double> x, std::vector<double> y) : x_(std::move(x)), y_(std::move(y)) {
  if (x_.size() != y_.size() || x_.empty()) {
    throw std::invalid_argument("piecewise-linear profile needs equally many x and y values, at least one");
  }
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (!std::isfinite(x_[i]) || !std::isfinite(y_[i])) {
      throw std::invalid_argument("piecewise-linear profile: non-finite value at breakpoint " + std::to_string(i));
    }
    if (i > 0 && !(x_[i] > x_[i - 1])) {
      throw std::invalid_argument("piecewise-linear profile: x not strictly increasing at breakpoint " +
                                  std::to_string(i));
    }
  }
}

std::size_t PiecewiseLinear::segment(double x) const {
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const auto i = static_cast<std::size_t>(it - x_.begin());
  return i == 0 ? 0 : i - 1;
}

double PiecewiseLinear::value(double x) const {
  if (x_.empty()) {
    return 0.0;
  }
  if (x <= x_.front()) {
    return y_.front();
  }
  if (x >= x_.back()) {
    return y_.back();
  }
  const std::size_t i = segment(x);
  const double t = (x - x_[i]) / (x_[i + 1] - x_[i]);
  return y_[i] + t * (y_[i + 1] - y_[i]);
}

double PiecewiseLinear::slope(double x) const {
  if (x_.size() < 2 || x < x_.front() || x >= x_.back()) {
    return 0.0;
  }
  const std::size_t i = segment(x);
  return (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
}

double PiecewiseLinear::integral(double x0, double x1) const {
  // Exact for a piecewise-linear function: trapezoids between x0, the breakpoints inside, and x1.
  if (x1 <= x0 || x_.empty()) {
    return 0.0;
  }
  double sum = 0.0;
  double a = x0;
  for (double b : x_) {
    if (b <= a) {
      continue;
    }
    if (b >= x1) {
      break;
    }
    sum += 0.5 * (value(a) + value(b)) * (b - a);
    a = b;
  }
  sum += 0.5 * (value(a) + value(x1)) * (x1 - a);
  return sum;
}

double LanePath::y_m(double x_m) const {
  double y = 0.0;
  for (const LaneTransition& tr : transitions) {
    if (x_m <= tr.x_start_m) {
      return y;
    }
    if (x_m < tr.x_start_m + tr.length_m) {
      return y + 0.5 * (tr.to_offset_m - y) * (1.0 - std::cos(kPi * (x_m - tr.x_start_m) / tr.length_m));
    }
    y = tr.to_offset_m;
  }
  return y;
}

LanePath LanePath::single(double x_start_m, double length_m, double offset_m) {
  LanePath p;
  p.transitions.push_back(LaneTransition{x_start_m, length_m, offset_m});
  return p;
}

void LanePath::validate(const std::string& source) const {
  double end = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    const LaneTransition& tr = transitions[i];
    const std::string where = source + ": path.transitions[" + std::to_string(i) + "]: ";
    if (!std::isfinite(tr.x_start_m) || !std::isfinite(tr.length_m) || !std::isfinite(tr.to_offset_m)) {
      throw std::invalid_argument(where + "values must be finite");
    }
    if (!(tr.length_m > 0.0)) {
      throw std::invalid_argument(where + "length_m must be > 0 (got " + std::to_string(tr.length_m) + ")");
    }
    if (tr.x_start_m < end) {
      throw std::invalid_argument(where + "starts at x_start_m " + std::to_string(tr.x_start_m) +
                                  " before the previous transition ends at " + std::to_string(end));
    }
    end = tr.x_start_m + tr.length_m;
  }
}

}  // namespace ev4wd
