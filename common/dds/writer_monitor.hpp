// "Which writers (wheels) are alive": writer liveliness and matching seen from one reader.
//
// Each control-path writer has a 50 ms AUTOMATIC liveliness lease (qos.hpp) and names itself in USER_DATA
// ("wheel=fl"). A WriterMonitor installs a listener on a reader and keeps, per matched writer, whether it is
// alive. A kill -9'd process is reported lost after about one lease. This does not depend on instance states
// (which Cyclone 0.10 stops updating once a deadline was missed).
#pragma once

#include <dds/dds.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <string_view>

#include "dds/entity.hpp"

namespace ev4wd::dds {

struct WriterInfo {
  static constexpr std::size_t kIdentityCapacity = 32;
  dds_instance_handle_t publication_handle = 0;
  std::array<char, kIdentityCapacity> identity{};  // USER_DATA of the writer, NUL-terminated, truncated
  bool matched = false;
  bool alive = false;      // matched and its liveliness lease not expired
  int64_t changed_ns = 0;  // dds_time() of the last change

  [[nodiscard]] std::string_view identity_view() const noexcept { return {identity.data()}; }
};

class WriterMonitor {
 public:
  /// At most this many writers are tracked (fixed table, no allocation after construction). Overflow policy:
  /// further writers are ignored and counted in overflowed().
  static constexpr std::size_t kMaxWriters = 32;

  /// Installs the listener on `reader`. A reader has one listener: pass `on_data_available` here if the
  /// service is woken by listener (it is called from Cyclone's receive thread with `arg`).
  explicit WriterMonitor(const Entity& reader, dds_on_data_available_fn on_data_available = nullptr,
                         void* arg = nullptr);
  /// Removes the listener (Cyclone waits for a callback in progress to finish).
  ~WriterMonitor();
  WriterMonitor(const WriterMonitor&) = delete;
  WriterMonitor& operator=(const WriterMonitor&) = delete;
  WriterMonitor(WriterMonitor&&) = delete;
  WriterMonitor& operator=(WriterMonitor&&) = delete;

  /// Control path (a short mutex, no allocation). True if a matched writer with this identity is alive.
  [[nodiscard]] bool is_alive(std::string_view identity) const noexcept;
  /// Bit i set if a writer named identities[i] is alive (e.g. identities = {"wheel=fl", ..., "wheel=rr"}).
  [[nodiscard]] uint32_t alive_mask(std::span<const std::string_view> identities) const noexcept;
  [[nodiscard]] std::size_t alive_count() const noexcept;
  /// Copies the table; returns the number of entries written.
  std::size_t snapshot(std::span<WriterInfo> out) const noexcept;
  /// Increments on every change: a loop can compare it instead of querying each step.
  [[nodiscard]] uint64_t generation() const noexcept { return generation_.load(std::memory_order_acquire); }
  [[nodiscard]] uint64_t overflowed() const noexcept { return overflowed_.load(std::memory_order_relaxed); }

 private:
  static void on_liveliness_changed(dds_entity_t reader, dds_liveliness_changed_status_t status, void* arg);
  static void on_subscription_matched(dds_entity_t reader, dds_subscription_matched_status_t status, void* arg);
  WriterInfo* find_or_add(dds_instance_handle_t handle) noexcept;  // caller holds mutex_
  /// Under the lock: `change` applied to the entry of `handle` (nothing if the table is full), then its time of
  /// change set and the generation moved on.
  template <typename F>
  void update(dds_instance_handle_t handle, F&& change);
  void resolve_identity(dds_entity_t reader, WriterInfo& info) noexcept;

  dds_entity_t reader_;
  mutable std::mutex mutex_;
  std::array<WriterInfo, kMaxWriters> writers_{};
  std::size_t count_ = 0;
  std::atomic<uint64_t> generation_{0};
  std::atomic<uint64_t> overflowed_{0};
};

}  // namespace ev4wd::dds
