#include "mcap_info.hpp"

#include <fmt/format.h>
#include <mcap/crc32.hpp>
#include <mcap/reader.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>

namespace ev4wd::spy {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

constexpr std::uint64_t kMagicBytes = 8;         // 0x89 "MCAP0\r\n", at both ends (MCAP spec, "Magic")
constexpr std::uint64_t kRecordHeaderBytes = 9;  // opcode (1) and record length (8)

std::string record_name(std::uint8_t opcode) {
  if (opcode >= 0x01 && opcode <= 0x0F) {
    return std::string(mcap::OpCodeString(static_cast<mcap::OpCode>(opcode)));
  }
  return fmt::format("unknown record (opcode 0x{:02x})", opcode);
}

/// Walks the records from the header to the footer; collects the metadata records. Throws McapFileError.
void check_structure(mcap::IReadable& in, const std::string& path, McapSummary& s) {
  const std::uint64_t size = in.size();
  std::byte* data = nullptr;
  if (size < 2 * kMagicBytes + kRecordHeaderBytes || in.read(&data, 0, kMagicBytes) != kMagicBytes ||
      std::memcmp(data, mcap::Magic, kMagicBytes) != 0) {
    throw McapFileError(fmt::format("{}: not an MCAP file (no MCAP magic at byte offset 0; {} bytes)", path, size));
  }
  std::uint64_t offset = kMagicBytes;
  bool first = true;
  for (;;) {
    if (offset + kRecordHeaderBytes > size) {
      throw McapFileError(fmt::format(
          "{}: truncated at byte offset {}: the file ends ({} bytes) inside a record header, before the footer", path,
          offset, size));
    }
    in.read(&data, offset, kRecordHeaderBytes);
    const auto opcode = static_cast<std::uint8_t>(data[0]);
    std::uint64_t length = 0;
    std::memcpy(&length, data + 1, sizeof length);  // little-endian (MCAP spec), as this host
    const std::string name = record_name(opcode);
    if (opcode == 0x00 || opcode > 0x0F) {
      throw McapFileError(fmt::format("{}: corrupted at byte offset {}: {} of length {}", path, offset, name, length));
    }
    if (first && opcode != static_cast<std::uint8_t>(mcap::OpCode::Header)) {
      throw McapFileError(
          fmt::format("{}: corrupted at byte offset {}: {} where the Header must be", path, offset, name));
    }
    first = false;
    if (length > size - offset - kRecordHeaderBytes) {
      throw McapFileError(fmt::format(
          "{}: truncated at byte offset {}: the {} record there ({} bytes) runs past the end of the file ({} bytes)",
          path, offset, name, kRecordHeaderBytes + length, size));
    }
    if (opcode == static_cast<std::uint8_t>(mcap::OpCode::Metadata)) {
      mcap::Record r;
      mcap::Metadata m;
      if (mcap::McapReader::ReadRecord(in, offset, &r).ok() && mcap::McapReader::ParseMetadata(r, &m).ok()) {
        s.metadata.emplace_back(m.name, std::map<std::string, std::string>(m.metadata.begin(), m.metadata.end()));
      }
    }
    const std::uint64_t next = offset + kRecordHeaderBytes + length;
    if (opcode == static_cast<std::uint8_t>(mcap::OpCode::Footer)) {
      if (next + kMagicBytes != size || in.read(&data, next, kMagicBytes) != kMagicBytes ||
          std::memcmp(data, mcap::Magic, kMagicBytes) != 0) {
        throw McapFileError(
            fmt::format("{}: corrupted at byte offset {}: the Footer is not followed by the closing "
                        "magic at the end of the file ({} bytes)",
                        path, next, size));
      }
      return;
    }
    offset = next;
  }
}

/// Decompresses every chunk and compares the CRC of its records with the one the Chunk record holds (MCAP spec,
/// "Chunk": 0 means none). Throws McapFileError naming the chunk's offset.
void verify_chunks(mcap::IReadable& in, const std::string& path, const std::vector<McapChunkInfo>& chunks) {
  mcap::BufferReader plain;
  mcap::ZStdReader zstd;
  mcap::LZ4Reader lz4;
  for (const McapChunkInfo& c : chunks) {
    mcap::Record r;
    mcap::Chunk chunk;
    if (!mcap::McapReader::ReadRecord(in, c.offset, &r).ok() || !mcap::McapReader::ParseChunk(r, &chunk).ok()) {
      throw McapFileError(
          fmt::format("{}: corrupted at byte offset {}: the Chunk record there cannot be parsed", path, c.offset));
    }
    mcap::ICompressedReader* d = chunk.compression == "zstd"  ? static_cast<mcap::ICompressedReader*>(&zstd)
                                 : chunk.compression == "lz4" ? static_cast<mcap::ICompressedReader*>(&lz4)
                                 : chunk.compression.empty()  ? static_cast<mcap::ICompressedReader*>(&plain)
                                                              : nullptr;
    if (d == nullptr) {
      throw McapFileError(fmt::format("{}: at byte offset {}: the Chunk record there has compression '{}'", path,
                                      c.offset, chunk.compression));
    }
    d->reset(chunk.records, chunk.compressedSize, chunk.uncompressedSize);
    std::byte* data = nullptr;
    if (!d->status().ok() || d->read(&data, 0, chunk.uncompressedSize) != chunk.uncompressedSize) {
      throw McapFileError(
          fmt::format("{}: corrupted at byte offset {}: the Chunk record there does not decompress "
                      "({}): {}",
                      path, c.offset, chunk.compression, d->status().message));
    }
    const std::uint32_t crc = mcap::internal::crc32Final(
        mcap::internal::crc32Update(mcap::internal::CRC32_INIT, data, chunk.uncompressedSize));
    if (chunk.uncompressedCrc != 0 && crc != chunk.uncompressedCrc) {
      throw McapFileError(
          fmt::format("{}: corrupted at byte offset {}: the Chunk record there holds records whose "
                      "CRC is 0x{:08x}, the record says 0x{:08x}",
                      path, c.offset, crc, chunk.uncompressedCrc));
    }
  }
}

std::string utc(std::uint64_t ns) {
  const auto secs = static_cast<std::time_t>(ns / 1000000000ULL);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  std::array<char, 32> b{};
  std::strftime(b.data(), b.size(), "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:09d}Z ({}.{:09d})", b.data(), ns % 1000000000ULL, ns / 1000000000ULL, ns % 1000000000ULL);
}

}  // namespace

McapSummary read_mcap_summary(const std::string& path, bool verify) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) {
    throw McapFileError(fmt::format("{}: cannot open ({})", path, std::strerror(errno)));
  }
  mcap::FileReader in(f.get());
  McapSummary s;
  s.path = path;
  s.file_bytes = in.size();
  check_structure(in, path, s);
  mcap::McapReader reader;
  if (const mcap::Status st = reader.open(in); !st.ok()) {
    throw McapFileError(fmt::format("{}: {}", path, st.message));
  }
  if (const mcap::Status st = reader.readSummary(mcap::ReadSummaryMethod::AllowFallbackScan); !st.ok()) {
    throw McapFileError(fmt::format("{}: summary: {}", path, st.message));
  }
  if (reader.header()) {
    s.library = reader.header()->library;
    s.profile = reader.header()->profile;
  }
  std::unordered_map<mcap::ChannelId, std::uint64_t> counts;
  if (const auto& st = reader.statistics()) {
    s.messages = st->messageCount;
    s.start_ns = st->messageStartTime;
    s.end_ns = st->messageEndTime;
    counts = st->channelMessageCounts;
  }
  for (const auto& c : reader.chunkIndexes()) {
    auto& k = s.compression[c.compression];
    ++k.chunks;
    k.compressed_bytes += c.compressedSize;
    k.uncompressed_bytes += c.uncompressedSize;
    s.chunks.push_back({c.chunkStartOffset, c.chunkLength, c.compression});
  }
  std::sort(s.chunks.begin(), s.chunks.end(), [](const auto& a, const auto& b) { return a.offset < b.offset; });
  if (verify) {
    verify_chunks(in, path, s.chunks);
    s.verified = true;
  }
  const auto schemas = reader.schemas();
  for (const auto& [id, sc] : schemas) {
    s.schemas.push_back({id, sc->name, sc->encoding, sc->data.size()});
  }
  for (const auto& [id, ch] : reader.channels()) {
    McapChannelInfo c;
    c.id = id;
    c.topic = ch->topic;
    c.message_encoding = ch->messageEncoding;
    c.schema_id = ch->schemaId;
    if (const auto it = schemas.find(ch->schemaId); it != schemas.end()) {
      c.schema_name = it->second->name;
      c.schema_encoding = it->second->encoding;
    }
    c.messages = counts.contains(id) ? counts.at(id) : 0;
    c.metadata = std::map<std::string, std::string>(ch->metadata.begin(), ch->metadata.end());
    s.channels.push_back(std::move(c));
  }
  std::sort(s.channels.begin(), s.channels.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  std::sort(s.schemas.begin(), s.schemas.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return s;
}

double McapSummary::duration_s() const {
  return end_ns > start_ns ? static_cast<double>(end_ns - start_ns) * 1e-9 : 0.0;
}

nlohmann::ordered_json McapSummary::json() const {
  const double d = duration_s();
  nlohmann::ordered_json j{{"path", path},       {"file_bytes", file_bytes}, {"library", library},
                           {"profile", profile}, {"messages", messages},     {"start_ns", start_ns},
                           {"end_ns", end_ns},   {"duration_s", d}};
  auto& comp = j["compression"] = nlohmann::ordered_json::object();
  for (const auto& [name, k] : compression) {
    comp[name.empty() ? "none" : name] = {
        {"chunks", k.chunks}, {"compressed_bytes", k.compressed_bytes}, {"uncompressed_bytes", k.uncompressed_bytes}};
  }
  auto& cks = j["chunks"] = nlohmann::ordered_json::array();
  for (const auto& c : chunks) {
    cks.push_back({{"offset", c.offset}, {"length", c.length}, {"compression", c.compression}});
  }
  auto& chs = j["channels"] = nlohmann::ordered_json::array();
  for (const auto& c : channels) {
    nlohmann::ordered_json o{{"id", c.id},
                             {"topic", c.topic},
                             {"message_encoding", c.message_encoding},
                             {"schema_id", c.schema_id},
                             {"schema", c.schema_id != 0 ? nlohmann::ordered_json(c.schema_name) : nullptr},
                             {"schema_encoding", c.schema_encoding},
                             {"messages", c.messages},
                             {"rate_hz", d > 0.0 ? static_cast<double>(c.messages) / d : 0.0},
                             {"metadata", c.metadata}};
    chs.push_back(std::move(o));
  }
  auto& scs = j["schemas"] = nlohmann::ordered_json::array();
  for (const auto& s : schemas) {
    scs.push_back({{"id", s.id}, {"name", s.name}, {"encoding", s.encoding}, {"bytes", s.bytes}});
  }
  auto& md = j["metadata"] = nlohmann::ordered_json::array();
  for (const auto& [name, kv] : metadata) {
    md.push_back({{"name", name}, {"values", kv}});
  }
  return j;
}

std::string McapSummary::text() const {
  const double d = duration_s();
  std::string t = fmt::format("file:        {} ({} bytes)\nlibrary:     {}\nprofile:     {}\nmessages:    {}\n", path,
                              file_bytes, library, profile, messages);
  t += fmt::format("duration:    {:.3f} s\nstart:       {}\nend:         {}\n", d, utc(start_ns), utc(end_ns));
  t += verified ? "verified:    every chunk decompressed, its CRC checked\n" : "";
  t += "compression:\n";
  for (const auto& [name, k] : compression) {
    const double ratio =
        k.uncompressed_bytes > 0
            ? 100.0 * (1.0 - static_cast<double>(k.compressed_bytes) / static_cast<double>(k.uncompressed_bytes))
            : 0.0;
    t += fmt::format("  {}: {} chunks, {} / {} bytes ({:.0f} %), {:.0f} bytes/s\n", name.empty() ? "none" : name,
                     k.chunks, k.uncompressed_bytes, k.compressed_bytes, ratio,
                     d > 0.0 ? static_cast<double>(k.compressed_bytes) / d : 0.0);
  }
  t += "channels:\n";
  for (const auto& c : channels) {
    const std::string schema =
        c.schema_id != 0
            ? fmt::format("{} [{}]", c.schema_name, c.schema_encoding)
            : "no schema" + (c.metadata.contains("no_schema") ? ": " + c.metadata.at("no_schema") : std::string());
    t += fmt::format("  ({}) {}  {} msgs ({:.2f} Hz) : {} [{}]\n", c.id, c.topic, c.messages,
                     d > 0.0 ? static_cast<double>(c.messages) / d : 0.0, schema, c.message_encoding);
  }
  t += "schemas:\n";
  for (const auto& s : schemas) {
    t += fmt::format("  ({}) {} [{}], {} bytes\n", s.id, s.name, s.encoding, s.bytes);
  }
  for (const auto& [name, kv] : metadata) {
    t += "metadata " + name + ":\n";
    for (const auto& [k, v] : kv) {
      t += fmt::format("  {}: {}\n", k, v);
    }
  }
  return t;
}

}  // namespace ev4wd::spy
