// Real time: the allocator's wait, at a tick, for the wheel states of that tick. A tick allocates over the states
// the wheels published at the same tick; they arrive a little after it, so the allocator waits for them, bounded
// (--input-wait-us after the tick is due): a wheel that is late is allocated with its previous state, never waited
// for beyond the bound. The wait is released from the service's lock while it blocks: the heartbeat thread
// (SCHED_OTHER) reads the step under it, and a SCHED_FIFO loop that re-locked at once would keep it out (with
// --wake states the launcher saw the allocator as hung). No allocation.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>

#include "dds/all.hpp"
#include "runtime/shell.hpp"
#include "runtime/ticks.hpp"

namespace ev4wd::svc {

/// Under `lock` (held on entry and on return): `missing()` takes what arrived and returns the wheels expected whose
/// state of the tick is not in yet (0: complete). While some are missing and `now()` is before `wait_end_ns`, the
/// lock is released around `block(left_ns)`, which waits up to left_ns for more (a waitset on the WheelState reader).
/// Returns true if complete, false if the wait was given up at `wait_end_ns` (the tick is incomplete).
template <typename Lock, typename Missing, typename Block, typename Clock>
bool wait_for_tick_states(Lock& lock, std::int64_t wait_end_ns, Missing&& missing, Block&& block, Clock&& now) {
  for (;;) {
    if (missing() == 0) {
      return true;
    }
    const std::int64_t left_ns = wait_end_ns - now();
    if (left_ns <= 0) {
      return false;
    }
    lock.unlock();
    block(left_ns);
    lock.lock();
  }
}

/// What starts the allocator's real-time tick, and its wait for the tick's states over a waitset on the WheelState
/// reader, up to `input_wait_us` after the tick is due.
class TickWait {
 public:
  /// kTimer: the tick's timer, then the wait for the tick's four WheelStates; kStates: the fourth WheelState itself
  /// (no timer). A tick's states cannot exist before its tick, so with kStates the loop never runs ahead of the
  /// wheels.
  enum class Wake { kTimer, kStates };

  TickWait(const dds::Participant& participant, const dds::Reader<ev4wd_WheelState>& state_reader, Wake wake_mode,
           double input_wait_us)
      : wake_(wake_mode),
        input_wait_ns_(static_cast<std::int64_t>(input_wait_us * 1e3)),
        ws_(participant),
        cond_(state_reader, DDS_ANY_STATE) {
    ws_.attach(cond_, 1);
  }

  /// The wake-up for tick k: with kTimer, sleeps until it is due. Returns when it woke.
  std::int64_t wake(std::uint64_t k, LoopTicks& ticks) const {
    if (wake_ == Wake::kTimer) {
      ticks.sleep_until(k);
    }
    return now_ns();
  }

  /// Under `lock`: wait_for_tick_states until `missing()` is 0 or input_wait_us after tick k is due. With kStates it
  /// never returns before the tick is due (when no wheel is expected, e.g. every liveliness lapsed at once, the wait
  /// ends at once): paced by the timer then. Returns true if the tick's states are complete.
  template <typename Missing>
  bool states(std::unique_lock<std::mutex>& lock, std::uint64_t k, LoopTicks& ticks, Missing&& missing) {
    const bool complete = wait_for_tick_states(
        lock, ticks.timer().due_ns(k) + input_wait_ns_, missing,
        [&](std::int64_t left_ns) { ws_.wait(triggered_, left_ns); }, [] { return now_ns(); });
    if (wake_ == Wake::kStates && now_ns() < ticks.timer().due_ns(k)) {
      lock.unlock();
      ticks.sleep_until(k);
      lock.lock();
    }
    return complete;
  }

 private:
  Wake wake_;
  std::int64_t input_wait_ns_;
  dds::WaitSet ws_;
  dds::ReadCondition cond_;
  std::array<dds_attach_t, 1> triggered_{};
};

}  // namespace ev4wd::svc
