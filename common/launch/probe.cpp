// The launcher's second phase: the transport (a RouDi for shm) and the domain. A domain where another ev4wd system is
// live is refused (or, by default, the next free one taken): two systems on one domain would cross-talk.
#include <array>
#include <cstring>
#include <random>
#include <set>
#include <thread>

#include "launch/run.hpp"

namespace ev4wd::launch {
namespace {

using namespace ev4wd::svc;

/// Another ev4wd system on the domain: writers of ev4wd_ServiceStatus (its services) or of ev4wd_RunControl from a
/// launcher that started before this one (USER_DATA "launcher t=NS", CLOCK_MONOTONIC), in other participants, as
/// discovered within `wait`. A passive monitor (the spy, a foreign subscriber) has readers only and does not count.
struct DomainUse {
  int service_writers = 0;
  int launchers = 0;
  [[nodiscard]] bool busy() const { return service_writers > 0 || launchers > 0; }
};

/// With `launchers_only` (attached to running services) only another launcher counts.
DomainUse probe_domain(const dds::Participant& participant, int64_t my_start_ns, std::chrono::milliseconds wait,
                       bool launchers_only) {
  DomainUse use;
  dds_guid_t self{};
  if (dds_get_guid(participant.handle(), &self) < 0) {
    return use;
  }
  const dds::Entity reader(
      dds::check(dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                 "dds_create_reader(DCPSPublication)"));
  std::set<std::string> seen;
  const auto end = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < end && !(launchers_only ? use.launchers > 0 : use.busy())) {
    constexpr std::size_t kMax = 32;
    std::array<void*, kMax> samples{};
    std::array<dds_sample_info_t, kMax> infos{};
    const dds_return_t n = dds_take(reader.handle(), samples.data(), infos.data(), kMax, kMax);
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
      if (!infos[static_cast<std::size_t>(i)].valid_data || std::memcmp(&e->participant_key, &self, sizeof self) == 0 ||
          e->topic_name == nullptr) {
        continue;
      }
      const std::string topic = e->topic_name;
      const std::string id(reinterpret_cast<const char*>(e->key.v), sizeof e->key.v);
      if (!seen.insert(id).second) {
        continue;
      }
      if (topic == dds::TopicTraits<ev4wd_ServiceStatus>::kName) {
        ++use.service_writers;
      } else if (topic == dds::TopicTraits<ev4wd_RunControl>::kName) {
        void* ud = nullptr;
        std::size_t sz = 0;
        long long t = 0;
        if (e->qos != nullptr && dds_qget_userdata(e->qos, &ud, &sz) && ud != nullptr) {
          const std::string text(static_cast<const char*>(ud), sz);
          dds_free(ud);
          const std::size_t at = text.find("t=");
          t = at == std::string::npos ? 0 : std::atoll(text.c_str() + at + 2);
        }
        use.launchers += t < my_start_ns ? 1 : 0;  // of two launchers started at once, the later one yields
      }
    }
    if (n > 0) {
      dds_return_loan(reader.handle(), samples.data(), n);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return use;
}

}  // namespace

Control::Control(int domain, const std::string& security_dir, dds::Clock clock, int64_t start_ns)
    : participant(dds::make_participant(domain, security_dir, "launcher")),
      status_topic(participant, clock),
      run_topic(participant, clock),
      status_reader(participant, status_topic),
      run_writer(participant, run_topic, fmt::format("launcher pid={} t={}", getpid(), start_ns)) {}

int probe(Run& run) {
  ServiceOptions& o = run.opt.service;
  const bool attach = run.opt.attach;
  // The domain: refuse one where another system is live (or, by default, take the next free one), and a run id
  // that every service of this run carries (ServiceStatus, RunControl): samples of another run are ignored.
  run.run_id = [] {
    std::random_device rd;
    const std::uint64_t id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ static_cast<std::uint64_t>(now_ns());
    return id == 0 ? 1U : id;
  }();
  run.launch_ns = now_ns();
  // The transport: shm needs a RouDi (started here with a generated memory configuration, or found running) and
  // no DDS Security; otherwise every service runs on udp, said once here (the services are told udp, so they
  // never wait for a RouDi). The lease lives until finish(): after the services are reaped.
  run.transport_requested = o.transport;
  if (o.transport == "shm") {
    if (!o.security_dir.empty()) {
      run.transport_note =
          "DDS Security is on: Cyclone DDS 0.10 carries shared-memory samples outside its encryption and access "
          "control";
    } else {
      dds::RoudiOptions ro;
      ro.roudi_exe = run.opt.roudi_exe;
      run.roudi = std::make_unique<dds::RoudiLease>(ro);
      run.transport_note = run.roudi->message();
      if (!run.roudi->ok()) {
        run.roudi.reset();
      }
    }
    if (run.roudi == nullptr) {
      spdlog::warn("--transport shm: {}; falling back to udp", run.transport_note);
      o.transport = "udp";
    } else {
      spdlog::info("--transport shm: {}", run.transport_note);
    }
  }
  try {
    const dds::Clock clock = run.lock ? dds::Clock::kLockstep : dds::Clock::kRealtime;
    for (int attempt = 0;; ++attempt) {
      run.control = std::make_unique<Control>(o.domain_id, o.security_dir, clock, run.launch_ns);
      const DomainUse use =
          probe_domain(run.control->participant, run.launch_ns, std::chrono::milliseconds(1000), attach);
      if (attach ? use.launchers == 0 : !use.busy()) {  // attached: the services are ours, another launcher not
        break;
      }
      const std::string what = fmt::format(
          "domain {} is in use by another ev4wd system ({} ServiceStatus writers, {} launchers started earlier): two "
          "systems on one domain would cross-talk",
          o.domain_id, use.service_writers, use.launchers);
      if (run.domain_given || attempt >= 9) {
        spdlog::error("{}; refusing to start{}", what, run.domain_given ? " (choose another --domain)" : "");
        return 2;
      }
      run.control.reset();
      o.domain_id = 100 + (o.domain_id - 100 + 1) % 100;
      spdlog::warn("{}; trying domain {}", what, o.domain_id);
    }
  } catch (const std::exception& e) {
    spdlog::error("domain {}: {}", o.domain_id, e.what());
    return 1;
  }
  return 0;
}

}  // namespace ev4wd::launch
