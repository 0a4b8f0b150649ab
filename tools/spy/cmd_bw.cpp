// ev4wd-spy bw [TOPIC]: per topic and interval, the bytes per second the spy receives (serialized sizes with
// their 4-byte encapsulation header, without RTPS headers) and the sample sizes, as `ros2 topic bw`.
#include "commands.hpp"
#include "rate.hpp"

namespace ev4wd::spy {

int run_bw(int argc, char** argv) {
  return run_meter(argc, argv, true);
}

}  // namespace ev4wd::spy
