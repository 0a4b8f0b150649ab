#include "dds/error.hpp"

#include <string>

namespace ev4wd::dds {

std::string error_message(std::string_view what, dds_return_t rc) {
  std::string msg(what);
  msg += ": ";
  msg += dds_strretcode(rc);
  msg += " (";
  msg += std::to_string(rc);
  msg += ")";
  return msg;
}

DdsError::DdsError(std::string_view what, dds_return_t rc) : std::runtime_error(error_message(what, rc)), code_(rc) {}

}  // namespace ev4wd::dds
