// The output files of a run stay readable when the writing process is killed: the trace ends with a whole row,
// summary.json is replaced at once.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sim/summary.hpp"
#include "sim/trace.hpp"

namespace ev4wd {
namespace {

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::size_t count_fields(const std::string& line) {
  std::size_t n = 1;
  for (const char c : line) {
    n += c == ',' ? 1 : 0;
  }
  return n;
}

TEST(OutputFiles, ATraceWriterKilledMidRunLeavesWholeRowsOnly) {
  const std::string dir = temp_dir("trace-kill");
  const std::size_t columns = trace_columns().size();
  for (const std::uintmax_t kill_after_bytes :
       {std::uintmax_t{40'000}, std::uintmax_t{150'000}, std::uintmax_t{400'000}}) {
    const std::string path = dir + "/trace-" + std::to_string(kill_after_bytes) + ".csv";
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      TraceWriter t(path, "", 1);
      StepRecord r;
      for (std::uint64_t k = 0;; ++k) {  // until killed
        r.step = k;
        r.t_s = static_cast<double>(k) * 1e-3;
        r.vx_m_s = 1.0 / static_cast<double>(k + 3);  // long numbers: rows of varying length
        r.torque_nm = {0.1 * static_cast<double>(k), -1.0 / 7.0, 3.0, 1e-9 * static_cast<double>(k)};
        t.add(r);
      }
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    const auto size = [&path] {
      std::error_code ec;
      const std::uintmax_t n = std::filesystem::file_size(path, ec);
      return ec ? std::uintmax_t{0} : n;
    };
    while (size() < kill_after_bytes && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status));

    std::string text(static_cast<std::size_t>(std::filesystem::file_size(path)), '\0');
    std::ifstream f(path, std::ios::binary);
    f.read(text.data(), static_cast<std::streamsize>(text.size()));
    ASSERT_GE(text.size(), kill_after_bytes);
    EXPECT_EQ(text.back(), '\n') << "the file ends with a whole row";
    std::istringstream lines(text);
    std::string line;
    std::size_t rows = 0;
    while (std::getline(lines, line)) {
      ASSERT_EQ(count_fields(line), columns) << "row " << rows << " of " << path;
      ++rows;
    }
    EXPECT_GT(rows, 10U);
  }
  std::filesystem::remove_all(dir);
}

TEST(OutputFiles, TwoProcessesWritingOneSummaryEachReplaceItWhole) {
  // The recorder and the launcher both write summary.json into the run's folder.
  const std::string dir = temp_dir("json-atomic");
  const std::string path = dir + "/summary.json";
  nlohmann::json big;
  for (int i = 0; i < 2000; ++i) {
    big["key" + std::to_string(i)] = 1.0 / (i + 1);
  }
  std::vector<pid_t> children;
  for (int c = 0; c < 2; ++c) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      int rc = 0;
      try {
        for (int i = 0; i < 200; ++i) {
          nlohmann::json j = big;
          j["writer"] = c;
          write_json_file(path, j);
        }
      } catch (const std::exception&) {
        rc = 1;
      }
      ::_exit(rc);
    }
    children.push_back(child);
  }
  for (const pid_t child : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "every write succeeded";
  }
  std::ifstream f(path);
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j.size(), big.size() + 1);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    static_cast<void>(e);
    ++files;
  }
  EXPECT_EQ(files, 1U) << "no temporary left beside it";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ev4wd
