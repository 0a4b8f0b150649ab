// ev4wd-spy: a DDS engineer's view of a live domain, as a passive observer (readers only, best effort on every
// data topic: it never writes, never holds a writer back, and the services' start barriers never count it).
//   ev4wd-spy top     the live per-wheel and allocator view of an ev4wd system (also without a subcommand)
//   ev4wd-spy ps      participants: host, PID, process, vendor, their writers and readers
//   ev4wd-spy ls      topics: type names, writer and reader counts, QoS
//   ev4wd-spy events  participants and endpoints coming and going, incompatible QoS, liveliness, deadlines, losses
//   ev4wd-spy echo    the samples of any topic, decoded by type lookup (or raw CDR, saying why)
//   ev4wd-spy typeof  the type of a topic, from type lookup
//   ev4wd-spy hz, bw  rates and gaps, bytes per second, per topic
//   ev4wd-spy record  every sample of the domain into an MCAP file (docs/recording.md)
//   ev4wd-spy info    what an MCAP file holds
//   ev4wd-spy replay  a recording republished onto a domain (the one subcommand that writes)
// docs/spy.md.
#include <cstring>
#include <iostream>
#include <string_view>

#include "commands.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

constexpr Command kCommands[] = {
    {"top", ev4wd::spy::run_top, "the live view of an ev4wd system: services, wheels, allocator, vehicle, topics"},
    {"ps", ev4wd::spy::run_ps, "participants with host, PID, process, vendor, their writers and readers"},
    {"ls", ev4wd::spy::run_ls, "topics with type names, writer and reader counts, QoS"},
    {"events", ev4wd::spy::run_events,
     "participants and endpoints appearing and leaving, incompatible QoS, liveliness, deadlines, lost samples"},
    {"echo", ev4wd::spy::run_echo, "samples of a topic, every field by name (type lookup), or raw CDR in hex"},
    {"typeof", ev4wd::spy::run_typeof, "the type of a topic, from its writers' type information"},
    {"hz", ev4wd::spy::run_hz, "sample rate, interval statistics and lost samples per topic"},
    {"bw", ev4wd::spy::run_bw, "bytes per second and sample sizes per topic"},
    {"record", ev4wd::spy::run_record, "every sample of the matching topics into an MCAP file (docs/recording.md)"},
    {"info", ev4wd::spy::run_info, "channels, schemas, message counts, start, end and rates of an MCAP file"},
    {"replay", ev4wd::spy::run_replay, "republish a recording onto a domain, at its timing (the one that writes)"},
};

void usage(std::ostream& o) {
  o << "ev4wd-spy: watch a DDS domain, readers only (docs/spy.md)\n\nusage: ev4wd-spy [SUBCOMMAND] [OPTIONS]\n\n";
  for (const auto& c : kCommands) {
    o << "  " << c.name << std::string(8 - std::strlen(c.name), ' ') << c.help << '\n';
  }
  o << "\nWithout a subcommand: top. `ev4wd-spy SUBCOMMAND --help` lists its options; every subcommand has --domain,\n"
       "--dds-config, --json, --topic REGEX, --type REGEX, --output and --log-level.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2) {
    const std::string_view first = argv[1];
    for (const auto& c : kCommands) {
      if (first == c.name) {
        return c.run(argc - 1, argv + 1);
      }
    }
    if (first == "help") {
      usage(std::cout);
      return 0;
    }
    if (!first.starts_with("-")) {
      std::cerr << "ev4wd-spy: unknown subcommand '" << first << "'\n\n";
      usage(std::cerr);
      return 2;
    }
  }
  return ev4wd::spy::run_top(argc, argv);  // today's invocations: options only
}
