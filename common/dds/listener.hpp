// Owner of a dds_listener_t, for services woken by on_data_available (the fastest wake-up measured, see
// docs/dds.md). Readers that also need writer liveliness use WriterMonitor, which takes the callback instead.
#pragma once

#include <dds/dds.h>

#include "dds/entity.hpp"
#include "dds/error.hpp"

namespace ev4wd::dds {

class DataListener {
 public:
  DataListener(dds_on_data_available_fn callback, void* arg) : listener_(dds_create_listener(nullptr)) {
    dds_lset_data_available_arg(listener_, callback, arg, true);
  }
  ~DataListener() { dds_delete_listener(listener_); }
  DataListener(const DataListener&) = delete;
  DataListener& operator=(const DataListener&) = delete;

  /// Installs the callback on `reader`; it then runs on Cyclone's receive thread for every arriving sample.
  void attach(const Entity& reader) const { check(dds_set_listener(reader.handle(), listener_), "dds_set_listener"); }
  /// Removes any listener from `reader` (waits for a callback in progress).
  static dds_return_t detach(const Entity& reader) noexcept { return dds_set_listener(reader.handle(), nullptr); }

 private:
  dds_listener_t* listener_;
};

}  // namespace ev4wd::dds
