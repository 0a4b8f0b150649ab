// The one table of status-bit names (alloc/status_bits.hpp) against what it names and where it is printed: every
// bit defined in alloc_status and wheel_health has a row (a bit added without a name fails here), the bits fit the
// IDL's fields, docs/status-bits.md holds the same rows, summary.json counts every bit under its name and keeps
// every key it ever wrote, and the decoder names bits as the spy shows them.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "alloc/status_bits.hpp"
#include "ev4wd.h"
#include "sim/ledger.hpp"
#include "sim/summary.hpp"

namespace ev4wd {
namespace {

std::string read_source(const std::string& relative) {
  const std::string path = std::string(EV4WD_SOURCE_DIR) + "/" + relative;
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// The positions N of the `inline constexpr std::uint32_t kName = 1U << N;` flags in namespace `ns` of `text`.
std::set<unsigned> defined_bits(const std::string& text, const std::string& ns) {
  const std::size_t begin = text.find("namespace " + ns + " {");
  const std::size_t end = text.find("}  // namespace " + ns, begin);
  EXPECT_NE(begin, std::string::npos) << ns;
  EXPECT_NE(end, std::string::npos) << ns;
  const std::string body = text.substr(begin, end - begin);
  const std::regex flag(R"(constexpr\s+std::uint32_t\s+k\w+\s*=\s*1U\s*<<\s*(\d+)\s*;)");
  std::set<unsigned> out;
  for (auto it = std::sregex_iterator(body.begin(), body.end(), flag); it != std::sregex_iterator(); ++it) {
    out.insert(static_cast<unsigned>(std::stoul((*it)[1].str())));
  }
  return out;
}

std::set<unsigned> table_bits(std::span<const StatusBit> table) {
  std::set<unsigned> out;
  for (const StatusBit& b : table) {
    out.insert(bit_index(b.bit));
  }
  return out;
}

TEST(StatusBits, EveryAllocatorStatusBitHasAName) {
  const std::set<unsigned> defined = defined_bits(read_source("common/alloc/strategy.hpp"), "alloc_status");
  EXPECT_GE(defined.size(), 9U);  // the scan finds the flags (kOk = 0 is none)
  EXPECT_EQ(table_bits(kAllocatorStatusBits), defined);
}

TEST(StatusBits, EveryWheelHealthBitHasAName) {
  const std::set<unsigned> defined = defined_bits(read_source("common/control/wheel_unit.hpp"), "wheel_health");
  EXPECT_GE(defined.size(), 10U);  // the derate percentage (a mask of 8 bits) is a field, not a flag
  EXPECT_EQ(table_bits(kWheelHealthBits), defined);
}

TEST(StatusBits, FitTheIdlFields) {
  // AllocatorStatus.status and WheelState.health are IDL `unsigned long`: 32 bits.
  static_assert(sizeof(ev4wd_AllocatorStatus{}.status) == sizeof(std::uint32_t));
  static_assert(sizeof(ev4wd_WheelState{}.health) == sizeof(std::uint32_t));
  EXPECT_LT(bit_index(kAllocatorStatusBits.back().bit), 32U);
  EXPECT_LT(bit_index(kWheelHealthBits.back().bit), 32U);
  EXPECT_EQ(wheel_health::kDeratePercentMask >> wheel_health::kDeratePercentShift, 0xFFU);
}

/// The markdown rows of `table`, as docs/status-bits.md holds them.
std::string doc_rows(std::span<const StatusBit> table) {
  std::string out = "| bit | name | meaning |\n| --- | --- | --- |\n";
  for (const StatusBit& b : table) {
    out +=
        "| " + std::to_string(bit_index(b.bit)) + " | `" + std::string(b.name) + "` | " + std::string(b.doc) + " |\n";
  }
  return out;
}

/// The first table (consecutive lines starting with '|') after the line `heading` in `doc`.
std::string doc_table_after(const std::string& doc, const std::string& heading) {
  std::istringstream in(doc);
  std::string out;
  bool under = false;
  for (std::string line; std::getline(in, line);) {
    if (line == heading) {
      under = true;
    } else if (under && line.rfind('|', 0) == 0) {
      out += line + '\n';
    } else if (under && !out.empty()) {
      break;
    } else if (under && line.rfind("#", 0) == 0) {
      break;
    }
  }
  return out;
}

TEST(StatusBits, DocHoldsTheTable) {
  const std::string doc = read_source("docs/status-bits.md");
  EXPECT_EQ(doc_table_after(doc, "## Allocator status"), doc_rows(kAllocatorStatusBits))
      << "docs/status-bits.md, \"Allocator status\": the rows should read\n"
      << doc_rows(kAllocatorStatusBits);
  EXPECT_EQ(doc_table_after(doc, "## Wheel health"), doc_rows(kWheelHealthBits))
      << "docs/status-bits.md, \"Wheel health\": the rows should read\n"
      << doc_rows(kWheelHealthBits);
}

TEST(StatusBits, SummaryDocNamesEveryKey) {
  const std::string doc = read_source("docs/summary-json.md");
  auto row = [&](const std::string& key) {
    const std::size_t at = doc.find("| " + key + ".* |");
    EXPECT_NE(at, std::string::npos) << key;
    return at == std::string::npos ? std::string() : doc.substr(at, doc.find('\n', at) - at);
  };
  const std::string status = row("allocator_status_steps");
  for (const StatusBit& b : kAllocatorStatusBits) {
    EXPECT_NE(status.find(std::string(b.name)), std::string::npos) << b.name;
  }
  const std::string health = row("wheel_health_wheel_steps");
  for (const StatusBit& b : kWheelHealthBits) {
    EXPECT_NE(health.find(std::string(b.name)), std::string::npos) << b.name;
  }
}

TEST(StatusBits, SummaryCountsEveryBitUnderItsName) {
  Ledger ledger(4);
  for (int k = 0; k < 3; ++k) {
    StepRecord r;
    r.t_s = 1e-3 * k;
    r.fz_n = {4000.0, 4000.0, 4000.0, 4000.0};
    r.alloc_status = k < 2 ? (alloc_status::kSaturated | alloc_status::kDegraded) : alloc_status::kNoWheels;
    r.wheel_health = {wheel_health::kTorqueLost, wheel_health::kCommandStale, 0U,
                      wheel_health::kDerated | (50U << wheel_health::kDeratePercentShift)};
    ledger.add(r);
  }
  const nlohmann::json j = make_summary(SummaryMeta{}, ledger);
  const nlohmann::json& s = j["allocator_status_steps"];
  const nlohmann::json& h = j["wheel_health_wheel_steps"];
  EXPECT_EQ(s.size(), kAllocatorStatusBits.size());
  EXPECT_EQ(h.size(), kWheelHealthBits.size());
  for (const StatusBit& b : kAllocatorStatusBits) {
    EXPECT_EQ(s.value(std::string(b.name), ~0ULL), ledger.status_count(b.bit)) << b.name;
  }
  for (const StatusBit& b : kWheelHealthBits) {
    EXPECT_EQ(h.value(std::string(b.name), ~0ULL), ledger.wheel_health_count(b.bit)) << b.name;
  }
  EXPECT_EQ(s["saturated"], 2U);
  EXPECT_EQ(s["degraded"], 2U);
  EXPECT_EQ(s["no_wheels"], 1U);
  EXPECT_EQ(s["fallback"], 0U);
  EXPECT_EQ(h["torque_lost"], 3U);
  EXPECT_EQ(h["command_stale"], 3U);
  EXPECT_EQ(h["derated"], 3U);
  EXPECT_EQ(h["safe_state"], 0U);
}

TEST(StatusBits, SummaryKeepsEveryKeyItEverWrote) {
  // summary.json is a contract (docs/summary-json.md): these keys were written before the table; none may go.
  const nlohmann::json j = make_summary(SummaryMeta{}, Ledger(1));
  for (const char* k :
       {"input_rejected", "saturated", "fallback", "inaccurate", "reinitialised", "low_speed_fallback", "no_inputs"}) {
    EXPECT_TRUE(j["allocator_status_steps"].contains(k)) << k;
  }
  for (const char* k :
       {"voltage_limited", "over_current", "torque_limited", "current_limited", "command_rejected", "safe_state"}) {
    EXPECT_TRUE(j["wheel_health_wheel_steps"].contains(k)) << k;
  }
}

TEST(StatusBits, NamesInBitOrderUnknownBitsByNumberDeratePercentNotAsBits) {
  EXPECT_TRUE(status_bit_names(0, kAllocatorStatusBits).empty());
  EXPECT_EQ(status_bit_names(alloc_status::kDegraded | alloc_status::kInputRejected | (1U << 30), kAllocatorStatusBits),
            (std::vector<std::string>{"input_rejected", "degraded", "bit 30"}));
  EXPECT_EQ(
      status_bit_names(wheel_health::kDerated | (75U << wheel_health::kDeratePercentShift) | wheel_health::kSafeState,
                       kWheelHealthBits),
      (std::vector<std::string>{"safe_state", "derated"}));
  // without kDerated the field's bits are no value of anything: shown as bits
  EXPECT_EQ(status_bit_names(1U << wheel_health::kDeratePercentShift, kWheelHealthBits),
            (std::vector<std::string>{"bit 16"}));
}

}  // namespace
}  // namespace ev4wd
