// ev4wd-spy hz [TOPIC]: per topic and interval, the sample rate at the spy, the inter-arrival times (mean, min,
// max, standard deviation) and the samples lost on the way to the spy (sequence gaps), as `ros2 topic hz`.
#include "commands.hpp"
#include "rate.hpp"

namespace ev4wd::spy {

int run_hz(int argc, char** argv) {
  return run_meter(argc, argv, false);
}

}  // namespace ev4wd::spy
