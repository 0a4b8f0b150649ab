// Cyclone return codes turned into messages. Setup code throws DdsError; control-path code returns dds_return_t
// and never throws (see docs/dds.md, "Errors").
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace ev4wd::dds {

/// Thrown only while creating entities (setup). Carries the Cyclone return code.
class DdsError : public std::runtime_error {
 public:
  DdsError(std::string_view what, dds_return_t rc);
  [[nodiscard]] dds_return_t code() const noexcept { return code_; }

 private:
  dds_return_t code_;
};

/// "what: DDS_RETCODE_xxx (rc)". Allocates: for logs and setup, not for the control loop.
std::string error_message(std::string_view what, dds_return_t rc);

/// Cyclone's static name of a return code (no allocation; safe in the control path).
inline const char* retcode_name(dds_return_t rc) noexcept {
  return dds_strretcode(rc);
}

/// Setup helper: returns `rc_or_handle` if it is >= 0, throws DdsError otherwise.
inline dds_return_t check(dds_return_t rc_or_handle, std::string_view what) {
  if (rc_or_handle < 0) {
    throw DdsError(what, rc_or_handle);
  }
  return rc_or_handle;
}

}  // namespace ev4wd::dds
