// ev4wd-spy echo TOPIC: the samples of any topic as they arrive, every field by name (the type from the writers'
// TypeInformation, resolved through Cyclone's type lookup: ours and foreign types alike), one line per sample
// (text, --json or --csv), or one field (--field a.b). Where the type cannot be decoded, each sample is shown as
// raw CDR in hex with the reason. Also ev4wd-spy typeof TOPIC: the type as IDL.
#include <fmt/format.h>

#include <chrono>
#include <thread>

#include "any_reader.hpp"
#include "cli.hpp"
#include "commands.hpp"

namespace ev4wd::spy {

namespace {

/// Waits (bounded) until a writer of `topic` is discovered (type_source: one offering type information if any
/// does); throws NotReadable.
const EndpointInfo& wait_for_writer(Discovery& d, const std::string& topic, const Filters& f, double wait_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  bool any = false;
  for (;;) {
    std::vector<DiscoveryEvent> ignored;
    d.poll(ignored);
    if (const EndpointInfo* e = type_source(d, topic, f, any)) {
      // Discovery of a participant's writers arrives together: give the others a moment to show up, so that
      // one with type information is preferred.
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      d.poll(ignored);
      const EndpointInfo* best = type_source(d, topic, f, any);
      return best != nullptr ? *best : *e;
    }
    if (std::chrono::steady_clock::now() >= end || dds::ShutdownSignal::requested()) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  throw NotReadable(fmt::format("{}: no writer discovered in {} s", topic, wait_s));
}

std::string csv_cell(const nlohmann::ordered_json& v) {
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) {
      return s;
    }
    std::string q = "\"";
    for (const char c : s) {
      q += c == '"' ? std::string("\"\"") : std::string(1, c);
    }
    return q + "\"";
  }
  if (v.is_null()) {
    return "";
  }
  return v.dump();
}

/// CSV columns by the type: structs and arrays (fixed sizes) spread into columns, a sequence (its length varies
/// from sample to sample) is one cell holding its JSON text.
void flatten_typed(const TypeNode& t, const Sample& v, const std::string& prefix,
                   std::vector<std::pair<std::string, Sample>>& out) {
  using K = TypeNode::Kind;
  if (t.kind == K::kStruct && v.is_object()) {
    for (const auto& m : t.members) {
      flatten_typed(*m.type, v.contains(m.name) ? v[m.name] : Sample(), prefix.empty() ? m.name : prefix + "." + m.name,
                    out);
    }
  } else if (t.kind == K::kArray && v.is_array()) {
    // Nested JSON arrays for several dimensions: spread them all, row-major.
    std::vector<std::pair<std::string, Sample>> leaves;
    flatten(v, prefix, leaves);
    out.insert(out.end(), leaves.begin(), leaves.end());
  } else if (t.kind == K::kSequence || t.kind == K::kBitmask) {
    out.emplace_back(prefix, v.dump());
  } else {
    out.emplace_back(prefix, v);
  }
}

/// The topic of echo and typeof, and how long to wait for a writer of it and for its type.
struct TopicLookup {
  std::string topic;
  double wait_s = 10.0;
  double lookup_s = 10.0;
};

void add_lookup_options(CLI::App& app, TopicLookup& o) {
  app.add_option("TOPIC", o.topic, "topic name (exact)")->required();
  app.add_option("--wait", o.wait_s, "seconds to wait for a writer of the topic")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  add_lookup_timeout(app, o.lookup_s, "seconds to wait for the type lookup");
}

/// The first writer of the topic within --wait (throws NotReadable when there is none).
const EndpointInfo& writer_of(Discovery& d, const Session& session, const TopicLookup& o) {
  return wait_for_writer(d, o.topic, session.filters(), o.wait_s);
}

AnyReaderOptions reader_options(const TopicLookup& o) {
  AnyReaderOptions r;
  r.lookup_timeout_ns = static_cast<dds_duration_t>(o.lookup_s * 1e9);
  return r;
}

}  // namespace

int run_echo(int argc, char** argv) {
  Command app{"ev4wd-spy echo TOPIC: the samples of a topic, every field by name (type lookup), or raw CDR in hex"};
  TopicLookup lookup;
  std::string field;
  bool csv = false;
  std::uint64_t count = 0;
  double duration_s = 0.0;
  bool raw = false;
  add_lookup_options(app, lookup);
  app.add_option("--field", field, "only this field (dotted path: a.b, array elements by index: a.2)");
  app.add_flag("--csv", csv, "comma-separated values: a header line of field paths, then one line per sample");
  app.add_option("--count", count, "stop after N samples (0: no limit)")->capture_default_str();
  add_duration(app, duration_s, "stop after S seconds (0: until SIGINT / SIGTERM or --count)");
  app.add_flag("--raw", raw, "show the serialized samples in hex even where the type can be decoded");
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  if (csv && app.common.json) {
    std::cerr << "--csv and --json: choose one\n";
    return 2;
  }
  return in_session(app.common, "ev4wd-spy-echo", [&](Session& session) {
    Discovery d(session.participant());
    std::unique_ptr<AnyReader> reader;
    const EndpointInfo* source = nullptr;
    try {
      source = &writer_of(d, session, lookup);
      reader = std::make_unique<AnyReader>(session.participant(), *source, reader_options(lookup));
    } catch (const NotReadable& e) {
      std::cerr << "ev4wd-spy echo: " << e.what() << '\n';
      return 3;
    }
    const TypeNode* type = raw ? nullptr : reader->type();
    const std::string how = type != nullptr ? "decoded (type lookup)"
                            : raw           ? "raw CDR (--raw)"
                                            : "raw CDR: " + reader->type_error();
    const ParticipantInfo* p = d.participant_of(*source);
    const std::string origin =
        p != nullptr ? fmt::format("{} pid {} on {} ({})", p->process, p->pid, p->host, p->vendor) : "?";
    if (!app.common.json && !csv) {
      session.line(fmt::format("# {} [{}] from {}: {}", lookup.topic, reader->type_name(), origin, how));
    } else if (app.common.json) {
      session.json_line({{"topic", lookup.topic},
                         {"type", reader->type_name()},
                         {"decoded", type != nullptr},
                         {"how", how},
                         {"writer", source->guid},
                         {"origin", origin}});
    }
    const auto end = deadline(duration_s);
    std::uint64_t n = 0;
    bool header_done = false;
    std::vector<AnyReader::Received> batch;
    const double t0 = elapsed_s();
    while (!dds::ShutdownSignal::requested() && std::chrono::steady_clock::now() < end && (count == 0 || n < count)) {
      if (reader->take(batch) <= 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      for (const auto& rx : batch) {
        if (count != 0 && n >= count) {
          break;
        }
        ++n;
        Sample value;
        std::string error;
        if (type != nullptr) {
          try {
            value = decode_cdr(*type, rx.bytes);
          } catch (const CdrError& e) {
            error = e.what();
          }
        }
        const double t_s = elapsed_s() - t0;
        if (type == nullptr || !error.empty()) {
          const std::string why = error.empty() ? how : "raw CDR: sample not decoded: " + error;
          if (app.common.json) {
            session.sample_line(Sample{{"t_s", t_s},
                                       {"n", n},
                                       {"encoding", encoding_name(rx.bytes)},
                                       {"size", rx.bytes.size()},
                                       {"hex", hex(rx.bytes)},
                                       {"why", why}});
          } else {
            session.line(
                fmt::format("{} ({} bytes, {}): {}", why, rx.bytes.size(), encoding_name(rx.bytes), hex(rx.bytes)));
          }
          continue;
        }
        if (!field.empty()) {
          value = Sample{{field, field_at(value, field)}};
        }
        if (app.common.json) {
          session.sample_line(
              Sample{{"t_s", t_s}, {"n", n}, {"source_timestamp_ns", rx.info.source_timestamp}, {"sample", value}});
        } else if (csv) {
          std::vector<std::pair<std::string, Sample>> cols;
          if (field.empty()) {
            flatten_typed(*type, value, "", cols);
          } else {
            flatten(value, "", cols);
          }
          if (!header_done) {
            std::string h;
            for (const auto& [k, v] : cols) {
              h += (h.empty() ? "" : ",") + k;
            }
            session.line(h);
            header_done = true;
          }
          std::string row;
          bool first = true;
          for (const auto& [k, v] : cols) {
            row += (first ? "" : ",") + csv_cell(v);
            first = false;
          }
          session.line(row);
        } else {
          session.line(!field.empty() ? value[field].dump() : value.dump());
        }
      }
    }
    return 0;
  });
}

int run_typeof(int argc, char** argv) {
  Command app{"ev4wd-spy typeof TOPIC: the type of a topic, from its writers' type information (type lookup)"};
  TopicLookup lookup;
  add_lookup_options(app, lookup);
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, "ev4wd-spy-typeof", [&](Session& session) {
    Discovery d(session.participant());
    try {
      AnyReader reader(session.participant(), writer_of(d, session, lookup), reader_options(lookup));
      const std::string idl = reader.tree() != nullptr ? reader.tree()->describe() : reader.type_error();
      if (app.common.json) {
        session.json_line({{"topic", lookup.topic},
                           {"type", reader.type_name()},
                           {"decodable", reader.type() != nullptr},
                           {"idl", idl}});
      } else {
        session.line(fmt::format("// {} [{}]\n{}", lookup.topic, reader.type_name(), idl));
      }
    } catch (const NotReadable& e) {
      std::cerr << "ev4wd-spy typeof: " << e.what() << '\n';
      return 3;
    }
    return 0;
  });
}

}  // namespace ev4wd::spy
