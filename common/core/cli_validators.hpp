// Command-line validators shared by the tools and the services (CLI11). Each refuses a value with a short message
// naming what is expected and what was given; CLI11 prefixes the option's name. (CLI11's own NonNegativeNumber
// prints its upper bound, the largest double, with all its digits, and lets NaN through.)
#pragma once

#include <CLI/CLI.hpp>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <string>

namespace ev4wd::cli {

/// A duration in seconds: a finite number >= 0.
inline CLI::Validator non_negative_seconds() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        char* end = nullptr;
        const double s = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(s) || s < 0.0) {
          return "must be a finite number of seconds >= 0 (got '" + text + "')";
        }
        return {};
      },
      "SECONDS>=0");
}

/// An integer >= 1 that fits an int.
inline CLI::Validator positive_integer() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long n = std::strtol(text.c_str(), &end, 10);
        if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || n < 1 || n > INT_MAX) {
          return "must be an integer >= 1 (got '" + text + "')";
        }
        return {};
      },
      "INT>=1");
}

}  // namespace ev4wd::cli
