// The wake-up study: N processes pass one small fixed-size sample per control step, lockstep, and node 0 (the
// "plant") measures the round-trip time of every step. See docs/dds.md for the results and how to run them.
//
//   topology ring:    0 -> 1 -> ... -> N-1 -> 0                      (N hops per step)
//   topology vehicle: plant(0) -> motion(1) -> allocator(2) -> wheels(3..6, in parallel) -> plant(0),
//                     plus an observer(7) reading the wheel states   (4 hops per step, 8 processes)
//                     --shared-wheels: the four wheels in one process (node 3), observer = node 4
//
// Wake-up schemes: waitset (waitset + read condition, the service's own thread), listener (on_data_available,
// runs on Cyclone's receive thread), poll (take in a loop, sched_yield between empty takes).
//
// The driver (no --node) starts the other nodes with posix_spawn, is node 0 itself, and reaps the children by
// PID (SIGKILL after a timeout). Every node ends by itself: after the STOP sample, after an idle timeout, and
// after a global time limit. All on a private domain id.
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "dds/all.hpp"

extern char** environ;

namespace {

using namespace ev4wd::dds;
using Sample = ev4wd_WheelCommand;  // 56 bytes on the wire, a realistic control-path sample
using Clk = std::chrono::steady_clock;

enum class Mode { kWaitset, kListener, kPoll };
enum class Topology { kRing, kVehicle };

struct Options {
  Mode mode = Mode::kWaitset;
  Topology topology = Topology::kRing;
  int nodes = 4;
  int node = 0;  // 0: driver / plant
  bool is_child = false;
  uint64_t steps = 20000;
  uint64_t warmup = 2000;
  int depth = 1;
  dds_domainid_t domain = 0;
  int timeout_s = 120;
  bool best_effort = false;
  bool keyed_commands = false;  // vehicle: the allocator writes 4 keyed samples that every wheel receives
  bool observer = true;         // vehicle: an 8th process reading the wheel states (spy / logger)
  bool shared_wheels = false;   // vehicle: the 4 wheels in one process (4 keyed writes per step)
  std::string label;
};

const char* mode_name(Mode m) {
  switch (m) {
    case Mode::kWaitset:
      return "waitset";
    case Mode::kListener:
      return "listener";
    case Mode::kPoll:
      return "poll";
  }
  return "?";
}

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clk::now().time_since_epoch()).count();
}

// Topic names and fan-in of a node in the chosen topology.
struct Wiring {
  std::string in;
  std::string out;  // empty: no output (observer)
  int fan_in = 1;   // node 0 waits for this many distinct keys per step
  unsigned short key = 0;
};

Wiring wiring(const Options& o) {
  Wiring w;
  if (o.topology == Topology::kRing) {
    w.in = "ev4wd_bench_ring_" + std::to_string(o.node);
    w.out = "ev4wd_bench_ring_" + std::to_string((o.node + 1) % o.nodes);
    return w;
  }
  if (o.shared_wheels && o.node >= 3) {  // node 3: all four wheels; node 4: the observer
    w.in = o.node == 3 ? "ev4wd_bench_c" : "ev4wd_bench_s";
    w.out = o.node == 3 ? "ev4wd_bench_s" : "";
    return w;
  }
  switch (o.node) {
    case 0:
      w.in = "ev4wd_bench_s";
      w.out = "ev4wd_bench_v";
      w.fan_in = 4;
      break;
    case 1:
      w.in = "ev4wd_bench_v";
      w.out = "ev4wd_bench_d";
      break;
    case 2:
      w.in = "ev4wd_bench_d";
      w.out = "ev4wd_bench_c";
      break;
    case 3:
    case 4:
    case 5:
    case 6:
      w.in = "ev4wd_bench_c";
      w.out = "ev4wd_bench_s";
      w.key = static_cast<unsigned short>(o.node - 3);
      break;
    default:
      w.in = "ev4wd_bench_s";
      break;  // observer (spy / logger)
  }
  return w;
}

class Node {
 public:
  explicit Node(const Options& o)
      : o_(o),
        w_(wiring(o)),
        spec_(make_spec(o)),
        participant_(o.domain),
        topic_in_(participant_, spec_, w_.in.c_str()),
        reader_(participant_, topic_in_) {
    if (!w_.out.empty()) {
      topic_out_ = Topic<Sample>(participant_, spec_, w_.out.c_str());
      writer_ = Writer<Sample>(participant_, topic_out_, "bench-node-" + std::to_string(o.node));
    }
    if (o.node == 0) {
      const uint64_t total = o.warmup + o.steps;
      t_send_.assign(total, 0);
      rtt_ns_.assign(total, 0);
    }
  }

  int run();

  // Stats of node 0.
  const std::vector<int64_t>& rtt() const { return rtt_ns_; }
  uint64_t retries_measured() const { return retries_measured_; }
  int64_t wall_ns() const { return t_end_ - t_start_measure_; }

 private:
  static QosSpec make_spec(const Options& o) {
    QosSpec s = qos_spec(TopicKind::kWheelCommand, Clock::kLockstep);  // the control-path row of the table
    s.history_depth = o.depth;
    s.reliable = !o.best_effort;
    return s;
  }

  static void on_data(dds_entity_t, void* arg) { static_cast<Node*>(arg)->drain(); }

  // Takes everything available and acts on it. Returns the number of samples taken.
  int drain() {
    int n = 0;
    Sample s;
    while (reader_.take_one(s) == 1) {
      ++n;
      on_sample(s);
    }
    return n;
  }

  void on_sample(const Sample& s) {
    last_rx_ns_.store(now_ns(), std::memory_order_relaxed);
    if (o_.node != 0) {
      const bool is_wheel = o_.topology == Topology::kVehicle && !o_.shared_wheels && o_.node >= 3 && o_.node <= 6;
      if (is_wheel && o_.keyed_commands && s.mode != ev4wd_MODE_SAFE && s.wheel != w_.key) {
        return;  // another wheel's command: received, deserialised and dropped (the cost of keyed commands)
      }
      if (writer_) {
        Sample f = s;
        f.wheel = w_.key;
        const bool fan_out = o_.topology == Topology::kVehicle &&
                             ((o_.node == 2 && o_.keyed_commands) || (o_.node == 3 && o_.shared_wheels));
        for (unsigned short k = 0; k < (fan_out ? 4 : 1); ++k) {
          f.wheel = fan_out ? k : w_.key;
          static_cast<void>(writer_.write(f));
        }
        writer_.flush();  // a no-op unless the configuration enables WriteBatch
      }
      if (s.mode == ev4wd_MODE_SAFE) {
        done_.store(true, std::memory_order_release);
      }
      return;
    }
    std::lock_guard lock(mutex_);
    const uint64_t k = expected_;
    if (done_.load(std::memory_order_relaxed) || s.step != k || s.mode == ev4wd_MODE_SAFE) {
      return;  // a duplicate of a retried warm-up step
    }
    got_mask_ |= 1U << (s.wheel & 31U);
    if (std::popcount(got_mask_) < w_.fan_in) {
      return;
    }
    const int64_t t = now_ns();
    rtt_ns_[k] = t - t_send_[k];
    expected_ = k + 1;
    got_mask_ = 0;
    if (expected_ == o_.warmup) {
      t_start_measure_ = t;
    }
    if (expected_ == t_send_.size()) {
      t_end_ = t;
      Sample stop{};
      stop.mode = ev4wd_MODE_SAFE;
      stop.step = expected_;
      static_cast<void>(writer_.write(stop));
      writer_.flush();
      done_.store(true, std::memory_order_release);
      return;
    }
    send_locked(expected_);
  }

  void send_locked(uint64_t k) {
    Sample s{};
    s.step = k;
    s.mode = ev4wd_MODE_TORQUE;
    t_send_[k] = now_ns();
    s.stamp_ns = t_send_[k];
    static_cast<void>(writer_.write(s));
    writer_.flush();
  }

  // Node 0: resend the current step if nothing came back for a while (only expected during warm-up, while
  // the ring is still being discovered; counted if it happens later).
  void maybe_retry(int64_t& last_progress_ns, uint64_t& last_expected) {
    std::lock_guard lock(mutex_);
    const int64_t t = now_ns();
    if (expected_ != last_expected) {
      last_expected = expected_;
      last_progress_ns = t;
      return;
    }
    if (!done_.load() && t - last_progress_ns > kRetryAfter_ns) {
      if (expected_ >= o_.warmup) {
        ++retries_measured_;
      }
      got_mask_ = 0;
      send_locked(expected_);
      last_progress_ns = t;
    }
  }

  bool timed_out(int64_t start_ns) const {
    const int64_t t = now_ns();
    if (t - start_ns > static_cast<int64_t>(o_.timeout_s) * 1'000'000'000) {
      return true;
    }
    // Children: idle too long after having seen traffic (the driver is gone).
    const int64_t last = last_rx_ns_.load(std::memory_order_relaxed);
    return o_.node != 0 && last != 0 && t - last > kIdle_ns;
  }

  static constexpr int64_t kRetryAfter_ns = 200'000'000;
  static constexpr int64_t kIdle_ns = 10'000'000'000;

  Options o_;
  Wiring w_;
  QosSpec spec_;
  Participant participant_;
  Topic<Sample> topic_in_;
  Reader<Sample> reader_;
  Topic<Sample> topic_out_;
  Writer<Sample> writer_;

  std::mutex mutex_;  // node 0: between the data path and the retry timer (uncontended in steady state)
  uint64_t expected_ = 0;
  uint32_t got_mask_ = 0;
  std::vector<int64_t> t_send_;
  std::vector<int64_t> rtt_ns_;
  uint64_t retries_measured_ = 0;
  int64_t t_start_measure_ = 0;
  int64_t t_end_ = 0;
  std::atomic<bool> done_{false};
  std::atomic<int64_t> last_rx_ns_{0};
};

int Node::run() {
  const int64_t start = now_ns();
  // Startup barrier (node 0): own endpoints matched; the rest of the ring is covered by warm-up retries.
  if (o_.node == 0) {
    while ((writer_.matched_readers() < 1 || reader_.matched_writers() < 1) && !timed_out(start)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  int64_t last_progress = now_ns();
  uint64_t last_expected = ~0ULL;
  auto kick = [&] {
    if (o_.node == 0) {
      std::lock_guard lock(mutex_);
      send_locked(0);
    }
  };

  switch (o_.mode) {
    case Mode::kListener: {
      DataListener listener(&Node::on_data, this);
      listener.attach(reader_);
      kick();
      while (!done_.load(std::memory_order_acquire) && !timed_out(start)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (o_.node == 0) {
          maybe_retry(last_progress, last_expected);
        }
      }
      DataListener::detach(reader_);
      break;
    }
    case Mode::kWaitset: {
      WaitSet ws(participant_);
      ReadCondition rc(reader_, DDS_ANY_STATE);
      ws.attach(rc, 1);
      std::array<dds_attach_t, 1> trig{};
      kick();
      while (!done_.load(std::memory_order_acquire) && !timed_out(start)) {
        if (ws.wait(trig, DDS_MSECS(50)) > 0) {
          drain();
        } else if (o_.node == 0) {
          maybe_retry(last_progress, last_expected);  // nothing for 50 ms: the ring is stalled
        }
      }
      break;
    }
    case Mode::kPoll: {
      kick();
      uint32_t idle = 0;
      while (!done_.load(std::memory_order_acquire)) {
        if (drain() == 0) {
          sched_yield();
          if ((++idle & 0x3ffU) == 0) {
            if (timed_out(start)) {
              break;
            }
            if (o_.node == 0) {
              maybe_retry(last_progress, last_expected);
            }
          }
        }
      }
      break;
    }
  }
  if (o_.node != 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let the forwarded STOP go out
  }
  return done_.load() ? 0 : 3;
}

Options parse(int argc, char** argv) {
  Options o;
  o.domain = static_cast<dds_domainid_t>(200 + getpid() % 30);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value for %s\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--mode") {
      const std::string v = val();
      o.mode = v == "listener" ? Mode::kListener : v == "poll" ? Mode::kPoll : Mode::kWaitset;
    } else if (a == "--topology") {
      o.topology = val() == "vehicle" ? Topology::kVehicle : Topology::kRing;
    } else if (a == "--nodes") {
      o.nodes = std::atoi(val().c_str());
    } else if (a == "--node") {
      o.node = std::atoi(val().c_str());
      o.is_child = true;
    } else if (a == "--steps") {
      o.steps = std::strtoull(val().c_str(), nullptr, 10);
    } else if (a == "--warmup") {
      o.warmup = std::strtoull(val().c_str(), nullptr, 10);
    } else if (a == "--depth") {
      o.depth = std::atoi(val().c_str());
    } else if (a == "--domain") {
      o.domain = static_cast<dds_domainid_t>(std::strtoul(val().c_str(), nullptr, 10));
    } else if (a == "--timeout") {
      o.timeout_s = std::atoi(val().c_str());
    } else if (a == "--best-effort") {
      o.best_effort = true;
    } else if (a == "--keyed-commands") {
      o.keyed_commands = true;
    } else if (a == "--shared-wheels") {
      o.shared_wheels = true;
    } else if (a == "--no-observer") {
      o.observer = false;
    } else if (a == "--label") {
      o.label = val();
    } else {
      std::fprintf(stderr,
                   "usage: %s [--mode waitset|listener|poll] [--topology ring|vehicle] [--nodes N] [--steps S]\n"
                   "          [--warmup W] [--depth D] [--domain ID] [--timeout S] [--label TEXT]\n"
                   "          [--best-effort] [--keyed-commands] [--no-observer] [--shared-wheels]\n",
                   argv[0]);
      std::exit(2);
    }
  }
  if (o.topology == Topology::kVehicle) {
    o.nodes = (o.shared_wheels ? 4 : 7) + (o.observer ? 1 : 0);
  }
  o.warmup = std::max<uint64_t>(o.warmup, 1);
  return o;
}

// A child owned by PID: SIGKILL + waitpid on destruction unless it exited.
class Child {
 public:
  Child(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args) {
      argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, "/proc/self/exe", nullptr, nullptr, argv.data(), environ) != 0) {
      pid_ = -1;
    }
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      int st = 0;
      waitpid(pid_, &st, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  Child(Child&& o) noexcept : pid_(std::exchange(o.pid_, -1)), reaped_(o.reaped_) {}
  Child& operator=(Child&&) = delete;
  bool wait_for(std::chrono::milliseconds bound) {
    const auto end = Clk::now() + bound;
    while (!reaped_ && pid_ > 0) {
      int st = 0;
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        reaped_ = true;
        ok_ = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      } else if (Clk::now() > end) {
        return false;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    return ok_;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  bool ok_ = false;
};

double percentile_us(const std::vector<int64_t>& sorted, double q) {
  if (sorted.empty()) {
    return 0.0;
  }
  const auto idx = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
  return static_cast<double>(sorted[idx]) / 1000.0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    if (o.is_child) {
      Node node(o);
      return node.run();
    }
    std::vector<Child> children;
    for (int i = 1; i < o.nodes; ++i) {
      std::vector<std::string> args{argv[0],
                                    "--node",
                                    std::to_string(i),
                                    "--mode",
                                    mode_name(o.mode),
                                    "--nodes",
                                    std::to_string(o.nodes),
                                    "--depth",
                                    std::to_string(o.depth),
                                    "--domain",
                                    std::to_string(o.domain),
                                    "--timeout",
                                    std::to_string(o.timeout_s),
                                    "--topology",
                                    o.topology == Topology::kVehicle ? "vehicle" : "ring"};
      if (o.best_effort) {
        args.emplace_back("--best-effort");
      }
      if (o.keyed_commands) {
        args.emplace_back("--keyed-commands");
      }
      if (!o.observer) {
        args.emplace_back("--no-observer");
      }
      if (o.shared_wheels) {
        args.emplace_back("--shared-wheels");
      }
      children.emplace_back(args);
    }
    Node node(o);
    const int rc = node.run();
    bool children_ok = true;
    for (auto& c : children) {
      children_ok = c.wait_for(std::chrono::seconds(5)) && children_ok;
    }
    std::vector<int64_t> m(node.rtt().begin() + static_cast<std::ptrdiff_t>(o.warmup), node.rtt().end());
    std::sort(m.begin(), m.end());
    double mean = 0;
    for (auto v : m) {
      mean += static_cast<double>(v);
    }
    mean = m.empty() ? 0.0 : mean / static_cast<double>(m.size()) / 1000.0;
    const int hops = o.topology == Topology::kVehicle ? 4 : o.nodes;
    const double wall_per_step_us = static_cast<double>(node.wall_ns()) / 1000.0 / static_cast<double>(o.steps);
    std::printf(
        "RESULT label=%s topology=%s mode=%s depth=%d processes=%d hops=%d steps=%llu median_us=%.1f p90_us=%.1f "
        "p99_us=%.1f p999_us=%.1f max_us=%.1f mean_us=%.1f wall_per_step_us=%.1f per_hop_median_us=%.1f "
        "retries=%llu reliability=%s commands=%s status=%s\n",
        o.label.empty() ? "-" : o.label.c_str(), o.topology == Topology::kVehicle ? "vehicle" : "ring",
        mode_name(o.mode), o.depth, o.nodes, hops, static_cast<unsigned long long>(o.steps), percentile_us(m, 0.5),
        percentile_us(m, 0.9), percentile_us(m, 0.99), percentile_us(m, 0.999),
        m.empty() ? 0.0 : static_cast<double>(m.back()) / 1000.0, mean, wall_per_step_us, percentile_us(m, 0.5) / hops,
        static_cast<unsigned long long>(node.retries_measured()), o.best_effort ? "best-effort" : "reliable",
        o.keyed_commands ? "keyed" : "broadcast", rc == 0 && children_ok ? "ok" : "incomplete");
    return rc == 0 && children_ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ev4wd_dds_ring: %s\n", e.what());
    return 1;
  }
}
