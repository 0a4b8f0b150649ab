#include "dds/log_sink.hpp"

#include <dds/dds.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <ctime>
#include <string_view>

namespace ev4wd::dds {

namespace {

std::atomic<std::uint64_t> g_messages{0};
std::atomic<std::uint64_t> g_suppressed{0};
std::atomic<std::int64_t> g_last_ns{-2'000'000'000};
std::atomic<bool> g_installed{false};

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Called on Cyclone's threads: no allocation beyond spdlog's own, never blocks on our locks.
void on_log(void* /*arg*/, const dds_log_data_t* data) {
  if (data == nullptr || data->message == nullptr) {
    return;
  }
  g_messages.fetch_add(1, std::memory_order_relaxed);
  const std::int64_t now = monotonic_ns();
  std::int64_t last = g_last_ns.load(std::memory_order_relaxed);
  if (now - last < 1'000'000'000 || !g_last_ns.compare_exchange_strong(last, now)) {
    g_suppressed.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  std::string_view text(data->message, data->size);
  if (data->hdrsize < text.size()) {
    text.remove_prefix(data->hdrsize);
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  const std::uint64_t suppressed = g_suppressed.load(std::memory_order_relaxed);
  const bool error = (data->priority & (DDS_LC_ERROR | DDS_LC_FATAL)) != 0;
  if (error) {
    spdlog::error("Cyclone DDS: {} ({} Cyclone messages suppressed so far)", text, suppressed);
  } else {
    spdlog::warn("Cyclone DDS: {} ({} Cyclone messages suppressed so far)", text, suppressed);
  }
}

}  // namespace

void route_cyclone_log() {
  if (!g_installed.exchange(true)) {
    dds_set_log_sink(&on_log, nullptr);
  }
}

CycloneLogCounts cyclone_log_counts() noexcept {
  return {g_messages.load(), g_suppressed.load()};
}

}  // namespace ev4wd::dds
