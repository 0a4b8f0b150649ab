// In-process write + take through Cyclone (local delivery, no network): the per-sample cost of the DDS layer
// itself, without any process wake-up. Private domain from the PID.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include "dds/all.hpp"

namespace {

using namespace ev4wd::dds;

template <typename T>
void BM_WriteTake(benchmark::State& state) {
  Participant participant(static_cast<dds_domainid_t>(200 + getpid() % 30));
  Topic<T> topic(participant, Clock::kLockstep);
  Reader<T> reader(participant, topic);
  Writer<T> writer(participant, topic, "wheel=fl");  // WheelState: a writer names its wheel (its partition, qos.hpp)
  T sample{};
  T received{};
  for (auto _ : state) {
    if (writer.write(sample) < 0 || reader.take_one(received) != 1) {
      state.SkipWithError("write/take failed");
      break;
    }
    benchmark::DoNotOptimize(received);
  }
}

BENCHMARK_TEMPLATE(BM_WriteTake, ev4wd_WheelCommand);
BENCHMARK_TEMPLATE(BM_WriteTake, ev4wd_WheelState);
BENCHMARK_TEMPLATE(BM_WriteTake, ev4wd_VehicleState);
BENCHMARK_TEMPLATE(BM_WriteTake, ev4wd_MotionDemand);

}  // namespace

BENCHMARK_MAIN();
