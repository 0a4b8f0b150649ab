#include "mcap_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace ev4wd::spy {

namespace {

constexpr std::uint64_t kReserveStep = 4ULL << 20;  // reserve ahead in steps of 4 MiB where the disk has them

}  // namespace

/// The file as an mcap::IWritable over a POSIX descriptor: positional writes at the end of what is written (the
/// reserved space beyond it is zeros until written), and the reservation itself (fallocate).
class RecordFile::Sink final : public mcap::IWritable {
 public:
  explicit Sink(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      throw RecordError(fmt::format("{}: cannot create ({})", path, std::strerror(errno)));
    }
  }
  ~Sink() override {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Sink(const Sink&) = delete;
  Sink& operator=(const Sink&) = delete;

  // The writer hands over records field by field (a message index entry is 16 bytes): collected here and written
  // in large pieces, at the latest when a chunk is complete (flush) and at the end.
  void handleWrite(const std::byte* data, uint64_t size) override {
    buffer_.insert(buffer_.end(), data, data + size);
    size_ += size;
    if (buffer_.size() >= kWriteBytes) {
      write_buffer();
    }
  }
  void flush() override { write_buffer(); }
  void end() override {
    if (fd_ < 0) {
      return;
    }
    write_buffer();
    // The reservation beyond the last record is given back; the file ends with the footer's magic.
    if (::ftruncate(fd_, static_cast<off_t>(size_)) != 0 && error_.empty()) {
      error_ = fmt::format("{}: cannot truncate to {} bytes ({})", path_, size_, std::strerror(errno));
    }
    if (::fsync(fd_) != 0 && error_.empty() && errno != EINVAL) {
      error_ = fmt::format("{}: fsync failed ({})", path_, std::strerror(errno));
    }
    ::close(fd_);
    fd_ = -1;
  }
  [[nodiscard]] uint64_t size() const override { return size_; }

  /// Reserves the file up to `end` bytes (at least). False with `why` set when the disk has no room for it.
  bool reserve(uint64_t end, std::string& why) {
    if (end <= reserved_ || !fallocate_works_) {
      return true;
    }
    for (const uint64_t target : {end + kReserveStep, end}) {
      const int rc = ::fallocate(fd_, 0, static_cast<off_t>(reserved_), static_cast<off_t>(target - reserved_));
      if (rc == 0) {
        reserved_ = target;
        return true;
      }
      if (errno == EOPNOTSUPP || errno == ENOSYS) {
        fallocate_works_ = false;  // a file system without fallocate: a write error will end the recording
        return true;
      }
      why = std::strerror(errno);
    }
    return false;
  }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  static constexpr std::size_t kWriteBytes = 1U << 20;

  void write_buffer() {
    const uint64_t at = size_ - buffer_.size();
    uint64_t done = 0;
    while (error_.empty() && done < buffer_.size()) {
      const ssize_t n = ::pwrite(fd_, buffer_.data() + done, buffer_.size() - done, static_cast<off_t>(at + done));
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        // The writer's offsets stay consistent (size_ counts what it handed over); the file is marked incomplete.
        error_ = fmt::format("{}: write of {} bytes at byte offset {} failed ({}): the file is incomplete", path_,
                             buffer_.size() - done, at + done, n < 0 ? std::strerror(errno) : "no progress");
        break;
      }
      done += static_cast<uint64_t>(n);
    }
    buffer_.clear();
  }

  std::string path_;
  std::vector<std::byte> buffer_;
  int fd_ = -1;
  uint64_t size_ = 0;
  uint64_t reserved_ = 0;
  bool fallocate_works_ = true;
  std::string error_;
};

mcap::Compression parse_compression(const std::string& name) {
  if (name == "zstd") {
    return mcap::Compression::Zstd;
  }
  if (name == "lz4") {
    return mcap::Compression::Lz4;
  }
  if (name == "none") {
    return mcap::Compression::None;
  }
  throw std::invalid_argument("compression " + name + ": zstd, lz4 or none");
}

RecordFile::RecordFile(const RecordFileOptions& o)
    : path_(o.path), chunk_size_(o.chunk_size), sink_(std::make_unique<Sink>(o.path)) {
  mcap::McapWriterOptions w("");
  w.compression = o.compression;
  w.chunkSize = o.chunk_size;
  w.library = "ev4wd-spy record, libmcap " MCAP_LIBRARY_VERSION;
  if (!reserve_for(0)) {
    throw RecordError(fmt::format("{}: no room to start a recording ({})", path_, error_));
  }
  writer_.open(*sink_, w);
  if (!o.metadata.empty()) {
    mcap::Metadata m;
    m.name = "ev4wd-spy";
    m.metadata = mcap::KeyValueMap(o.metadata.begin(), o.metadata.end());
    if (const mcap::Status st = writer_.write(m); !st.ok()) {
      throw RecordError(fmt::format("{}: {}", path_, st.message));
    }
  }
  if (!sink_->error().empty()) {
    throw RecordError(sink_->error());
  }
}

RecordFile::~RecordFile() {
  if (!closed_) {
    close();
  }
}

std::uint16_t RecordFile::add_channel(const ChannelSpec& c) {
  mcap::SchemaId schema_id = 0;
  if (!c.idl.empty()) {
    const auto key = std::make_pair(c.type_name, c.idl);
    if (const auto it = schemas_.find(key); it != schemas_.end()) {
      schema_id = it->second;
    } else {
      mcap::Schema s(c.type_name, "omgidl", c.idl);
      writer_.addSchema(s);
      schema_id = s.id;
      schemas_[key] = s.id;
      schema_and_channel_bytes_ += c.type_name.size() + c.idl.size() + 32;
    }
  }
  mcap::KeyValueMap meta{{"dds_topic", c.dds_topic}, {"dds_type", c.type_name}, {"partition", c.partition}};
  if (!c.writer_qos.empty()) {
    meta["writer_qos"] = c.writer_qos;
  }
  if (c.idl.empty()) {
    meta["no_schema"] = c.why_no_schema;
  }
  mcap::Channel ch(c.topic, "cdr", schema_id, meta);
  writer_.addChannel(ch);
  ++channels_;
  schema_and_channel_bytes_ += c.topic.size() + 64;
  for (const auto& [k, v] : meta) {
    schema_and_channel_bytes_ += k.size() + v.size() + 8;
  }
  return ch.id;
}

bool RecordFile::reserve_for(std::uint64_t record_bytes) {
  // What a chunk can take on the disk (the writer stores it uncompressed where compression does not pay): its
  // records (messages up to the chunk size, one message beyond it, the schemas and channels repeated in it) and
  // its message index (16 bytes per message: at most one per 31-byte message record).
  const std::uint64_t chunk = chunk_size_ + record_bytes + schema_and_channel_bytes_;
  const std::uint64_t chunk_on_disk = chunk + chunk / 31 * 16 + 64 * channels_ + 4096;
  // The summary: schemas and channels again, statistics, one chunk index per chunk, offsets, footer.
  const mcap::Statistics& st = writer_.statistics();
  const std::uint64_t summary =
      8192 + 2 * schema_and_channel_bytes_ + (st.chunkCount + 2) * (128 + 10 * channels_) + 16 * channels_;
  // This message may close the chunk in progress; closing the file then writes the next one and the summary.
  const std::uint64_t end = sink_->size() + 2 * chunk_on_disk + summary;
  std::string why;
  if (sink_->reserve(end, why)) {
    return true;
  }
  error_ = fmt::format(
      "{}: {} (no room for the next {} bytes): recording stopped after {} messages; the file is complete up to "
      "there",
      path_, why, end - sink_->size(), messages_);
  return false;
}

bool RecordFile::write(std::uint16_t channel, std::uint32_t sequence, std::span<const std::uint8_t> data,
                       std::uint64_t log_time_ns, std::uint64_t publish_time_ns) {
  if (!error_.empty() || !sink_->error().empty()) {
    return false;
  }
  if (!reserve_for(data.size() + 64)) {
    return false;
  }
  mcap::Message m;
  m.channelId = channel;
  m.sequence = sequence;
  m.logTime = log_time_ns;
  m.publishTime = publish_time_ns;
  m.data = reinterpret_cast<const std::byte*>(data.data());
  m.dataSize = data.size();
  const mcap::Status s = writer_.write(m);
  if (!s.ok()) {
    error_ = fmt::format("{}: {}", path_, s.message);
    return false;
  }
  if (!sink_->error().empty()) {
    error_ = sink_->error();
    return false;
  }
  ++messages_;
  return true;
}

void RecordFile::close() {
  if (closed_) {
    return;
  }
  closed_ = true;
  writer_.close();
  if (error_.empty() && !sink_->error().empty()) {
    error_ = sink_->error();
  }
}

std::uint64_t RecordFile::bytes() const {
  return sink_->size();
}

}  // namespace ev4wd::spy
