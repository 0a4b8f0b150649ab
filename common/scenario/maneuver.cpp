// A maneuver by name or by file: the built-ins (builtin.cpp), a CSV drive cycle (drive_cycle_csv.cpp) or a YAML
// maneuver file (maneuver_yaml.cpp).
#include "scenario/maneuver.hpp"

#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "scenario/builtin.hpp"

namespace ev4wd {

Maneuver load_maneuver(std::string_view name_or_file) {
  const std::string n(name_or_file);
  if (std::optional<Maneuver> m = builtin_maneuver(n)) {
    return *std::move(m);
  }
  const bool is_yaml = n.ends_with(".yaml") || n.ends_with(".yml");
  const bool looks_like_file = n.find('/') != std::string::npos || n.ends_with(".csv") || is_yaml;
  if (!looks_like_file) {
    std::string known;
    for (const auto& k : builtin_maneuver_names()) {
      known += (known.empty() ? "" : ", ") + k;
    }
    throw std::runtime_error("unknown scenario '" + n + "' (built-ins: " + known +
                             "; or a CSV drive-cycle file or a YAML maneuver file)");
  }
  std::ifstream f(n);
  if (!f) {
    throw std::runtime_error(n + (is_yaml ? ": cannot open maneuver file" : ": cannot open drive-cycle file"));
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return is_yaml ? parse_maneuver_yaml(ss.str(), n) : parse_drive_cycle_csv(ss.str(), n);
}

}  // namespace ev4wd
