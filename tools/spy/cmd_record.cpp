// ev4wd-spy record: every sample of every matching topic of the domain into an MCAP file (mcap_file.hpp), ours
// and foreign types alike: one channel per topic and partition, created as its writers are discovered (also
// during the recording), the serialized bytes as received (`cdr`, encapsulation header included), the type's IDL
// from type lookup as the channel's `omgidl` schema, log time at reception and publish time the writer's source
// timestamp. A type that cannot be resolved is recorded as raw bytes on a channel without schema, saying why in
// the channel's metadata. Progress on stderr once a second; SIGINT / SIGTERM, --duration or a full disk end the
// recording with a finished file. docs/recording.md.
#include <signal.h>
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <iostream>
#include <map>
#include <thread>

#include "any_reader.hpp"
#include "cli.hpp"
#include "commands.hpp"
#include "idl_text.hpp"
#include "mcap_file.hpp"

namespace ev4wd::spy {

namespace {

struct RecordOptions {
  std::string out;
  double duration_s = 0.0;
  std::string compression = "zstd";
  std::uint64_t chunk_size = mcap::DefaultChunkSize;
  double lookup_s = 10.0;
};

/// One channel: the reader of one topic in one partition.
struct Stream {
  std::unique_ptr<AnyReader> reader;
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
};

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

std::vector<std::string> partitions_of(const EndpointInfo& e) {
  std::vector<std::string> p = qos_json(e.qos.get(), true)["partitions"].get<std::vector<std::string>>();
  if (p.empty()) {
    p.emplace_back();  // the default partition
  }
  return p;
}

class Recorder {
 public:
  Recorder(Session& session, RecordFile& file, const RecordOptions& o)
      : session_(session),
        file_(file),
        options_(o),
        discovery_(session.participant()),
        resolver_(session.participant().handle(), static_cast<dds_duration_t>(o.lookup_s * 1e9)) {}

  /// Readers (and channels) for writers not yet recorded.
  void discover() {
    std::vector<DiscoveryEvent> ignored;
    discovery_.poll(ignored);
    for (const auto& [guid, e] : discovery_.endpoints()) {
      if (!e.writer || !e.alive || e.participant_guid == discovery_.self_guid() ||
          !session_.filters().match(e.topic, e.type)) {
        continue;
      }
      for (const std::string& partition : partitions_of(e)) {
        const std::string topic = partition.empty() ? e.topic : partition + "/" + e.topic;
        if (!streams_.contains(topic) && !refused_.contains(topic)) {
          open_stream(e, partition, topic);
        }
      }
    }
  }

  /// Takes what every reader holds into the file; returns the number of samples, or -1 when the file is full.
  long take() {
    long n = 0;
    bool full = false;
    const std::uint64_t t = now_ns();  // the reception time of what this pass takes
    for (auto& [topic, s] : streams_) {
      auto write = [&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
        const std::uint64_t publish = info.source_timestamp > 0 ? static_cast<std::uint64_t>(info.source_timestamp) : t;
        if (!file_.write(s.channel, s.sequence, bytes, t, publish)) {
          full = true;
          return false;
        }
        ++s.sequence;
        bytes_ += bytes.size();
        ++n;
        return true;
      };
      s.reader->take_each(write, 1024);
      if (full) {
        samples_ += static_cast<std::uint64_t>(n);
        return -1;
      }
    }
    samples_ += static_cast<std::uint64_t>(n);
    return n;
  }

  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  [[nodiscard]] std::size_t channels() const { return streams_.size(); }

 private:
  void open_stream(const EndpointInfo& e, const std::string& partition, const std::string& topic) {
    AnyReaderOptions ro;
    ro.lookup_timeout_ns = static_cast<dds_duration_t>(options_.lookup_s * 1e9);
    ro.partition = partition;
    ro.depth = 4096;
    ro.resolver = &resolver_;  // a type resolved once for every topic and partition of it
    Stream s;
    std::string why;
    try {
      s.reader = std::make_unique<AnyReader>(session_.participant(), e, ro);
    } catch (const NotReadable& typed) {
      why = typed.what();
      ro.raw = true;  // the bytes are kept even where the type is not
      try {
        s.reader = std::make_unique<AnyReader>(session_.participant(), e, ro);
      } catch (const NotReadable& raw) {
        spdlog::warn("{}: not recorded: {}; {}", topic, why, raw.what());
        refused_[topic] = raw.what();
        return;
      }
    }
    ChannelSpec c;
    c.topic = topic;
    c.dds_topic = e.topic;
    c.partition = partition;
    c.type_name = e.type;
    c.writer_qos = qos_line(e.qos.get(), true);
    if (s.reader->tree() != nullptr && !ro.raw) {
      try {
        c.idl = idl_text(*s.reader->tree());
      } catch (const IdlError& err) {
        why = err.what();
      }
    } else if (why.empty()) {
      why = s.reader->type_error();
    }
    if (c.idl.empty()) {
      c.why_no_schema = "raw bytes, the type is not known: " + why;
      spdlog::warn("{}: {}", topic, c.why_no_schema);
    }
    s.channel = file_.add_channel(c);
    spdlog::info("{}: channel {} ({}{})", topic, s.channel, e.type, c.idl.empty() ? ", no schema" : "");
    streams_.emplace(topic, std::move(s));
  }

  Session& session_;
  RecordFile& file_;
  RecordOptions options_;
  Discovery discovery_;
  TypeResolver resolver_;
  std::map<std::string, Stream> streams_;  // by MCAP topic
  std::map<std::string, std::string> refused_;
  std::uint64_t samples_ = 0;
  std::uint64_t bytes_ = 0;
};

std::string megabytes(std::uint64_t b) {
  return fmt::format("{:.2f} MB", static_cast<double>(b) * 1e-6);
}

/// Records until SIGINT / SIGTERM, --duration or a full disk; progress once a second on stderr.
void record_loop(Recorder& r, const RecordFile& file, const RecordOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto next_discovery = start;
  auto next_progress = start + std::chrono::seconds(1);
  std::uint64_t last_samples = 0;
  std::uint64_t last_bytes = 0;
  while (!dds::ShutdownSignal::requested()) {
    const auto now = clock::now();
    if (o.duration_s > 0.0 && std::chrono::duration<double>(now - start).count() >= o.duration_s) {
      break;
    }
    if (now >= next_discovery) {
      r.discover();
      next_discovery = now + std::chrono::milliseconds(10);
    }
    const long n = r.take();
    if (n < 0) {
      return;  // the file is full
    }
    if (now >= next_progress) {
      const double t = std::chrono::duration<double>(now - start).count();
      std::cerr << fmt::format(
          "ev4wd-spy record: {:.0f} s, {} samples ({} /s), {} received ({}/s), {} in the file, {} channels\n", t,
          r.samples(), r.samples() - last_samples, megabytes(r.bytes()), megabytes(r.bytes() - last_bytes),
          megabytes(file.bytes()), r.channels());
      last_samples = r.samples();
      last_bytes = r.bytes();
      next_progress += std::chrono::seconds(1);
    }
    if (n == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
}

std::map<std::string, std::string> file_metadata(const CommonOptions& c, int argc, char** argv) {
  std::string command = "ev4wd-spy";
  for (int i = 0; i < argc; ++i) {
    command += std::string(" ") + argv[i];
  }
  std::array<char, 256> host{};
  gethostname(host.data(), host.size() - 1);
  return {{"command", command},
          {"domain", std::to_string(c.domain)},
          {"host", host.data()},
          {"topic_filter", c.topic},
          {"type_filter", c.type}};
}

}  // namespace

int run_record(int argc, char** argv) {
  Command app{"ev4wd-spy record: every sample of the domain's topics into an MCAP file (docs/recording.md)"};
  RecordOptions o;
  app.add_option("--out", o.out, "the MCAP file to write (created or truncated)")->required();
  add_duration(app, o.duration_s);
  app.add_option("--compression", o.compression, "chunk compression")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))
      ->capture_default_str();
  app.add_option("--chunk-size", o.chunk_size, "uncompressed bytes per chunk")
      ->check(CLI::Range(std::uint64_t{1024}, std::uint64_t{1} << 30))
      ->capture_default_str();
  add_lookup_timeout(app, o.lookup_s);
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, "ev4wd-spy-record", [&](Session& session) {
    std::signal(SIGXFSZ, SIG_IGN);  // the file size limit is a full disk to the recorder: write() says EFBIG
    RecordFileOptions fo;
    fo.path = o.out;
    fo.compression = parse_compression(o.compression);
    fo.chunk_size = o.chunk_size;
    fo.metadata = file_metadata(app.common, argc, argv);
    RecordFile file(fo);
    Recorder recorder(session, file, o);
    std::cerr << fmt::format("ev4wd-spy record: recording domain {} into {}\n", app.common.domain, o.out);
    record_loop(recorder, file, o);
    file.close();
    std::cerr << fmt::format("ev4wd-spy record: {} samples on {} channels, {} received, {}: {}\n", recorder.samples(),
                             recorder.channels(), megabytes(recorder.bytes()), o.out, megabytes(file.bytes()));
    if (!file.error().empty()) {
      std::cerr << "ev4wd-spy record: " << file.error() << '\n';
      return 1;
    }
    return 0;
  });
}

}  // namespace ev4wd::spy
