// Clean shutdown on SIGTERM / SIGINT: the handler only sets a flag (async-signal-safe); the service's loop
// checks it (waitset loops: use a bounded wait timeout, e.g. 100 ms) and returns, so every RAII owner deletes
// its entities and peers see the service leave at once (instead of after the 10 s participant lease).
#pragma once

#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

namespace ev4wd::dds {

class ShutdownSignal {
 public:
  /// Installs the handlers (process-wide; create one, in main).
  ShutdownSignal() {
    std::signal(SIGTERM, &ShutdownSignal::on_signal);
    std::signal(SIGINT, &ShutdownSignal::on_signal);
  }
  ShutdownSignal(const ShutdownSignal&) = delete;
  ShutdownSignal& operator=(const ShutdownSignal&) = delete;

  [[nodiscard]] static bool requested() noexcept { return flag().load(std::memory_order_relaxed); }
  static void request() noexcept { flag().store(true, std::memory_order_relaxed); }

  /// Sleeps up to `bound` in small slices; returns true as soon as shutdown was requested.
  static bool wait_for(std::chrono::milliseconds bound,
                       std::chrono::milliseconds slice = std::chrono::milliseconds(10)) {
    const auto end = std::chrono::steady_clock::now() + bound;
    while (!requested() && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(slice);
    }
    return requested();
  }

 private:
  static std::atomic<bool>& flag() noexcept {
    static std::atomic<bool> f{false};
    static_assert(std::atomic<bool>::is_always_lock_free, "used from a signal handler");
    return f;
  }
  static void on_signal(int) { request(); }
};

}  // namespace ev4wd::dds
