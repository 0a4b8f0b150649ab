// ev4wd-spy replay FILE.mcap --domain N: republishes a recording (docs/recording.md) onto a domain, each channel's
// messages as they were recorded (the serialized bytes, through the raw type: raw_type.hpp) on its DDS topic, type
// name and partition, with the reliability, durability and history of the writer it was recorded from, at the
// recorded timing (`--rate X` scales it, `--as-fast-as-possible` drops it). The one subcommand of the spy that
// writes. The file is checked first (mcap_info.hpp, every chunk too): a truncated or corrupted file is refused
// naming the offset and the record.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <mcap/reader.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "commands.hpp"
#include "mcap_info.hpp"
#include "raw_type.hpp"

namespace ev4wd::spy {

namespace {

struct ReplayOptions {
  std::string file;
  double rate = 1.0;
  bool as_fast_as_possible = false;
  bool loop = false;
  double wait_s = 2.0;
};

/// A recorded channel's writer.
struct Output {
  dds::Entity topic;
  dds::Entity writer;
  const ddsi_sertype* type = nullptr;
  std::uint64_t written = 0;
};

/// The QoS of the recorded writer, from its `writer_qos` line (qos_view.hpp: "reliable volatile keep-last 1 ..."):
/// reliability, durability and history; the partition from `partition`.
dds_qos_t* writer_qos(const std::map<std::string, std::string>& meta) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  if (const auto it = meta.find("writer_qos"); it != meta.end()) {
    std::istringstream words(it->second);
    std::string w;
    while (words >> w) {
      if (w == "best-effort") {
        dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      } else if (w == "transient-local") {
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      } else if (w == "keep-all") {
        dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      } else if (w == "keep-last") {
        int depth = 1;
        if (words >> depth && depth > 0) {
          dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
        }
      }
    }
  }
  if (const auto it = meta.find("partition"); it != meta.end() && !it->second.empty()) {
    const char* names[] = {it->second.c_str()};
    dds_qset_partition(q, 1, names);
  }
  return q;
}

class Replayer {
 public:
  Replayer(Session& session, const ReplayOptions& o) : session_(session), options_(o) {}

  /// Opens the file (checked whole first) and a writer per matching channel. Throws McapFileError.
  void open() {
    read_mcap_summary(options_.file, true);  // refuses a truncated or corrupted file (chunks too), naming where
    file_.reset(std::fopen(options_.file.c_str(), "rb"));
    if (!file_) {
      throw McapFileError(options_.file + ": cannot open");
    }
    source_ = std::make_unique<mcap::FileReader>(file_.get());
    if (const mcap::Status s = reader_.open(*source_); !s.ok()) {
      throw McapFileError(options_.file + ": " + s.message);
    }
    if (const mcap::Status s = reader_.readSummary(mcap::ReadSummaryMethod::AllowFallbackScan); !s.ok()) {
      throw McapFileError(options_.file + ": summary: " + s.message);
    }
    for (const auto& [id, ch] : reader_.channels()) {
      open_channel(id, *ch);
    }
  }

  /// Waits (bounded) until every writer is matched by a reader, so that the first messages are not lost.
  void wait_for_readers() const {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.wait_s);
    while (std::chrono::steady_clock::now() < end && !dds::ShutdownSignal::requested()) {
      bool all = true;
      for (const auto& [id, out] : outputs_) {
        dds_publication_matched_status_t st{};
        all = all && dds_get_publication_matched_status(out.writer.handle(), &st) == DDS_RETCODE_OK &&
              st.current_count > 0;
      }
      if (all) {
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  /// One pass over the file in log time order. Returns the messages written.
  std::uint64_t pass() {
    mcap::ReadMessageOptions ro;
    ro.readOrder = mcap::ReadMessageOptions::ReadOrder::LogTimeOrder;
    auto on_problem = [this](const mcap::Status& s) { problem_ = s.message; };
    const auto start = std::chrono::steady_clock::now();
    std::uint64_t first_log = 0;
    bool first = true;
    std::uint64_t n = 0;
    for (const auto& view : reader_.readMessages(on_problem, ro)) {
      if (dds::ShutdownSignal::requested()) {
        break;
      }
      const auto it = outputs_.find(view.message.channelId);
      if (it == outputs_.end()) {
        continue;
      }
      if (first) {
        first_log = view.message.logTime;
        first = false;
      }
      if (!options_.as_fast_as_possible && view.message.logTime > first_log) {
        const double offset_s = static_cast<double>(view.message.logTime - first_log) * 1e-9 / options_.rate;
        std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                  std::chrono::duration<double>(offset_s)));
      }
      ddsi_serdata* sample = raw_sample(
          it->second.type, {reinterpret_cast<const std::uint8_t*>(view.message.data), view.message.dataSize});
      if (sample == nullptr) {
        throw std::runtime_error("out of memory");
      }
      if (const dds_return_t rc = dds_writecdr(it->second.writer.handle(), sample); rc != DDS_RETCODE_OK) {
        spdlog::warn("{}: write failed ({})", view.channel->topic, dds_strretcode(rc));
        continue;
      }
      ++it->second.written;
      ++n;
    }
    if (!problem_.empty()) {
      throw McapFileError(options_.file + ": " + problem_);
    }
    return n;
  }

  [[nodiscard]] std::size_t channels() const { return outputs_.size(); }

 private:
  void open_channel(mcap::ChannelId id, const mcap::Channel& ch) {
    const std::map<std::string, std::string> meta(ch.metadata.begin(), ch.metadata.end());
    const std::string dds_topic = meta.contains("dds_topic") ? meta.at("dds_topic") : ch.topic;
    std::string type_name = meta.contains("dds_type") ? meta.at("dds_type") : std::string();
    if (type_name.empty()) {
      const auto schemas = reader_.schemas();
      if (const auto s = schemas.find(ch.schemaId); s != schemas.end()) {
        type_name = s->second->name;
      }
    }
    if (ch.messageEncoding != "cdr" || type_name.empty() || !session_.filters().match(ch.topic, type_name)) {
      if (ch.messageEncoding != "cdr" || type_name.empty()) {
        spdlog::warn("{}: not replayed (message encoding {}, type {})", ch.topic, ch.messageEncoding,
                     type_name.empty() ? "unknown" : type_name);
      }
      return;
    }
    Output out;
    const dds_entity_t t = create_raw_topic(session_.participant().handle(), dds_topic, type_name, &out.type);
    if (t < 0) {
      throw std::runtime_error(
          fmt::format("{}: cannot create topic {} of type {} ({})", ch.topic, dds_topic, type_name, dds_strretcode(t)));
    }
    out.topic = dds::Entity(t);
    dds_qos_t* q = writer_qos(meta);
    const dds_entity_t w = dds_create_writer(session_.participant().handle(), t, q, nullptr);
    dds_delete_qos(q);
    if (w < 0) {
      throw std::runtime_error(fmt::format("{}: cannot create a writer ({})", ch.topic, dds_strretcode(w)));
    }
    out.writer = dds::Entity(w);
    spdlog::info("{}: replayed on {} as {}", ch.topic, dds_topic, type_name);
    outputs_.emplace(id, std::move(out));
  }

  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  Session& session_;
  ReplayOptions options_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::unique_ptr<mcap::FileReader> source_;
  mcap::McapReader reader_;
  std::map<mcap::ChannelId, Output> outputs_;
  std::string problem_;
};

}  // namespace

int run_replay(int argc, char** argv) {
  Command app{"ev4wd-spy replay FILE.mcap: republish a recording onto a domain (docs/recording.md)"};
  ReplayOptions o;
  app.add_option("FILE", o.file, "an MCAP file written by ev4wd-spy record")->required()->check(CLI::ExistingFile);
  app.add_option("--rate", o.rate, "speed factor on the recorded timing")
      ->check(CLI::Range(1e-3, 1e3))
      ->capture_default_str();
  app.add_flag("--as-fast-as-possible", o.as_fast_as_possible, "no timing: every message at once, in log time order");
  app.add_flag("--loop", o.loop, "start again at the end, until SIGINT / SIGTERM");
  app.add_option("--wait", o.wait_s, "seconds to wait for readers of every channel before the first message")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  return in_session(app.common, "ev4wd-spy-replay", [&](Session& session) {
    Replayer r(session, o);
    try {
      r.open();
      std::cerr << fmt::format("ev4wd-spy replay: {} channels of {} onto domain {}\n", r.channels(), o.file,
                               app.common.domain);
      r.wait_for_readers();
      std::uint64_t total = 0;
      do {
        total += r.pass();
      } while (o.loop && !dds::ShutdownSignal::requested());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last reliable samples acknowledged
      std::cerr << fmt::format("ev4wd-spy replay: {} messages written\n", total);
    } catch (const McapFileError& e) {
      std::cerr << "ev4wd-spy replay: " << e.what() << '\n';
      return 1;
    }
    return 0;
  });
}

}  // namespace ev4wd::spy
