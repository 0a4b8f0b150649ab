// The names of an enum's values as one table: name_of() for printing, parse_name() for reading a name back (options,
// files, the logs). The table reads as the list it is, and printing and parsing cannot disagree. No allocation.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace ev4wd {

template <typename E>
struct NamedValue {
  E value;
  std::string_view name;
};

/// The name of `value` in `table`, or `otherwise` if the table does not name it.
template <typename E, std::size_t N>
[[nodiscard]] constexpr std::string_view name_of(const std::array<NamedValue<E>, N>& table, E value,
                                                 std::string_view otherwise = {}) {
  for (const auto& e : table) {
    if (e.value == value) {
      return e.name;
    }
  }
  return otherwise;
}

/// The value that `name` names in `table`, if any.
template <typename E, std::size_t N>
[[nodiscard]] constexpr std::optional<E> parse_name(const std::array<NamedValue<E>, N>& table, std::string_view name) {
  for (const auto& e : table) {
    if (e.name == name) {
      return e.value;
    }
  }
  return std::nullopt;
}

}  // namespace ev4wd
