// ev4wd-spy record and info against readers that are not ours: Foxglove's MCAP and IDL libraries for Node
// (tests/tools/mcap-reader, pinned by its package-lock.json) read every message of a recording and decode it with
// the file's own omgidl schema. A lockstep run started by the launcher is recorded and every traced step's fields
// equal trace.csv; the foreign probe (plain Cyclone C, its own IDL) is recorded and decoded; a file size limit
// (a full disk to the recorder) ends the recording with a valid file; a truncated file is refused naming the byte
// offset and the record. Every process in its own group, killed and reaped by PID even when an assertion fails;
// private domain; no timing assertions.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include "idl_text.hpp"
#include "mcap_file.hpp"
#include "process.hpp"
#include "spy_helpers.hpp"

namespace {

using namespace ev4wd;
using namespace ev4wd::testing;

// ---- helpers --------------------------------------------------------------------------------------------------

std::string config_path(const std::string& file) {
  return std::string(EV4WD_CYCLONEDDS_DIR) + "/" + file;
}

/// A second private domain, for what a replay writes.
int replay_domain() {
  return 100 + private_domain();
}

/// `ev4wd-spy record --domain D --out FILE ARGS...` started (stdout and stderr to `log`) and waited for until it
/// is on the domain.
std::unique_ptr<ProcessGroup> start_recorder(const std::string& file, const std::string& log,
                                             std::vector<std::string> args, std::vector<std::string> prefix = {},
                                             int domain = private_domain()) {
  std::vector<std::string> a = std::move(prefix);
  a.insert(a.end(), {bin("ev4wd-spy"), "record", "--domain", std::to_string(domain), "--out", file, "--dds-config",
                     config_path("single-host.xml")});
  a.insert(a.end(), args.begin(), args.end());
  auto p = std::make_unique<ProcessGroup>(a, log);
  EXPECT_TRUE(wait_for_log(log, "ev4wd-spy record: recording domain", std::chrono::seconds(60))) << log;
  return p;
}

/// `ev4wd-spy info FILE [--json]`: exit code, and what it printed (stdout and stderr) in `out`.
int run_info(const std::string& file, const std::string& out, bool json = true) {
  std::vector<std::string> a{bin("ev4wd-spy"), "info", file};
  if (json) {
    a.emplace_back("--json");
  }
  ProcessGroup p(a, out);
  return p.wait(std::chrono::seconds(60));
}

struct ReadBack {
  std::vector<nlohmann::json> channels;                         // kind "channel"
  std::map<std::string, std::vector<nlohmann::json>> messages;  // kind "message", by topic, in file order
  nlohmann::json read;                                          // kind "read" (with a window)
  std::string problem;                                          // non-empty: the reader failed (its output)
};

/// Skips the test when the reader could not be installed because the npm registry is out of reach (the fixture
/// SpyMcap.ReaderInstalled says why, and is skipped itself); any other install failure fails the fixture.
#define SKIP_WITHOUT_FOXGLOVE_READER()                                                    \
  do {                                                                                    \
    if (std::filesystem::exists(EV4WD_MCAP_READER_UNREACHABLE)) {                         \
      GTEST_SKIP() << file_text(EV4WD_MCAP_READER_UNREACHABLE) << ": no Foxglove reader"; \
    }                                                                                     \
  } while (false)

/// Foxglove's reader (mcap-reader/read.js) over `file`; with `data`, every message's bytes too (base64); with a
/// `window` (log times, ns), only the messages in it, read through the file's indexes.
ReadBack read_with_foxglove(const std::string& file, const std::string& dir, bool data = false,
                            std::pair<std::uint64_t, std::uint64_t> window = {0, 0}) {
  ReadBack r;
  const std::string out =
      dir + "/" + std::filesystem::path(file).filename().string() + (window.second > 0 ? ".window" : "") + ".jsonl";
  std::vector<std::string> a{EV4WD_NODE, EV4WD_MCAP_READER, file};
  if (data) {
    a.emplace_back("--data");
  }
  if (window.second > 0) {
    a.insert(a.end(), {"--window", std::to_string(window.first), std::to_string(window.second)});
  }
  ProcessGroup p(a, out);
  const int rc = p.wait(std::chrono::seconds(300));
  std::ifstream f(out);
  for (std::string line; std::getline(f, line);) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      r.problem += line + "\n";
      continue;
    }
    if (j["kind"] == "channel") {
      r.channels.push_back(std::move(j));
    } else if (j["kind"] == "read") {
      r.read = std::move(j);
    } else {
      r.messages[j["topic"].get<std::string>()].push_back(std::move(j));
    }
  }
  if (rc != 0) {
    r.problem += "exit code " + std::to_string(rc);
  }
  return r;
}

const nlohmann::json* channel_named(const nlohmann::json& info, const std::string& topic) {
  for (const auto& c : info["channels"]) {
    if (c["topic"] == topic) {
      return &c;
    }
  }
  return nullptr;
}

/// Whether `got` is `traced` as trace.csv prints it (9 significant digits).
bool same_as_traced(double got, double traced) {
  return std::fabs(got - traced) <= 1e-8 * std::fabs(traced) + 1e-300;
}

/// The probe's Reading of sequence number `seq` (probe/probe.c).
void expect_probe_reading(const nlohmann::json& v) {
  const auto seq = v["seq"].get<std::uint64_t>();
  EXPECT_EQ(v["sensor"], 7);
  EXPECT_EQ(v["label"], "reading-" + std::to_string(seq));
  ASSERT_EQ(v["values"].size(), 3U);
  EXPECT_EQ(v["values"][0].get<double>(), static_cast<double>(seq));
  EXPECT_EQ(v["values"][1].get<double>(), static_cast<double>(seq) / 2.0);
  EXPECT_EQ(v["values"][2].get<double>(), -1.25);
  EXPECT_EQ(v["samples"].size(), seq % 3);
  EXPECT_EQ(v["mood"], seq % 3) << "enums are numbers in Foxglove's reader";
  EXPECT_EQ(v["where"]["x"].get<double>(), 1.5);
  EXPECT_EQ(v["where"]["y"].get<double>(), -2.25);
}

// ---- without DDS ----------------------------------------------------------------------------------------------

std::shared_ptr<spy::TypeNode> node(spy::TypeNode::Kind k, const char* name = "") {
  auto n = std::make_shared<spy::TypeNode>();
  n->kind = k;
  n->name = name;
  return n;
}

// Every named type before its first use, each in its modules, closed and reopened as the scope changes; the
// extensibility, @key, @optional and (mutable) @id of the type tree; arrays' dimensions after the member's name.
TEST(SpyMcap, IdlDeclaresEveryTypeInItsModulesBeforeItsUse) {
  using K = spy::TypeNode::Kind;
  auto mood = node(K::kEnum, "a::Mood");
  mood->names = {{0, "CALM"}, {1, "BUSY"}};
  auto inner = node(K::kStruct, "a::b::Inner");
  inner->extensibility = spy::TypeNode::Extensibility::kAppendable;
  inner->members = {{"level", 0, false, false, node(K::kInt16)}};
  auto arr = node(K::kArray);
  arr->element = node(K::kFloat64);
  arr->dims = {3};
  auto seq = node(K::kSequence);
  seq->element = inner;
  seq->bound = 5;
  auto str = node(K::kString);
  str->bound = 8;
  auto outer = node(K::kStruct, "c::Outer");
  outer->extensibility = spy::TypeNode::Extensibility::kMutable;
  outer->members = {{"id", 0, false, true, node(K::kUInt16)},
                    {"mood", 1, false, false, mood},
                    {"inner", 2, false, false, inner},
                    {"v", 3, false, false, arr},
                    {"list", 4, false, false, seq},
                    {"s", 5, false, false, str},
                    {"maybe", 6, true, false, node(K::kInt32)}};
  EXPECT_EQ(spy::idl_text(*outer),
            "module a {\n"
            "  enum Mood { CALM, BUSY };\n"
            "  module b {\n"
            "    @appendable\n"
            "    struct Inner {\n"
            "      short level;\n"
            "    };\n"
            "  };\n"
            "};\n"
            "module c {\n"
            "  @mutable\n"
            "  struct Outer {\n"
            "    @id(0) @key unsigned short id;\n"
            "    @id(1) a::Mood mood;\n"
            "    @id(2) a::b::Inner inner;\n"
            "    @id(3) double v[3];\n"
            "    @id(4) sequence<a::b::Inner, 5> list;\n"
            "    @id(5) string<8> s;\n"
            "    @id(6) @optional long maybe;\n"
            "  };\n"
            "};\n");
  auto with_union = node(K::kStruct, "Tagged");
  auto u = node(K::kUnsupported);
  u->why = "union Choice";
  with_union->members = {{"choice", 0, false, false, u}};
  try {
    spy::idl_text(*with_union);
    ADD_FAILURE() << "a union has no IDL in the type tree";
  } catch (const spy::IdlError& e) {
    EXPECT_NE(std::string(e.what()).find("union Choice"), std::string::npos) << e.what();
  }
}

// A file written by record's writer, cut short: info refuses it naming the byte offset and the record where it
// breaks; whole, info reads it.
TEST(SpyMcap, InfoRefusesATruncatedFileNamingTheOffsetAndTheRecord) {
  const std::string dir = temp_dir("mcap-truncated");
  const std::string whole = dir + "/whole.mcap";
  {
    spy::RecordFileOptions o;
    o.path = whole;
    o.chunk_size = 4096;  // several chunks
    spy::RecordFile f(o);
    spy::ChannelSpec c;
    c.topic = c.dds_topic = c.type_name = "t";
    c.idl = "struct t { unsigned long long n; };\n";
    const std::uint16_t id = f.add_channel(c);
    for (std::uint32_t i = 0; i < 2000; ++i) {
      std::vector<std::uint8_t> cdr{0x00, 0x01, 0x00, 0x00};
      for (int b = 0; b < 8; ++b) {
        cdr.push_back(static_cast<std::uint8_t>((std::uint64_t{i} * 2654435761U) >> (8 * b)));  // little compression
      }
      ASSERT_TRUE(f.write(id, i, cdr, 1000000000ULL + i * 1000000ULL, 1000000000ULL + i * 1000000ULL));
    }
    f.close();
    EXPECT_EQ(f.error(), "");
  }
  ASSERT_EQ(run_info(whole, dir + "/whole.json"), 0) << file_text(dir + "/whole.json");
  const auto info = nlohmann::json::parse(file_text(dir + "/whole.json"));
  EXPECT_EQ(info["messages"], 2000U);
  EXPECT_GT(info["compression"]["zstd"]["chunks"].get<int>(), 1);
  ASSERT_EQ(info["channels"].size(), 1U);
  EXPECT_EQ(info["channels"][0]["messages"], 2000U);
  EXPECT_NEAR(info["duration_s"].get<double>(), 1.999, 1e-9);

  const auto size = std::filesystem::file_size(whole);
  const std::string cut = dir + "/cut.mcap";
  std::filesystem::copy_file(whole, cut);
  std::filesystem::resize_file(cut, size / 2);
  ASSERT_EQ(run_info(cut, dir + "/cut.txt"), 1);
  const std::string said = file_text(dir + "/cut.txt");
  const std::regex named(
      R"(cut\.mcap: truncated at byte offset (\d+): the (\w+) record there \((\d+) bytes\) runs past )"
      R"(the end of the file \((\d+) bytes\))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(said, m, named)) << said;
  const auto offset = std::stoull(m[1]);
  EXPECT_LT(offset, size / 2);
  EXPECT_GT(offset + std::stoull(m[3]), size / 2);
  EXPECT_TRUE(m[2] == "Chunk" || m[2] == "MessageIndex") << said;
  EXPECT_EQ(std::stoull(m[4]), size / 2);

  // The record that runs past the end starts at `offset`: in the whole file, its opcode overwritten.
  std::filesystem::copy_file(whole, cut, std::filesystem::copy_options::overwrite_existing);
  {
    std::fstream f(cut, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset));
    f.put(static_cast<char>(0x7f));
  }
  ASSERT_EQ(run_info(cut, dir + "/bad-opcode.txt"), 1);
  EXPECT_NE(file_text(dir + "/bad-opcode.txt")
                .find("corrupted at byte offset " + std::to_string(offset) + ": unknown record (opcode 0x7f)"),
            std::string::npos)
      << file_text(dir + "/bad-opcode.txt");
  // A byte changed inside the second chunk: the structure is whole (info reads it), the chunk's CRC is not
  // (info --verify and replay refuse it, naming the chunk).
  ASSERT_GE(info["chunks"].size(), 2U);
  const auto chunk = info["chunks"][1]["offset"].get<std::uint64_t>();
  ASSERT_GT(info["chunks"][1]["length"].get<std::uint64_t>(), 300U);
  std::filesystem::copy_file(whole, cut, std::filesystem::copy_options::overwrite_existing);
  {
    std::fstream f(cut, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(chunk + 200));
    const int b = f.get();
    f.seekp(static_cast<std::streamoff>(chunk + 200));
    f.put(static_cast<char>(b ^ 0xff));
  }
  EXPECT_EQ(run_info(cut, dir + "/flipped.json"), 0) << "the records' headers are intact";
  {
    ProcessGroup p({bin("ev4wd-spy"), "info", cut, "--verify"}, dir + "/flipped.txt");
    ASSERT_EQ(p.wait(std::chrono::seconds(60)), 1);
  }
  EXPECT_NE(file_text(dir + "/flipped.txt")
                .find("corrupted at byte offset " + std::to_string(chunk) +
                      ": the Chunk record there holds records "
                      "whose CRC is"),
            std::string::npos)
      << file_text(dir + "/flipped.txt");
  {
    ProcessGroup p({bin("ev4wd-spy"), "replay", cut, "--domain", std::to_string(private_domain()), "--dds-config",
                    config_path("single-host.xml"), "--wait", "0"},
                   dir + "/flipped-replay.txt");
    ASSERT_EQ(p.wait(std::chrono::seconds(60)), 1);
  }
  EXPECT_NE(file_text(dir + "/flipped-replay.txt").find("corrupted at byte offset " + std::to_string(chunk)),
            std::string::npos)
      << file_text(dir + "/flipped-replay.txt");
  {
    ProcessGroup p({bin("ev4wd-spy"), "info", whole, "--verify"}, dir + "/verified.txt");
    ASSERT_EQ(p.wait(std::chrono::seconds(60)), 0) << file_text(dir + "/verified.txt");
  }
  EXPECT_NE(file_text(dir + "/verified.txt").find("every chunk decompressed, its CRC checked"), std::string::npos);

  std::filesystem::copy_file(whole, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, size - 3);  // the closing magic cut
  ASSERT_EQ(run_info(cut, dir + "/cut3.txt"), 1);
  EXPECT_NE(file_text(dir + "/cut3.txt").find("not followed by the closing magic"), std::string::npos)
      << file_text(dir + "/cut3.txt");
  std::filesystem::resize_file(cut, 5);
  ASSERT_EQ(run_info(cut, dir + "/cut5.txt"), 1);
  EXPECT_NE(file_text(dir + "/cut5.txt").find("not an MCAP file"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Bad command lines exit 2 with a message naming the option; a file that cannot be read exits 1 naming it.
TEST(SpyMcap, BadCommandLinesAndMissingFilesAreRefused) {
  const std::string dir = temp_dir("mcap-bad");
  const std::string log = dir + "/out.txt";
  const std::string domain = std::to_string(private_domain());
  std::ofstream(dir + "/empty.mcap").close();
  const std::vector<std::pair<std::vector<std::string>, std::string>> usage{
      {{"record", "--domain", domain}, "--out"},
      {{"record", "--domain", domain, "--out", dir + "/x.mcap", "--compression", "xz"}, "--compression"},
      {{"record", "--domain", domain, "--out", dir + "/x.mcap", "--chunk-size", "10"}, "--chunk-size"},
      {{"info"}, "FILE"},
      {{"replay", dir + "/absent.mcap", "--domain", domain}, "absent.mcap"},
      {{"replay", dir + "/empty.mcap", "--rate", "0"}, "--rate"},
  };
  for (const auto& [args, named] : usage) {
    std::vector<std::string> a{bin("ev4wd-spy")};
    a.insert(a.end(), args.begin(), args.end());
    ProcessGroup p(a, log);
    EXPECT_EQ(p.wait(std::chrono::seconds(30)), 2) << args[0] << ": " << file_text(log);
    EXPECT_NE(file_text(log).find(named), std::string::npos) << file_text(log);
  }
  ASSERT_EQ(run_info(dir + "/absent.mcap", log), 1);
  EXPECT_NE(file_text(log).find("absent.mcap: cannot open"), std::string::npos) << file_text(log);
  {
    ProcessGroup p({bin("ev4wd-spy"), "record", "--domain", domain, "--out", dir + "/no/such/dir/x.mcap"}, log);
    EXPECT_EQ(p.wait(std::chrono::seconds(60)), 1);
    EXPECT_NE(file_text(log).find("no/such/dir/x.mcap: cannot create"), std::string::npos) << file_text(log);
  }
  std::filesystem::remove_all(dir);
}

// ---- the foreign probe ----------------------------------------------------------------------------------------

// Every probe topic is recorded; the appendable Reading (key, string, array, sequence, enum, nested final struct)
// is decoded by Foxglove's reader from the file's own schema for every message; the union type and the writer
// without type information are raw bytes on channels without schema, and info says why. SIGTERM finishes the file.
TEST(SpyMcap, ForeignProbeIsRecordedAndDecodedByFoxglovesReader) {
  SKIP_WITHOUT_FOXGLOVE_READER();
  const std::string dir = temp_dir("mcap-probe");
  const std::string file = dir + "/probe.mcap";
  Probe probe(dir);
  {
    auto rec = start_recorder(file, dir + "/record.log", {"--topic", "probe_.*", "--compression", "lz4"});
    ASSERT_TRUE(wait_for_log(dir + "/record.log", "ev4wd-spy record: 3 s,", std::chrono::seconds(60)))
        << file_text(dir + "/record.log");
    rec->terminate();
    ASSERT_EQ(rec->wait(std::chrono::seconds(30)), 0) << file_text(dir + "/record.log");
  }
  EXPECT_EQ(probe.stop(), 0);
  ASSERT_EQ(run_info(file, dir + "/info.json"), 0) << file_text(dir + "/info.json");
  const auto info = nlohmann::json::parse(file_text(dir + "/info.json"));
  EXPECT_EQ(info["compression"].begin().key(), "lz4");
  const nlohmann::json* readings = channel_named(info, "probe_Readings");
  ASSERT_NE(readings, nullptr) << info.dump(1);
  EXPECT_EQ((*readings)["schema"], "probe::Reading");
  EXPECT_EQ((*readings)["schema_encoding"], "omgidl");
  EXPECT_EQ((*readings)["message_encoding"], "cdr");
  EXPECT_GT((*readings)["messages"].get<int>(), 10);
  const nlohmann::json* tagged = channel_named(info, "probe_Tagged");
  ASSERT_NE(tagged, nullptr);
  EXPECT_TRUE((*tagged)["schema"].is_null());
  EXPECT_NE((*tagged)["metadata"]["no_schema"].get<std::string>().find("union probe::Choice"), std::string::npos);
  const nlohmann::json* bare = channel_named(info, "probe_Bare");
  ASSERT_NE(bare, nullptr);
  EXPECT_TRUE((*bare)["schema"].is_null());
  EXPECT_NE((*bare)["metadata"]["no_schema"].get<std::string>().find("no type information"), std::string::npos);
  ASSERT_EQ(run_info(file, dir + "/info.txt", false), 0);
  EXPECT_NE(file_text(dir + "/info.txt").find("probe_Bare  "), std::string::npos);
  EXPECT_NE(file_text(dir + "/info.txt").find("no schema: raw bytes, the type is not known"), std::string::npos)
      << file_text(dir + "/info.txt");

  ReadBack r = read_with_foxglove(file, dir);
  ASSERT_EQ(r.problem, "");
  ASSERT_EQ(r.messages["probe_Readings"].size(), (*readings)["messages"].get<std::size_t>());
  std::uint64_t previous = 0;
  for (const auto& msg : r.messages["probe_Readings"]) {
    ASSERT_TRUE(msg.contains("value")) << msg.dump();
    expect_probe_reading(msg["value"]);
    const auto seq = msg["value"]["seq"].get<std::uint64_t>();
    EXPECT_TRUE(&msg == &r.messages.at("probe_Readings").front() || seq > previous) << "in the order written";
    previous = seq;
    EXPECT_EQ(msg["size"].get<int>() % 4, 0) << "the serialized sample with its encapsulation header";
  }
  for (const char* raw : {"probe_Tagged", "probe_Bare"}) {
    ASSERT_FALSE(r.messages[raw].empty()) << raw;
    for (const auto& msg : r.messages[raw]) {
      EXPECT_FALSE(msg.contains("value")) << "no schema: raw bytes";
      EXPECT_GT(msg["size"].get<int>(), 4);
    }
  }
  // The mutable Changing: Foxglove's reader (omgidl-serialization 1.0.3) reads a mutable type's members in
  // declaration order and refuses a sample whose optional member is absent (odd seq: the probe leaves `maybe`
  // out); every sample it reads has the probe's values.
  std::size_t decoded = 0;
  for (const auto& msg : r.messages["probe_Changing"]) {
    if (!msg.contains("value")) {
      EXPECT_NE(msg["error"].get<std::string>().find("EMHEADER"), std::string::npos) << msg.dump();
      continue;
    }
    const auto& v = msg["value"];
    const auto id = v["id"].get<int>();
    EXPECT_EQ(id % 2, 0);
    EXPECT_EQ(v["maybe"].get<double>(), id / 4.0);
    EXPECT_EQ(v["name"], "changing");
    EXPECT_EQ(v["inner"]["level"], 7);
    EXPECT_EQ(v["inner"]["tag"], "in");
    ++decoded;
  }
  EXPECT_GT(decoded, 0U);
  std::filesystem::remove_all(dir);
}

// The file size limit (RLIMIT_FSIZE: what a full disk is to the recorder, EFBIG instead of ENOSPC) is reached: the
// recording stops with an error naming the file, and the file is valid (info and Foxglove's reader read it whole).
TEST(SpyMcap, AFullDiskEndsTheRecordingWithAValidFileAndAnErrorNamingIt) {
  SKIP_WITHOUT_FOXGLOVE_READER();
  const std::string dir = temp_dir("mcap-full");
  const std::string file = dir + "/full.mcap";
  constexpr int kLimitBytes = 40000;
  Probe probe(dir);
  int rc = 0;
  {
    auto rec = start_recorder(file, dir + "/record.log",
                              {"--topic", "probe_Readings", "--chunk-size", "1024", "--duration", "120"},
                              {"/usr/bin/prlimit", "--fsize=" + std::to_string(kLimitBytes)});
    rc = rec->wait(std::chrono::seconds(150));
  }
  EXPECT_EQ(probe.stop(), 0);
  const std::string log = file_text(dir + "/record.log");
  ASSERT_EQ(rc, 1) << log;
  EXPECT_NE(log.find(file + ": File too large"), std::string::npos) << log;
  EXPECT_NE(log.find("the file is complete up to there"), std::string::npos) << log;
  EXPECT_LE(std::filesystem::file_size(file), static_cast<std::uintmax_t>(kLimitBytes));
  ASSERT_EQ(run_info(file, dir + "/info.json"), 0) << file_text(dir + "/info.json");
  const auto info = nlohmann::json::parse(file_text(dir + "/info.json"));
  EXPECT_GT(info["messages"].get<int>(), 20);
  int chunks = 0;
  for (const auto& [kind, k] : info["compression"].items()) {
    chunks += k["chunks"].get<int>();  // chunks this small stay uncompressed
  }
  EXPECT_GT(chunks, 2);
  ReadBack r = read_with_foxglove(file, dir);
  ASSERT_EQ(r.problem, "");
  ASSERT_EQ(r.messages["probe_Readings"].size(), info["messages"].get<std::size_t>());
  for (const auto& msg : r.messages["probe_Readings"]) {
    expect_probe_reading(msg["value"]);
  }
  std::filesystem::remove_all(dir);
}

// A recording of the probe replayed onto another domain at its timing, recorded there: every channel's messages,
// byte for byte, in their order. A truncated recording is refused naming the offset.
TEST(SpyMcap, ReplayRepublishesEveryMessageByteForByte) {
  SKIP_WITHOUT_FOXGLOVE_READER();
  const std::string dir = temp_dir("mcap-replay");
  const std::string src = dir + "/src.mcap";
  const std::string dst = dir + "/dst.mcap";
  {
    Probe probe(dir);
    auto rec = start_recorder(src, dir + "/record-src.log", {"--topic", "probe_.*", "--duration", "2"});
    ASSERT_EQ(rec->wait(std::chrono::seconds(60)), 0) << file_text(dir + "/record-src.log");
    EXPECT_EQ(probe.stop(), 0);
  }
  {
    auto rec = start_recorder(dst, dir + "/record-dst.log", {"--topic", "probe_.*"}, {}, replay_domain());
    ProcessGroup replay({bin("ev4wd-spy"), "replay", src, "--domain", std::to_string(replay_domain()), "--dds-config",
                         config_path("single-host.xml"), "--wait", "10"},
                        dir + "/replay.log");
    ASSERT_EQ(replay.wait(std::chrono::seconds(120)), 0) << file_text(dir + "/replay.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(rec->pid(), SIGINT);
    ASSERT_EQ(rec->wait(std::chrono::seconds(60)), 0) << file_text(dir + "/record-dst.log");
  }
  ReadBack a = read_with_foxglove(src, dir, true);
  ReadBack b = read_with_foxglove(dst, dir, true);
  ASSERT_EQ(a.problem, "");
  ASSERT_EQ(b.problem, "");
  std::size_t compared = 0;
  for (const char* topic : {"probe_Readings", "probe_Changing", "probe_Tagged", "probe_Bare"}) {
    const auto& x = a.messages[topic];
    const auto& y = b.messages[topic];
    ASSERT_FALSE(x.empty()) << topic;
    ASSERT_EQ(y.size(), x.size()) << topic;
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_EQ(y[i]["data"], x[i]["data"]) << topic << " message " << i;
      ++compared;
    }
  }
  EXPECT_GT(compared, 40U);
  const std::string cut = dir + "/cut.mcap";
  std::filesystem::copy_file(src, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(src) / 2);
  ProcessGroup refused({bin("ev4wd-spy"), "replay", cut, "--domain", std::to_string(replay_domain()), "--dds-config",
                        config_path("single-host.xml"), "--wait", "0"},
                       dir + "/refused.log");
  ASSERT_EQ(refused.wait(std::chrono::seconds(60)), 1);
  EXPECT_NE(file_text(dir + "/refused.log").find("truncated at byte offset"), std::string::npos)
      << file_text(dir + "/refused.log");
  std::filesystem::remove_all(dir);
}

// ---- a lockstep run -------------------------------------------------------------------------------------------

// The recorder on the domain before the run; a 3 s lockstep run (static-qp, accel-lanechange-decel) started by the
// launcher; SIGINT once it is over. Every step of every per-step topic is in the file (steps x writers per channel,
// WheelState in each wheel's partition), and at every traced step the fields Foxglove's reader decodes equal
// trace.csv: VehicleState, MotionDemand, AllocatorStatus, PlantStep of step k and WheelState of k + 1 (what the
// wheel did over step k).
TEST(SpyMcap, LockstepRunIsRecordedAndEveryTracedStepEqualsTheTrace) {
  SKIP_WITHOUT_FOXGLOVE_READER();
  const std::string dir = temp_dir("mcap-lockstep");
  const std::string file = dir + "/run.mcap";
  {
    auto rec = start_recorder(file, dir + "/record.log", {});
    std::vector<std::string> a =
        launcher_args("lockstep", "accel-lanechange-decel", "static-qp", "3", dir + "/run", "single-host-batch.xml");
    a.insert(a.end(), {"--timeout", "150"});
    ProcessGroup up(a, dir + "/launch.log");
    ASSERT_EQ(up.wait(std::chrono::seconds(170)), 0) << "see " << dir;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last samples taken
    kill(rec->pid(), SIGINT);
    ASSERT_EQ(rec->wait(std::chrono::seconds(60)), 0) << file_text(dir + "/record.log");
  }
  const auto summary = read_json(dir + "/run/summary.json");
  const auto steps = summary["steps"].get<std::size_t>();
  ASSERT_EQ(run_info(file, dir + "/info.json"), 0) << file_text(dir + "/info.json");
  const auto info = nlohmann::json::parse(file_text(dir + "/info.json"));
  const std::vector<std::string> wheels{"fl", "fr", "rl", "rr"};
  std::map<std::string, std::size_t> expected{{"ev4wd_VehicleState", steps},
                                              {"ev4wd_MotionDemand", steps},
                                              {"ev4wd_AllocatorStatus", steps},
                                              {"ev4wd_PlantStep", steps}};
  for (const auto& w : wheels) {
    expected["ev4wd_WheelCommand_" + w] = steps;
    expected[w + "/ev4wd_WheelState"] = steps + 1;  // steps 0 .. steps: the state after the last step too
  }
  for (const auto& [topic, n] : expected) {
    const nlohmann::json* c = channel_named(info, topic);
    ASSERT_NE(c, nullptr) << topic << " in " << info.dump(1);
    // The spy reads best effort (it never slows the system): on a loaded machine a few samples can be lost before
    // the recorder takes them, never added. All of them on a quiet machine; at least 90 % asserted.
    const auto got = (*c)["messages"].get<std::size_t>();
    EXPECT_LE(got, n) << topic << ": steps x writers (1 writer)";
    EXPECT_GE(got, n * 9 / 10) << topic << ": steps x writers (1 writer)";
    RecordProperty(topic + "_messages", std::to_string(got) + " of " + std::to_string(n));
    EXPECT_EQ((*c)["schema_encoding"], "omgidl") << topic;
  }
  EXPECT_EQ(channel_named(info, "fl/ev4wd_WheelState")->at("metadata").at("partition"), "fl");

  ReadBack r = read_with_foxglove(file, dir);
  ASSERT_EQ(r.problem, "");
  // By topic and step.
  std::map<std::string, std::map<std::uint64_t, const nlohmann::json*>> at;
  for (const auto& [topic, n] : expected) {
    const auto it = r.messages.find(topic);
    ASSERT_NE(it, r.messages.end()) << topic;
    EXPECT_LE(it->second.size(), n) << topic;
    EXPECT_GE(it->second.size(), n * 9 / 10) << topic;
    for (const auto& msg : it->second) {
      ASSERT_TRUE(msg.contains("value")) << msg.dump();
      at[topic][msg["value"]["step"].get<std::uint64_t>()] = &msg["value"];
    }
    EXPECT_EQ(at[topic].size(), it->second.size()) << topic << ": no step twice";
  }
  const auto trace = read_trace(dir + "/run/trace.csv");
  ASSERT_GT(trace.at("t_s").size(), 100U);
  std::size_t compared = 0;
  std::size_t rows_incomplete = 0;  // a traced step with a sample the best-effort reader lost
  for (std::size_t row = 0; row < trace.at("t_s").size(); ++row) {
    const auto k = static_cast<std::uint64_t>(std::llround(trace.at("t_s")[row] / 0.001));
    auto expect_field = [&](const std::string& topic, std::uint64_t step, const nlohmann::json& value,
                            const std::string& column) {
      ASSERT_TRUE(value.is_number()) << topic << " step " << step << " for " << column;
      EXPECT_TRUE(same_as_traced(value.get<double>(), trace.at(column)[row]))
          << column << " at step " << k << ": " << topic << " says " << value << ", trace.csv "
          << trace.at(column)[row];
      ++compared;
    };
    bool all_there = true;
    for (const auto& [topic, by_step] : at) {
      all_there = all_there && by_step.count(topic.find("WheelState") != std::string::npos ? k + 1 : k) == 1;
    }
    if (!all_there) {
      ++rows_incomplete;
      continue;
    }
    const auto& vs = *at["ev4wd_VehicleState"].at(k);
    for (const char* f : {"x_m", "y_m", "yaw_rad", "vx_m_s", "vy_m_s", "yaw_rate_rad_s"}) {
      expect_field("VehicleState", k, vs[f], f);
    }
    const auto& md = *at["ev4wd_MotionDemand"].at(k);
    expect_field("MotionDemand", k, md["vx_ref_m_s"], "vx_ref_m_s");
    expect_field("MotionDemand", k, md["yaw_rate_ref_rad_s"], "yaw_rate_ref_rad_s");
    expect_field("MotionDemand", k, md["steer_rad"], "steer_rad");
    expect_field("MotionDemand", k, md["fx_total_n"], "fx_demand_n");
    expect_field("MotionDemand", k, md["mz_nm"], "mz_demand_nm");
    const auto& as = *at["ev4wd_AllocatorStatus"].at(k);
    expect_field("AllocatorStatus", k, as["fx_unallocated_n"], "fx_unallocated_n");
    expect_field("AllocatorStatus", k, as["mz_unallocated_nm"], "mz_unallocated_nm");
    expect_field("AllocatorStatus", k, as["status"], "alloc_status");
    const auto& ps = *at["ev4wd_PlantStep"].at(k);
    for (std::size_t w = 0; w < wheels.size(); ++w) {
      expect_field("VehicleState", k, vs["omega_rad_s"][w], "omega_rad_s_" + wheels[w]);
      expect_field("AllocatorStatus", k, as["torque_planned_nm"][w], "torque_planned_nm_" + wheels[w]);
      expect_field("PlantStep", k, ps["fz_n"][w], "fz_n_" + wheels[w]);
      expect_field("PlantStep", k, ps["fx_n"][w], "fx_n_" + wheels[w]);
      expect_field("PlantStep", k, ps["slip_ratio"][w], "kappa_" + wheels[w]);
      const auto& ws = *at[wheels[w] + "/ev4wd_WheelState"].at(k + 1);
      EXPECT_EQ(ws["wheel"], w);
      for (const char* f : {"torque_nm", "i_d_a", "i_q_a", "u_d_v", "u_q_v", "health"}) {
        expect_field("WheelState", k + 1, ws[f], std::string(f) + "_" + wheels[w]);
      }
    }
  }
  EXPECT_LE(rows_incomplete, trace.at("t_s").size() / 2);
  RecordProperty("traced_steps_without_every_sample", std::to_string(rows_incomplete));
  EXPECT_GT(compared, 150U * 40U);

  // The indexes: the messages of a tenth of the recording, from its middle, are the ones the whole read has there,
  // and the reader reads less than half of the file for them.
  const auto start = info["start_ns"].get<std::uint64_t>();
  const auto span = info["end_ns"].get<std::uint64_t>() - start;
  const std::pair<std::uint64_t, std::uint64_t> window{start + span / 100 * 45, start + span / 100 * 55};
  std::size_t in_window = 0;
  for (const auto& [topic, msgs] : r.messages) {
    for (const auto& msg : msgs) {
      const auto t = std::stoull(msg["log_time"].get<std::string>());
      in_window += t >= window.first && t <= window.second ? 1 : 0;
    }
  }
  ReadBack part = read_with_foxglove(file, dir, false, window);
  ASSERT_EQ(part.problem, "");
  std::size_t got = 0;
  for (const auto& [topic, msgs] : part.messages) {
    got += msgs.size();
  }
  EXPECT_GT(in_window, 0U);
  EXPECT_EQ(got, in_window);
  ASSERT_TRUE(part.read.is_object());
  EXPECT_LT(part.read["bytes"].get<double>(), 0.5 * part.read["file_bytes"].get<double>()) << part.read.dump();
  std::filesystem::remove_all(dir);
}

}  // namespace
