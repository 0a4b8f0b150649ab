// The file `ev4wd-spy record` writes: an MCAP file (foxglove/mcap's writer, third_party/mcap) with one channel per
// DDS topic and partition, the samples' serialized bytes as message data (`cdr`), the type's IDL as the channel's
// `omgidl` schema (or no schema where the type is not known), chunked and compressed, with the index and summary
// sections. Disk space is reserved ahead of what is written (fallocate) by enough to close the file: when the disk
// fills (or the file size limit is reached), the recording stops before the message that would not fit, and the
// file is finished, valid, with everything up to there. docs/recording.md.
#pragma once

#include <mcap/writer.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

namespace ev4wd::spy {

/// The file cannot be created or written: the message names the path.
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ChannelSpec {
  std::string topic;      // the MCAP topic: the DDS topic, "PARTITION/TOPIC" in a partition
  std::string dds_topic;  // the DDS topic name
  std::string partition;  // "" : the default partition
  std::string type_name;  // the DDS type name (the schema's name)
  std::string idl;        // the schema (omgidl); empty: a channel without schema
  std::string why_no_schema;
  std::string writer_qos;  // one line (qos_view.hpp)
};

struct RecordFileOptions {
  std::string path;
  mcap::Compression compression = mcap::Compression::Zstd;
  std::uint64_t chunk_size = mcap::DefaultChunkSize;
  std::map<std::string, std::string> metadata;  // a Metadata record "ev4wd-spy" (command, domain, host)
};

class RecordFile {
 public:
  /// Creates (truncates) the file and writes the header. Throws RecordError.
  explicit RecordFile(const RecordFileOptions& o);
  /// Closes (finishes) the file if close() was not called.
  ~RecordFile();
  RecordFile(const RecordFile&) = delete;
  RecordFile& operator=(const RecordFile&) = delete;

  /// A new channel (and its schema, shared by the channels of one type and IDL); returns its id.
  std::uint16_t add_channel(const ChannelSpec& c);
  /// Appends one message. False: the disk (or the file size limit) has no room for it: nothing was written, the
  /// file can still be closed with everything before; `error()` says why.
  bool write(std::uint16_t channel, std::uint32_t sequence, std::span<const std::uint8_t> data,
             std::uint64_t log_time_ns, std::uint64_t publish_time_ns);
  /// Writes the last chunk, the summary and the footer; truncates the space reserved beyond them.
  void close();

  /// The first problem ("" none): the disk full (the file is valid up to there) or a failed write (it is not).
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::uint64_t bytes() const;
  [[nodiscard]] std::uint64_t messages() const { return messages_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  class Sink;
  /// Makes sure the disk holds room for writing `record_bytes` more and then closing; false if it cannot.
  bool reserve_for(std::uint64_t record_bytes);

  std::string path_;
  std::uint64_t chunk_size_;
  std::unique_ptr<Sink> sink_;
  mcap::McapWriter writer_;
  std::map<std::pair<std::string, std::string>, mcap::SchemaId> schemas_;  // (name, idl) -> id
  std::uint64_t schema_and_channel_bytes_ = 0;
  std::uint64_t channels_ = 0;
  std::uint64_t messages_ = 0;
  std::string error_;
  bool closed_ = false;
};

/// "zstd" | "lz4" | "none"; throws std::invalid_argument.
mcap::Compression parse_compression(const std::string& name);

}  // namespace ev4wd::spy
