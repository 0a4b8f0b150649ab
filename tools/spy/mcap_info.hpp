// What an MCAP file holds, as `mcap info` shows it: library, profile, messages, start, end and duration, chunks per
// compression, every channel with its schema, message count and rate, every schema, the metadata records. The
// file's structure is checked first, record by record from the header to the footer (foxglove/mcap's reader,
// third_party/mcap): a truncated or corrupted file is refused naming the byte offset and the record where it
// breaks; with `verify`, every chunk is also decompressed and checked against its CRC (a byte changed inside a
// chunk is refused naming the chunk). docs/recording.md.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ev4wd::spy {

/// A file that is not a complete MCAP file: names the file, the byte offset and the record.
class McapFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct McapChannelInfo {
  std::uint16_t id = 0;
  std::string topic;
  std::string message_encoding;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string schema_name;
  std::string schema_encoding;
  std::uint64_t messages = 0;
  std::map<std::string, std::string> metadata;
};

struct McapSchemaInfo {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::uint64_t bytes = 0;
};

struct McapChunkStats {
  std::uint64_t chunks = 0;
  std::uint64_t compressed_bytes = 0;
  std::uint64_t uncompressed_bytes = 0;
};

struct McapChunkInfo {
  std::uint64_t offset = 0;  // of the Chunk record
  std::uint64_t length = 0;  // the record's, header included
  std::string compression;
};

struct McapSummary {
  std::string path;
  std::uint64_t file_bytes = 0;
  std::string library;
  std::string profile;
  std::uint64_t messages = 0;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::map<std::string, McapChunkStats> compression;  // by compression name ("" : none)
  std::vector<McapChunkInfo> chunks;                  // in file order
  bool verified = false;                              // every chunk decompressed and its CRC checked
  std::vector<McapChannelInfo> channels;              // by id
  std::vector<McapSchemaInfo> schemas;                // by id
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;

  [[nodiscard]] double duration_s() const;
  [[nodiscard]] nlohmann::ordered_json json() const;
  [[nodiscard]] std::string text() const;
};

/// Checks the file's structure (and, with `verify`, every chunk) and reads its summary. Throws McapFileError.
McapSummary read_mcap_summary(const std::string& path, bool verify = false);

}  // namespace ev4wd::spy
