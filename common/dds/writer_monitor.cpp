#include "dds/writer_monitor.hpp"

#include <algorithm>
#include <cstring>

#include "dds/error.hpp"

namespace ev4wd::dds {

namespace {
struct ListenerOwner {
  dds_listener_t* listener;
  ListenerOwner() : listener(dds_create_listener(nullptr)) {}
  ~ListenerOwner() { dds_delete_listener(listener); }
  ListenerOwner(const ListenerOwner&) = delete;
  ListenerOwner& operator=(const ListenerOwner&) = delete;
};
}  // namespace

WriterMonitor::WriterMonitor(const Entity& reader, dds_on_data_available_fn on_data_available, void* arg)
    : reader_(reader.handle()) {
  ListenerOwner l;
  dds_lset_liveliness_changed_arg(l.listener, &WriterMonitor::on_liveliness_changed, this, true);
  dds_lset_subscription_matched_arg(l.listener, &WriterMonitor::on_subscription_matched, this, true);
  if (on_data_available != nullptr) {
    dds_lset_data_available_arg(l.listener, on_data_available, arg, true);
  }
  check(dds_set_listener(reader_, l.listener), "dds_set_listener (WriterMonitor)");
  // Take (and so reset) the statuses that changed before the listener was set: a status left "changed" and never
  // read can keep Cyclone from calling the listener on its next change (seen: a wheel's lease expiry never reported
  // to a reader that had matched the wheel before its listener was installed).
  dds_liveliness_changed_status_t lc{};
  dds_subscription_matched_status_t sm{};
  static_cast<void>(dds_get_liveliness_changed_status(reader_, &lc));
  static_cast<void>(dds_get_subscription_matched_status(reader_, &sm));
  // Writers matched before the listener was set: seed the table from the current matches. Their liveliness
  // is unknown until the next change; a matched writer has been alive recently, so count it alive.
  std::array<dds_instance_handle_t, kMaxWriters> handles{};
  const dds_return_t n = dds_get_matched_publications(reader_, handles.data(), handles.size());
  std::lock_guard lock(mutex_);
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, static_cast<dds_return_t>(kMaxWriters)); ++i) {
    if (WriterInfo* w = find_or_add(handles[static_cast<std::size_t>(i)]); w != nullptr && !w->matched) {
      w->matched = true;
      w->alive = true;
      w->changed_ns = dds_time();
      resolve_identity(reader_, *w);
    }
  }
}

WriterMonitor::~WriterMonitor() {
  static_cast<void>(dds_set_listener(reader_, nullptr));
}

WriterInfo* WriterMonitor::find_or_add(dds_instance_handle_t handle) noexcept {
  for (std::size_t i = 0; i < count_; ++i) {
    if (writers_[i].publication_handle == handle) {
      return &writers_[i];
    }
  }
  // Reuse the slot of a writer that has gone (unmatched), else append.
  for (std::size_t i = 0; i < count_; ++i) {
    if (!writers_[i].matched && !writers_[i].alive) {
      writers_[i] = WriterInfo{};
      writers_[i].publication_handle = handle;
      return &writers_[i];
    }
  }
  if (count_ == kMaxWriters) {
    overflowed_.fetch_add(1, std::memory_order_relaxed);
    return nullptr;
  }
  writers_[count_] = WriterInfo{};
  writers_[count_].publication_handle = handle;
  return &writers_[count_++];
}

void WriterMonitor::resolve_identity(dds_entity_t reader, WriterInfo& info) noexcept {
  // Runs at discovery time (listener thread), not in the control loop: the allocation here is fine.
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, info.publication_handle);
  if (ep == nullptr) {
    return;
  }
  void* value = nullptr;
  size_t size = 0;
  if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &value, &size) && value != nullptr) {
    const std::size_t n = std::min(size, WriterInfo::kIdentityCapacity - 1);
    std::memcpy(info.identity.data(), value, n);
    info.identity[n] = '\0';
    dds_free(value);
  }
  dds_builtintopic_free_endpoint(ep);
}

template <typename F>
void WriterMonitor::update(dds_instance_handle_t handle, F&& change) {
  std::lock_guard lock(mutex_);
  WriterInfo* w = find_or_add(handle);
  if (w == nullptr) {
    return;
  }
  change(*w);
  w->changed_ns = dds_time();
  generation_.fetch_add(1, std::memory_order_release);
}

void WriterMonitor::on_liveliness_changed(dds_entity_t reader, dds_liveliness_changed_status_t status, void* arg) {
  auto* self = static_cast<WriterMonitor*>(arg);
  self->update(status.last_publication_handle, [&](WriterInfo& w) {
    if (status.alive_count_change > 0) {
      w.alive = true;  // matched and alive, or alive again after a lapse
      w.matched = true;
    } else if (status.alive_count_change < 0) {
      w.alive = false;  // lease expired (not_alive_count_change > 0) or writer gone
    }
    if (w.identity[0] == '\0') {
      self->resolve_identity(reader, w);
    }
  });
}

void WriterMonitor::on_subscription_matched(dds_entity_t reader, dds_subscription_matched_status_t status, void* arg) {
  auto* self = static_cast<WriterMonitor*>(arg);
  self->update(status.last_publication_handle, [&](WriterInfo& w) {
    if (status.current_count_change > 0) {
      w.matched = true;
      if (w.identity[0] == '\0') {
        self->resolve_identity(reader, w);
      }
    } else if (status.current_count_change < 0) {
      w.matched = false;
      w.alive = false;
    }
  });
}

bool WriterMonitor::is_alive(std::string_view identity) const noexcept {
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < count_; ++i) {
    if (writers_[i].alive && writers_[i].identity_view() == identity) {
      return true;
    }
  }
  return false;
}

uint32_t WriterMonitor::alive_mask(std::span<const std::string_view> identities) const noexcept {
  std::lock_guard lock(mutex_);
  uint32_t mask = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    if (!writers_[i].alive) {
      continue;
    }
    for (std::size_t k = 0; k < identities.size() && k < 32; ++k) {
      if (writers_[i].identity_view() == identities[k]) {
        mask |= 1U << k;
      }
    }
  }
  return mask;
}

std::size_t WriterMonitor::alive_count() const noexcept {
  std::lock_guard lock(mutex_);
  return static_cast<std::size_t>(std::count_if(writers_.begin(),
                                                writers_.begin() + static_cast<std::ptrdiff_t>(count_),
                                                [](const WriterInfo& w) { return w.alive; }));
}

std::size_t WriterMonitor::snapshot(std::span<WriterInfo> out) const noexcept {
  std::lock_guard lock(mutex_);
  const std::size_t n = std::min(out.size(), count_);
  std::copy_n(writers_.begin(), n, out.begin());
  return n;
}

}  // namespace ev4wd::dds
