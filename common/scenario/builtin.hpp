// The built-in maneuvers (builtin.cpp), for load_maneuver: the library's own header, not its interface.
#pragma once

#include <optional>
#include <string_view>

#include "scenario/maneuver.hpp"

namespace ev4wd {

/// The built-in maneuver `name` (one of builtin_maneuver_names()), or nothing.
std::optional<Maneuver> builtin_maneuver(std::string_view name);

}  // namespace ev4wd
