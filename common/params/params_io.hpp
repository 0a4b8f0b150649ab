// Vehicle parameter files (YAML, deploy/params/*.yaml). Validated on load: a bad file stops with an error that
// names the file and the field. Unknown keys are errors too (a typo must not silently fall back to a default).
#pragma once

#include <string>
#include <string_view>

#include "model/vehicle_params.hpp"

namespace ev4wd {

/// Parse a parameter file's text; `source` names it in error messages. Throws std::runtime_error.
VehicleParams parse_vehicle_params(std::string_view yaml_text, std::string_view source);

/// Load and validate a parameter file. Throws std::runtime_error naming the file and field.
VehicleParams load_vehicle_params(const std::string& path);

/// A preset name (vehicle-a, vehicle-b) or a file path.
VehicleParams vehicle_from_name_or_file(const std::string& name_or_path);

}  // namespace ev4wd
